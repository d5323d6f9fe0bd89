// Runs kept across restarts: the server is killed with SIGKILL mid-run and started again on the
// same data directory. Finished runs come back byte for byte (list entries, details, results,
// CSV, event replays), unfinished ones as `interrupted`, ids go on, and the database is sound.
#include <doctest/doctest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "server_process.hpp"

namespace {

using namespace endpoint;
namespace fs = std::filesystem;

//! A fresh temporary directory, removed with everything in it at scope exit.
struct TempDir {
  TempDir() {
    char pattern[] = "/tmp/cdnc-data-XXXXXX";
    REQUIRE(mkdtemp(pattern) != nullptr);
    path = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string path;
};

std::string get_text(httplib::Client& client, const std::string& path, int* status = nullptr) {
  auto res = client.Get(path);
  REQUIRE(res);
  if (status) *status = res->status;
  return res->body;
}

//! Every event as "id|event|data".
std::vector<std::string> replay(int port, const std::string& id) {
  const SseStream stream = read_events(port, id);
  REQUIRE(stream.status == 200);
  CHECK(stream.saw_done);
  std::vector<std::string> out;
  for (const auto& e : stream.events) out.push_back(std::to_string(e.id) + "|" + e.event + "|" + e.data.dump());
  return out;
}

std::string integrity(const std::string& path) {
  sqlite3* db = nullptr;
  REQUIRE(sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  REQUIRE(sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &stmt, nullptr) == SQLITE_OK);
  std::string answer;
  while (sqlite3_step(stmt) == SQLITE_ROW) {
    answer += reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
  }
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return answer;
}

//! Runs cdnc-server with `args` until it exits (it must, within 10 s); its output and status.
std::pair<int, std::string> run_to_exit(const std::string& args) {
  const std::string command = std::string("timeout 10 ") + CDNC_SERVER_BIN +
                              " --host 127.0.0.1 --port 0 " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  REQUIRE(pipe != nullptr);
  std::string output;
  char buffer[4096];
  while (std::size_t n = fread(buffer, 1, sizeof buffer, pipe)) output.append(buffer, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

}  // namespace

TEST_CASE("a server killed mid-run comes back with its runs, the unfinished ones interrupted") {
  TempDir data;
  const std::vector<std::string> args = {"--data-dir", data.path, "--max-runs", "1"};
  std::vector<std::string> finished;
  std::map<std::string, std::string> summaries, details, results, csvs;
  std::map<std::string, std::vector<std::string>> events;
  std::string running, queued;
  {
    ServerProcess server(args);
    auto client = server.client();
    finished.push_back(start_run(*client, online_small()));
    REQUIRE(wait_for_status(*client, finished.back(), {"done"}) == "done");
    finished.push_back(start_run(*client, offline_small()));
    REQUIRE(wait_for_status(*client, finished.back(), {"done"}) == "done");
    // A cancelled run is finished too.
    finished.push_back(start_run(*client, long_paced()));
    REQUIRE(client->Delete("/api/runs/" + finished.back()));
    running = start_run(*client, long_busy());  // holds the one worker: `queued` waits
    queued = start_run(*client, online_small());  // one run at a time: this one waits
    REQUIRE(wait_for_status(*client, running, {"running"}) == "running");
    CHECK(wait_for_status(*client, queued, {"queued"}) == "queued");
    // Let the running one publish some samples and the writer store them.
    std::this_thread::sleep_for(600ms);

    const json list = body_json(client->Get("/api/runs"));
    for (const auto& entry : list["runs"]) summaries[entry["id"]] = entry.dump();
    for (const auto& id : finished) {
      details[id] = get_text(*client, "/api/runs/" + id);
      int status = 0;
      results[id] = get_text(*client, "/api/runs/" + id + "/result", &status);
      csvs[id] = get_text(*client, "/api/runs/" + id + "/result.csv");
      events[id] = replay(server.port(), id);
    }
    CHECK(server.stop(SIGKILL, 2s));
  }
  // The file as the kill left it (its WAL not checkpointed) is sound.
  CHECK(integrity(data.path + "/runs.sqlite3") == "ok");

  ServerProcess server(args);
  auto client = server.client();
  const json list = body_json(client->Get("/api/runs"));
  REQUIRE(list["runs"].size() == 5);
  for (const auto& id : finished) {
    CAPTURE(id);
    std::string entry;
    for (const auto& e : list["runs"]) {
      if (e["id"] == id) entry = e.dump();
    }
    CHECK(entry == summaries[id]);
    CHECK(get_text(*client, "/api/runs/" + id) == details[id]);
    CHECK(get_text(*client, "/api/runs/" + id + "/result") == results[id]);
    CHECK(get_text(*client, "/api/runs/" + id + "/result.csv") == csvs[id]);
    CHECK(replay(server.port(), id) == events[id]);
  }
  CHECK(json::parse(results[finished[0]]).contains("weights"));
  for (const auto& id : {running, queued}) {
    CAPTURE(id);
    const json detail = body_json(client->Get("/api/runs/" + id));
    CHECK(detail["status"] == "interrupted");
    CHECK(detail["finished"].is_string());
    CHECK(detail["error"].get<std::string>().find("stopped") != std::string::npos);
    const SseStream stream = read_events(server.port(), id);
    REQUIRE(stream.saw_done);
    CHECK(stream.events.back().data["status"] == "interrupted");
    // Ids run on without a gap from what the killed server published.
    for (std::size_t i = 0; i < stream.events.size(); ++i) CHECK(stream.events[i].id == i + 1);
    CHECK(client->Get("/api/runs/" + id + "/result")->status == 409);
  }
  // The running run had published iterations before the kill: they are replayed.
  int samples = 0;
  const auto running_events = read_events(server.port(), running).events;
  for (const auto& e : running_events) samples += e.event == "iteration";
  CHECK(samples > 0);

  // New ids never reuse old ones.
  const std::string fresh = start_run(*client, online_small());
  CHECK(std::stoi(fresh) == std::stoi(queued) + 1);
  REQUIRE(wait_for_status(*client, fresh, {"done"}) == "done");

  // Paging, newest first.
  const json first = body_json(client->Get("/api/runs?limit=2"));
  REQUIRE(first["runs"].size() == 2);
  CHECK(first["runs"][0]["id"] == fresh);
  CHECK(first["runs"][1]["id"] == queued);
  CHECK(first["next_before"] == queued);
  const json second = body_json(client->Get("/api/runs?limit=2&before=" + queued));
  REQUIRE(second["runs"].size() == 2);
  CHECK(second["runs"][0]["id"] == running);
  const json last = body_json(client->Get("/api/runs?limit=10&before=" + finished[1]));
  REQUIRE(last["runs"].size() == 1);
  CHECK(last["runs"][0]["id"] == finished[0]);
  CHECK(last["next_before"].is_null());
  CHECK(client->Get("/api/runs?limit=0")->status == 400);
  CHECK(body_json(client->Get("/api/runs?before=x"))["field"] == "before");

  CHECK(server.stop(SIGTERM, 2s));
  CHECK(integrity(data.path + "/runs.sqlite3") == "ok");

  // And once more, after a clean stop: the interrupted runs stay interrupted, nothing repeats.
  ServerProcess again(args);
  auto client2 = again.client();
  CHECK(body_json(client2->Get("/api/runs"))["runs"].size() == 6);
  CHECK(read_events(again.port(), running).events.size() == running_events.size());
  CHECK(again.stop(SIGTERM, 2s));
}

TEST_CASE("the oldest finished runs are dropped beyond --max-data-mb") {
  TempDir data;
  ServerProcess server({"--data-dir", data.path, "--max-data-mb", "4"});
  auto client = server.client();
  // A default online run stores about 1 MiB (events, result and CSV; the swarm series, its
  // events and its result column, doubled it from 0.25 MiB; the predicted horizons, issue 20,
  // their events and their result column, doubled it again).
  std::vector<std::string> ids;
  for (int i = 0; i < 6; ++i) {
    ids.push_back(start_run(*client, json::object()));
    REQUIRE(wait_for_status(*client, ids.back(), {"done"}, 30s) == "done");
  }
  std::this_thread::sleep_for(300ms);  // the writer applies the size cap after its batch
  const json list = body_json(client->Get("/api/runs"));
  CAPTURE(list.dump());
  CHECK(list["runs"].size() < ids.size());
  CHECK(list["runs"].size() >= 2);
  CHECK(list["runs"][0]["id"] == ids.back());
  CHECK(client->Get("/api/runs/" + ids.front())->status == 404);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("a damaged or unwritable data directory stops the server at start, naming the path") {
  TempDir data;
  {
    std::ofstream out(data.path + "/runs.sqlite3");
    out << "this is not an SQLite database, but it is long enough to have a header............";
  }
  const auto [status, output_] = run_to_exit("--data-dir " + data.path);
  const std::string output = output_;  // clang 14 cannot capture a structured binding (CAPTURE)
  CAPTURE(output);
  CHECK(status == 1);
  CHECK(output.find(data.path + "/runs.sqlite3") != std::string::npos);
  CHECK(output.find("listening") == std::string::npos);

  const std::string blocked = data.path + "/runs.sqlite3/sub";  // under a file: cannot be made
  const auto [status2, output2_] = run_to_exit("--data-dir " + blocked);
  const std::string output2 = output2_;
  CAPTURE(output2);
  CHECK(status2 == 1);
  CHECK(output2.find(blocked) != std::string::npos);
}

TEST_CASE("compare groups survive a restart: listed by ?group=, and never handed out again") {
  TempDir data;
  const std::vector<std::string> args = {"--data-dir", data.path};
  json group_runs;
  std::uint64_t group = 0;
  {
    ServerProcess server(args);
    auto client = server.client();
    // A plain run first, so the group's ids do not start at 1.
    REQUIRE(wait_for_status(*client, start_run(*client, online_small()), {"done"}) == "done");
    auto res = client->Post("/api/compare", online_small().dump(), "application/json");
    REQUIRE(res);
    REQUIRE(res->status == 201);
    const json answer = json::parse(res->body);
    group = answer["group"].get<std::uint64_t>();
    for (const auto& id : answer["runs"]) {
      REQUIRE(wait_for_status(*client, id.get<std::string>(), {"done"}) == "done");
    }
    group_runs = body_json(client->Get("/api/runs?group=" + std::to_string(group)))["runs"];
    REQUIRE(group_runs.size() == 4);
    // The writer stores a batch every 100 ms: give it the last one before the kill.
    std::this_thread::sleep_for(500ms);
    CHECK(server.stop(SIGKILL, 2s));
  }
  ServerProcess server(args);
  auto client = server.client();
  CHECK(body_json(client->Get("/api/runs?group=" + std::to_string(group)))["runs"] == group_runs);
  // A page smaller than the group still finds all of it, page by page.
  const json first = body_json(client->Get("/api/runs?limit=2&group=" + std::to_string(group)));
  REQUIRE(first["runs"].size() == 2);
  const json rest = body_json(client->Get("/api/runs?limit=2&group=" + std::to_string(group) +
                                          "&before=" + first["next_before"].get<std::string>()));
  REQUIRE(rest["runs"].size() == 2);
  CHECK(rest["next_before"].is_null());
  auto res = client->Post("/api/compare", online_small().dump(), "application/json");
  REQUIRE(res);
  REQUIRE(res->status == 201);
  const json again = json::parse(res->body);  // a named object: the loop below reads into it
  CHECK(again["group"].get<std::uint64_t>() == group + 1);
  for (const auto& id : again["runs"]) {
    REQUIRE(wait_for_status(*client, id.get<std::string>(), {"done"}) == "done");
  }
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("after kill -9 a client that resumes from its last id gets the interrupted status and done, ids above it") {
  TempDir data;
  const std::vector<std::string> args = {"--data-dir", data.path};
  json fast = long_paced();
  fast["realtime_factor"] = 20.0;  // 200 events a second: some are always newer than the store
  std::string running, finished;
  std::uint64_t seen = 0;
  std::vector<std::string> finished_events;
  {
    ServerProcess server(args);
    auto client = server.client();
    finished = start_run(*client, online_small());
    REQUIRE(wait_for_status(*client, finished, {"done"}) == "done");
    finished_events = replay(server.port(), finished);
    running = start_run(*client, fast);
    REQUIRE(wait_for_status(*client, running, {"running"}) == "running");
    // A live subscriber, cut off by the kill.
    SseStream live;
    std::thread reader([&] { live = read_events(server.port(), running); });
    std::this_thread::sleep_for(1500ms);
    CHECK(server.stop(SIGKILL, 2s));
    reader.join();
    CHECK_FALSE(live.saw_done);
    REQUIRE(live.events.size() > 10);
    seen = live.events.back().id;
  }
  ServerProcess server(args);
  // The reconnecting client: Last-Event-ID is the last id it read.
  const SseStream resumed = read_events(server.port(), running, {{"Last-Event-ID", std::to_string(seen)}});
  REQUIRE(resumed.status == 200);
  REQUIRE(resumed.saw_done);
  REQUIRE(resumed.events.size() >= 2);
  const SseEvent& status = resumed.events[resumed.events.size() - 2];
  CHECK(status.event == "status");
  CHECK(status.data["status"] == "interrupted");
  CHECK(status.id > seen);
  CHECK(resumed.events.back().event == "done");
  CHECK(resumed.events.back().id > seen);
  CHECK(resumed.events.back().data["status"] == "interrupted");

  // At or after a finished run's last id: its done again, and the stream ends.
  const std::uint64_t last = resumed.events.back().id;
  for (const std::uint64_t cursor : {last, last + 1, last + 1000}) {
    CAPTURE(cursor);
    const SseStream again = read_events(server.port(), running, {{"Last-Event-ID", std::to_string(cursor)}});
    REQUIRE(again.status == 200);
    CHECK(again.saw_done);
    REQUIRE(again.events.size() == 1);
    CHECK(again.events[0].event == "done");
    CHECK(again.events[0].id == last);
  }
  const std::uint64_t done_id = std::stoull(finished_events.back().substr(0, finished_events.back().find('|')));
  const SseStream done_again =
      read_events(server.port(), finished, {{"Last-Event-ID", std::to_string(done_id)}}, SIZE_MAX, "?only=status");
  REQUIRE(done_again.events.size() == 1);
  CHECK(done_again.events[0].event == "done");
  CHECK(done_again.events[0].data["status"] == "done");
  CHECK(server.stop(SIGTERM, 5s));
}
