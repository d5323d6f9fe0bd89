// /api/studies: submit (with base or "run": ID), list, detail with the summary, trial lines,
// paths, the event stream with Last-Event-ID, cancel, and bad documents naming the field;
// studies sharing the run workers and caps, kept across restarts, ended cleanly by SIGTERM.
#include <doctest/doctest.h>
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <sstream>
#include <thread>

#include "server_process.hpp"

using namespace endpoint;

namespace {

json small_study(int trials) {
  return {{"base", {{"controller", {{"kind", "kanayama"}}}, {"trajectory", {{"duration", 12.0}}}}},
          {"trials", trials},
          {"seed", 4},
          {"variations", json::array({{{"field", "robot.mass"}, {"uniform", {7, 13}}},
                                      {{"field", "robot.inertia"}, {"normal", {0.34, 0.1}}},
                                      {{"field", "initial_pose.theta"}, {"choice", {-0.5, 0.5}}}})},
          {"failure", {{"rms_position", 0.02}}}};
}

std::string start_study(httplib::Client& client, const json& body) {
  auto result = client.Post("/api/studies", body.dump(), "application/json");
  REQUIRE(result);
  REQUIRE_MESSAGE(result->status == 201, result->body);
  const json doc = body_json(result);
  CHECK(result->get_header_value("Location") == "/api/studies/" + doc["id"].get<std::string>());
  return doc["id"].get<std::string>();
}

//! A long study: 100,000 trials of 120 s, minutes of work unless cancelled.
json long_study() {
  json body = small_study(100000);
  body["base"]["trajectory"]["duration"] = 120.0;
  return body;
}

//! A fresh temporary directory, removed with everything in it at scope exit.
struct TempDir {
  TempDir() {
    char pattern[] = "/tmp/cdnc-studies-XXXXXX";
    REQUIRE(mkdtemp(pattern) != nullptr);
    path = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::string path;
};

//! GET path: the body, with the status CHECKed.
std::string get_text(httplib::Client& client, const std::string& path, int status = 200) {
  auto res = client.Get(path);
  REQUIRE(res);
  CHECK_MESSAGE(res->status == status, path, ": ", res->body);
  return res->body;
}

//! Polls GET /api/studies/{id} until `ready` holds for it (at most 20 s); the last document.
template <class Ready>
json wait_for_study(httplib::Client& client, const std::string& id, Ready ready) {
  const auto deadline = Clock::now() + 20s;
  json doc;
  while (Clock::now() < deadline) {
    doc = body_json(client.Get("/api/studies/" + id));
    if (ready(doc)) return doc;
    std::this_thread::sleep_for(20ms);
  }
  FAIL("study " << id << " never got there: " << doc.dump());
  return doc;
}

json wait_until_final(httplib::Client& client, const std::string& id) {
  const auto deadline = Clock::now() + 30s;
  json doc;
  while (Clock::now() < deadline) {
    doc = body_json(client.Get("/api/studies/" + id));
    const std::string status = doc.value("status", "");
    if (status == "done" || status == "cancelled" || status == "failed") return doc;
    std::this_thread::sleep_for(50ms);
  }
  FAIL("study " << id << " did not finish: " << doc.dump());
  return doc;
}

struct Event {
  std::uint64_t id = 0;
  std::string type;
  json data;
};

std::vector<Event> read_study_events(int port, const std::string& id, const httplib::Headers& headers = {}) {
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(20s);
  std::vector<Event> events;
  std::string buffer;
  client.Get("/api/studies/" + id + "/events", headers, [&](const char* data, std::size_t length) {
    buffer.append(data, length);
    for (std::size_t end; (end = buffer.find("\n\n")) != std::string::npos;) {
      std::istringstream block(buffer.substr(0, end));
      buffer.erase(0, end + 2);
      Event event;
      for (std::string line; std::getline(block, line);) {
        if (line.rfind("id: ", 0) == 0) event.id = std::stoull(line.substr(4));
        if (line.rfind("event: ", 0) == 0) event.type = line.substr(7);
        if (line.rfind("data: ", 0) == 0) event.data = json::parse(line.substr(6));
      }
      if (!event.type.empty()) events.push_back(event);
    }
    return true;
  });
  return events;
}

void check_400(const httplib::Result& result, const std::string& field, const std::string& message) {
  REQUIRE(result);
  CHECK(result->status == 400);
  const json doc = body_json(result);
  CAPTURE(doc.dump());
  CHECK(doc["field"] == field);
  CHECK(doc["error"].get<std::string>().find(message) != std::string::npos);
}

}  // namespace

TEST_CASE("a study runs to done: summary, trial lines in order, paths of the first 100 trials") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_study(*client, small_study(130));
  const json done = wait_until_final(*client, id);
  CHECK(done["status"] == "done");
  CHECK(done["trials"] == 130);
  CHECK(done["completed"] == 130);
  CHECK(done["progress"] == 1.0);
  CHECK(done["fields"] == json::array({"robot.mass", "robot.inertia", "initial_pose.theta"}));
  CHECK(done["failure"]["rms_position"] == 0.02);
  const json summary = done["summary"];
  REQUIRE(summary.is_object());
  CHECK(summary["trials"] == 130);
  CHECK(summary["failed"] == done["failed"]);
  CHECK(summary["metrics"]["mse"]["count"] == 130);
  CHECK(summary["sensitivity"]["robot.inertia"]["mse"].is_number());

  auto lines = client->Get("/api/studies/" + id + "/trials");
  REQUIRE(lines);
  CHECK(lines->status == 200);
  CHECK(lines->get_header_value("Content-Type") == "application/x-ndjson");
  std::istringstream text(lines->body);
  int expected = 0, failed = 0;
  for (std::string line; std::getline(text, line); ++expected) {
    const json trial = json::parse(line);
    CHECK(trial["trial"] == expected);
    CHECK(!trial.contains("path"));
    failed += trial["failed"].get<bool>() ? 1 : 0;
  }
  CHECK(expected == 130);
  CHECK(failed == done["failed"]);
  CHECK(failed > 0);

  const json paths = body_json(client->Get("/api/studies/" + id + "/paths"))["paths"];
  REQUIRE(paths.size() == 100);
  CHECK(paths[0]["trial"] == 0);
  CHECK(paths[99]["trial"] == 99);
  CHECK(paths[5]["path"].size() <= 150);
  CHECK(paths[5]["path"][0] == json::array({0.2, 0.0}));  // the start pose

  const json list = body_json(client->Get("/api/studies"))["studies"];
  REQUIRE(list.size() == 1);
  CHECK(list[0]["id"] == id);
  CHECK(list[0]["status"] == "done");
}

TEST_CASE("study events: a trial event per trial (with its path for the first 100), status, done last") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_study(*client, small_study(110));
  const auto events = read_study_events(server.port(), id);
  REQUIRE(!events.empty());
  CHECK(events.back().type == "done");
  CHECK(events.back().data["status"] == "done");
  CHECK(events.back().data["completed"] == 110);
  int trials = 0;
  std::uint64_t previous = 0;
  for (const Event& e : events) {
    CHECK(e.id == previous + 1);
    previous = e.id;
    if (e.type != "trial") continue;
    CHECK(e.data["trial"] == trials);
    CHECK(e.data.contains("path") == (trials < 100));
    ++trials;
  }
  CHECK(trials == 110);
  // Last-Event-ID resumes after that event, losing nothing.
  const std::uint64_t from = events.size() / 2;
  const auto rest = read_study_events(server.port(), id, {{"Last-Event-ID", std::to_string(from)}});
  REQUIRE(rest.size() == events.size() - from);
  CHECK(rest.front().id == from + 1);
  CHECK(rest.back().type == "done");
  auto bad = client->Get("/api/studies/" + id + "/events", {{"Last-Event-ID", "x"}});
  REQUIRE(bad);
  CHECK(bad->status == 400);
}

TEST_CASE("a study can take a finished run's configuration and weights") {
  ServerProcess server;
  auto client = server.client();
  json tuned = offline_small();
  tuned["controller"]["kind"] = "kanayama";
  const std::string run = start_run(*client, tuned);
  // Not finished yet, or finished: either answer names `run` or succeeds once done.
  wait_for_status(*client, run, {"done"});
  const json run_doc = body_json(client->Get("/api/runs/" + run));
  json body = small_study(5);
  body.erase("base");
  body["run"] = run;
  const std::string id = start_study(*client, body);
  const json done = wait_until_final(*client, id);
  CHECK(done["status"] == "done");
  CHECK(done["run"] == run);
  CHECK(done["weights"] == run_doc["weights"]);
  CHECK(done["base"]["trajectory"]["duration"] == 2.0);
  CHECK(done["kind"] == "kanayama");

  body["base"] = small_study(5)["base"];
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "run", "either base or run");
  body.erase("base");
  body["run"] = "999";
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "run",
            "no run with id \"999\" (unknown, or dropped)");
}

TEST_CASE("bad study documents are 400s naming the field, and start nothing") {
  ServerProcess server;
  auto client = server.client();
  json body = small_study(5);
  body["variations"][2]["field"] = "robot.colour";
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "variations[2].field",
            "variations[2].field must be one of robot.mass");
  body = small_study(0);
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "trials",
            "trials must be between 1 and 100000, got 0");
  body = small_study(5);
  body["failure"] = {{"speed", 1}};
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "failure.speed", "not a metric");
  body = small_study(5);
  body["base"]["weights"] = {1, 2};
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "base.weights",
            "base.weights must have 5 values");
  CHECK(body_json(client->Get("/api/studies"))["studies"].empty());
  auto missing = client->Get("/api/studies/42");
  REQUIRE(missing);
  CHECK(missing->status == 404);
}

TEST_CASE("DELETE cancels a running study, and a second DELETE is a 409") {
  ServerProcess server;
  auto client = server.client();
  json body = small_study(100000);
  body["base"]["trajectory"]["duration"] = 120.0;
  const std::string id = start_study(*client, body);
  // Wait for some trials, then cancel.
  const auto deadline = Clock::now() + 20s;
  while (Clock::now() < deadline && body_json(client->Get("/api/studies/" + id))["completed"] == 0) {
    std::this_thread::sleep_for(20ms);
  }
  auto cancelled = client->Delete("/api/studies/" + id);
  REQUIRE(cancelled);
  CHECK(cancelled->status == 200);
  CHECK(body_json(cancelled)["status"] == "cancelled");
  const json doc = wait_until_final(*client, id);
  CHECK(doc["status"] == "cancelled");
  CHECK(doc["summary"].is_null());
  CHECK(doc["completed"].get<int>() < 100000);
  auto again = client->Delete("/api/studies/" + id);
  REQUIRE(again);
  CHECK(again->status == 409);
  const auto events = read_study_events(server.port(), id);
  REQUIRE(!events.empty());
  CHECK(events.back().type == "done");
  CHECK(events.back().data["status"] == "cancelled");
}

TEST_CASE("study event streams count against --max-streams like run streams") {
  ServerProcess server({"--max-streams", "1"});
  auto client = server.client();
  const std::string study = start_study(*client, small_study(3));
  // The one slot: a paced run's stream, held open on a raw socket.
  const std::string run = start_run(*client, long_paced());
  const int held = connect_raw(server.port());
  REQUIRE(held >= 0);
  REQUIRE(send_all(held, "GET /api/runs/" + run + "/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"));
  std::this_thread::sleep_for(300ms);  // the server has taken the slot
  auto refused = client->Get("/api/studies/" + study + "/events");
  REQUIRE(refused);
  CHECK(refused->status == 503);
  CHECK(refused->get_header_value("Retry-After") == "5");
  ::close(held);
  REQUIRE(client->Delete("/api/runs/" + run));
  // The slot is free again once the held stream has gone.
  std::this_thread::sleep_for(500ms);
  auto served = client->Get("/api/studies/" + study + "/events");
  REQUIRE(served);
  CHECK(served->status == 200);
  CHECK(server.stop(SIGTERM, 2s));
}

namespace {

//! What a finished study serves, as bytes.
struct StudyBytes {
  std::string detail, trials, paths, events;
};

StudyBytes study_bytes(httplib::Client& client, const std::string& id) {
  const std::string base = "/api/studies/" + id;
  return {get_text(client, base), get_text(client, base + "/trials"), get_text(client, base + "/paths"),
          get_text(client, base + "/events")};
}

}  // namespace

TEST_CASE("studies come back byte for byte after a kill, unfinished ones interrupted, and ids go on") {
  TempDir data;
  // One worker: the long study runs, the study behind it waits.
  const std::vector<std::string> args = {"--data-dir", data.path, "--max-runs", "1"};
  std::string done, cancelled, running, queued;
  StudyBytes done_bytes, cancelled_bytes;
  std::string list_before;
  int running_completed = 0;
  {
    ServerProcess server(args);
    auto client = server.client();
    done = start_study(*client, small_study(130));
    REQUIRE(wait_until_final(*client, done)["status"] == "done");
    cancelled = start_study(*client, long_study());
    REQUIRE(client->Delete("/api/studies/" + cancelled));
    running = start_study(*client, long_study());
    queued = start_study(*client, small_study(5));
    wait_for_study(*client, running, [](const json& d) { return d.value("completed", 0) >= 3; });
    CHECK(body_json(client->Get("/api/studies/" + queued))["status"] == "queued");
    done_bytes = study_bytes(*client, done);
    cancelled_bytes = study_bytes(*client, cancelled);
    const json list = body_json(client->Get("/api/studies"))["studies"];
    REQUIRE(list.size() == 4);
    list_before = list[2].dump() + list[3].dump();  // newest first: cancelled, done
    // The writer stores a batch every 100 ms: let it store some trials, then kill.
    std::this_thread::sleep_for(400ms);
    CHECK(server.stop(SIGKILL, 2s));
  }

  ServerProcess server(args);
  auto client = server.client();
  // Finished studies: the same bytes, documents, summary, lines, paths and events.
  const StudyBytes done_after = study_bytes(*client, done);
  CHECK((done_after.detail == done_bytes.detail));  // not printed: megabytes
  CHECK(json::parse(done_after.detail)["summary"]["trials"] == 130);
  CHECK((done_after.trials == done_bytes.trials));  // not printed: megabytes
  CHECK(std::count(done_after.trials.begin(), done_after.trials.end(), '\n') == 130);
  CHECK((done_after.paths == done_bytes.paths));  // not printed: megabytes
  CHECK((done_after.events == done_bytes.events));  // not printed: megabytes
  const StudyBytes cancelled_after = study_bytes(*client, cancelled);
  CHECK((cancelled_after.detail == cancelled_bytes.detail));  // not printed: megabytes
  CHECK((cancelled_after.events == cancelled_bytes.events));  // not printed: megabytes
  const json list = body_json(client->Get("/api/studies"))["studies"];
  REQUIRE(list.size() == 4);
  CHECK(list[2].dump() + list[3].dump() == list_before);

  // The running and the queued study: interrupted, with what was stored of them.
  for (const std::string& id : {running, queued}) {
    CAPTURE(id);
    const json detail = body_json(client->Get("/api/studies/" + id));
    CHECK(detail["status"] == "interrupted");
    CHECK(detail["error"].get<std::string>().find("stopped") != std::string::npos);
    CHECK(detail["finished"].is_string());
    const std::string lines = get_text(*client, "/api/studies/" + id + "/trials");
    const auto count = std::count(lines.begin(), lines.end(), '\n');
    CHECK(detail["completed"] == count);
    if (id == running) {
      running_completed = static_cast<int>(count);
      CHECK(count > 0);
    }
    const auto events = read_study_events(server.port(), id);
    REQUIRE(events.size() >= 3);
    CHECK(events.back().type == "done");
    CHECK(events.back().data["status"] == "interrupted");
    CHECK(events.back().data["completed"] == count);
    CHECK(events[events.size() - 2].data["status"] == "interrupted");
    int trials = 0;
    for (std::size_t i = 0; i < events.size(); ++i) {
      CHECK(events[i].id == i + 1);
      if (events[i].type == "trial") CHECK(events[i].data["trial"] == trials++);
    }
    CHECK(trials == count);
    // Final now: a DELETE is a 409.
    auto again = client->Delete("/api/studies/" + id);
    REQUIRE(again);
    CHECK(again->status == 409);
  }
  CHECK(running_completed < 100000);
  // Ids are not handed out again.
  const std::string next = start_study(*client, small_study(3));
  CHECK(next == std::to_string(std::stoi(queued) + 1));
  CHECK(wait_until_final(*client, next)["status"] == "done");
  CHECK(server.log().find("study " + running + " was running when the server stopped") != std::string::npos);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("SIGTERM ends an open study stream with its done event, and the study stays cancelled") {
  TempDir data;
  const std::vector<std::string> args = {"--data-dir", data.path};
  std::string id;
  std::vector<Event> events;
  std::string stored_events;
  {
    ServerProcess server(args);
    auto client = server.client();
    id = start_study(*client, long_study());
    wait_for_study(*client, id, [](const json& d) { return d.value("completed", 0) >= 2; });
    std::thread reader([&] { events = read_study_events(server.port(), id); });
    std::this_thread::sleep_for(300ms);  // the stream is open and has sent events
    const auto stopped = server.stop(SIGTERM, 3s);
    reader.join();
    REQUIRE(stopped);
    CAPTURE(stopped->count());
    CHECK(stopped->count() < 1000);
    CHECK(WIFEXITED(server.exit_status()));
    CHECK(WEXITSTATUS(server.exit_status()) == 0);
  }
  REQUIRE(events.size() > 2);
  CHECK(events.back().type == "done");
  CHECK(events.back().data["status"] == "cancelled");
  CHECK(events[events.size() - 2].type == "status");
  CHECK(events[events.size() - 2].data["status"] == "cancelled");
  // Stopped cleanly, it was stored as cancelled (not interrupted), with the events the stream
  // had, and every trial line the done event counted.
  ServerProcess server(args);
  auto client = server.client();
  const json detail = body_json(client->Get("/api/studies/" + id));
  CHECK(detail["status"] == "cancelled");
  CHECK(detail["error"].is_null());
  const auto replayed = read_study_events(server.port(), id);
  REQUIRE(replayed.size() == events.size());
  for (std::size_t i = 0; i < events.size(); ++i) {
    CHECK(replayed[i].id == events[i].id);
    CHECK(replayed[i].type == events[i].type);
    CHECK(replayed[i].data == events[i].data);
  }
  const std::string lines = get_text(*client, "/api/studies/" + id + "/trials");
  CHECK(std::count(lines.begin(), lines.end(), '\n') == events.back().data["completed"].get<int>());
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("studies and runs share the worker slots and the queue cap, first come first served") {
  ServerProcess server({"--max-runs", "1", "--max-queued", "2"});
  auto client = server.client();
  // The one slot: a run of minutes at full speed (a paced run would have a slot of its own).
  const std::string paced = start_run(*client, long_busy());
  REQUIRE(wait_for_status(*client, paced, {"running"}) == "running");
  const std::string study = start_study(*client, small_study(20));
  const std::string run = start_run(*client, online_small());
  // The queue holds both (2 of 2): neither a run nor a study gets in now.
  auto refused_run = client->Post("/api/runs", online_small().dump(), "application/json");
  REQUIRE(refused_run);
  CHECK(refused_run->status == 503);
  auto refused_study = client->Post("/api/studies", small_study(3).dump(), "application/json");
  REQUIRE(refused_study);
  CHECK(refused_study->status == 503);
  CHECK(body_json(refused_study)["error"].get<std::string>().find("queued") != std::string::npos);
  // While the paced run holds the slot the study does not start.
  std::this_thread::sleep_for(500ms);
  json doc = body_json(client->Get("/api/studies/" + study));
  CHECK(doc["status"] == "queued");
  CHECK(doc["completed"] == 0);
  CHECK(body_json(client->Get("/api/runs/" + run))["status"] == "queued");
  // Freeing the slot lets the study run, then the run behind it: both finish, one at a time.
  REQUIRE(client->Delete("/api/runs/" + paced));
  doc = wait_until_final(*client, study);
  CHECK(doc["status"] == "done");
  CHECK(wait_for_status(*client, run, {"done", "failed"}) == "done");
  const json paced_doc = body_json(client->Get("/api/runs/" + paced));
  const json run_doc = body_json(client->Get("/api/runs/" + run));
  CAPTURE(doc.dump());
  CAPTURE(run_doc.dump());
  // ISO 8601 UTC with milliseconds: the strings compare as the times do.
  CHECK(doc["started"].get<std::string>() >= paced_doc["finished"].get<std::string>());
  CHECK(run_doc["started"].get<std::string>() >= doc["finished"].get<std::string>());
  // A cancelled queued study gives its place back.
  const std::string blocker = start_run(*client, long_busy());
  REQUIRE(wait_for_status(*client, blocker, {"running"}) == "running");
  const std::string a = start_study(*client, small_study(3));
  const std::string b = start_study(*client, small_study(3));
  CHECK(client->Post("/api/studies", small_study(3).dump(), "application/json")->status == 503);
  REQUIRE(client->Delete("/api/studies/" + a));
  const std::string c = start_study(*client, small_study(3));
  REQUIRE(client->Delete("/api/runs/" + blocker));
  CHECK(wait_until_final(*client, b)["status"] == "done");
  CHECK(wait_until_final(*client, c)["status"] == "done");
  CHECK(body_json(client->Get("/api/studies/" + a))["completed"] == 0);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("--max-finished keeps that many finished studies, dropping the oldest, apart from runs") {
  TempDir data;
  ServerProcess server({"--data-dir", data.path, "--max-finished", "2"});
  auto client = server.client();
  const std::string run = start_run(*client, online_small());
  REQUIRE(wait_for_status(*client, run, {"done"}) == "done");
  std::vector<std::string> ids;
  for (int i = 0; i < 3; ++i) {
    ids.push_back(start_study(*client, small_study(3)));
    REQUIRE(wait_until_final(*client, ids.back())["status"] == "done");
  }
  // The writer drops the oldest once it has stored the third's final state.
  const auto deadline = Clock::now() + 5s;
  while (Clock::now() < deadline && client->Get("/api/studies/" + ids[0])->status != 404) {
    std::this_thread::sleep_for(20ms);
  }
  CHECK(client->Get("/api/studies/" + ids[0])->status == 404);
  const json list = body_json(client->Get("/api/studies"))["studies"];
  REQUIRE(list.size() == 2);
  CHECK(list[0]["id"] == ids[2]);
  CHECK(list[1]["id"] == ids[1]);
  // The run is counted apart: still there.
  CHECK(body_json(client->Get("/api/runs/" + run))["status"] == "done");
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("--max-data-mb drops the oldest finished studies before any run") {
  TempDir data;
  ServerProcess server({"--data-dir", data.path, "--max-data-mb", "2"});
  auto client = server.client();
  const std::string run = start_run(*client, online_small());
  REQUIRE(wait_for_status(*client, run, {"done"}) == "done");
  // A 130-trial study stores about 0.35 MiB: its paths twice (in /paths and in the trial
  // events), the trial lines twice (in /trials and in the events).
  std::vector<std::string> ids;
  std::size_t bytes = 0;
  for (int i = 0; i < 8; ++i) {
    ids.push_back(start_study(*client, small_study(130)));
    REQUIRE(wait_until_final(*client, ids.back())["status"] == "done");
    const StudyBytes b = study_bytes(*client, ids.back());
    bytes = b.detail.size() + b.trials.size() + b.paths.size() + b.events.size();
  }
  CAPTURE(bytes);
  CHECK(bytes > 300 * 1024);   // so that eight are over the 2 MiB
  CHECK(bytes < 1024 * 1024);  // and one with the run is under it
  std::this_thread::sleep_for(300ms);  // the writer applies the size cap after its batch
  const json list = body_json(client->Get("/api/studies"))["studies"];
  CAPTURE(list.dump());
  CHECK(list.size() < ids.size());
  REQUIRE(!list.empty());
  CHECK(list[0]["id"] == ids.back());
  CHECK(client->Get("/api/studies/" + ids.front())->status == 404);
  // The run, older than every study, is still there.
  CHECK(client->Get("/api/runs/" + run)->status == 200);
  CHECK(server.log().find("stored runs and studies are capped by --max-data-mb") != std::string::npos);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("a study takes any done run: one read back from the store, before and after a restart") {
  TempDir data;
  const std::vector<std::string> args = {"--data-dir", data.path};
  json tuned = offline_small();
  tuned["controller"]["kind"] = "kanayama";
  tuned["label"] = "oldest";
  std::string oldest;
  json oldest_doc;
  json body = small_study(3);
  body.erase("base");
  {
    ServerProcess server(args);
    auto client = server.client();
    oldest = start_run(*client, tuned);
    REQUIRE(wait_for_status(*client, oldest, {"done"}) == "done");
    oldest_doc = body_json(client->Get("/api/runs/" + oldest));
    // More done runs than the server keeps in memory (16): the oldest is read from the store.
    std::vector<std::string> later;
    for (int i = 0; i < 17; ++i) later.push_back(start_run(*client, online_small()));
    for (const auto& id : later) REQUIRE(wait_for_status(*client, id, {"done"}, 30s) == "done");
    body["run"] = oldest;
    const json done = wait_until_final(*client, start_study(*client, body));
    CHECK(done["status"] == "done");
    CHECK(done["weights"] == oldest_doc["weights"]);
    CHECK(done["base"] == oldest_doc["config"]);
    // A run that is not done: its status, and why it cannot serve.
    const std::string paced = start_run(*client, long_paced());
    REQUIRE(wait_for_status(*client, paced, {"running"}) == "running");
    body["run"] = paced;
    check_400(client->Post("/api/studies", body.dump(), "application/json"), "run",
              "run " + paced + " is running: a study takes the weights of a done run (wait until it is done)");
    REQUIRE(client->Delete("/api/runs/" + paced));
    check_400(client->Post("/api/studies", body.dump(), "application/json"), "run",
              "run " + paced + " is cancelled: a study takes the weights of a done run");
    std::this_thread::sleep_for(500ms);  // the writer's last batch
    CHECK(server.stop(SIGTERM, 5s));
  }
  ServerProcess server(args);
  auto client = server.client();
  body["run"] = oldest;
  const json done = wait_until_final(*client, start_study(*client, body));
  CHECK(done["status"] == "done");
  CHECK(done["run"] == oldest);
  CHECK(done["kind"] == "kanayama");
  CHECK(done["weights"] == oldest_doc["weights"]);
  CHECK(done["base"] == oldest_doc["config"]);
  // The label came back with the run.
  const json labelled = body_json(client->Get("/api/runs?label=oldest"));
  REQUIRE(labelled["runs"].size() == 1);
  CHECK(labelled["runs"][0]["id"] == oldest);
  CHECK(server.stop(SIGTERM, 5s));
}

TEST_CASE("a study of a run tuned on-line re-tunes by default, tune false only with a warning") {
  ServerProcess server;
  auto client = server.client();
  const std::string run = start_run(*client, online_small());
  REQUIRE(wait_for_status(*client, run, {"done"}) == "done");
  json body = small_study(2);
  body.erase("base");
  body["run"] = run;
  const json tuned = wait_until_final(*client, start_study(*client, body));
  CHECK(tuned["status"] == "done");
  CHECK(tuned["tune"] == true);
  CHECK(tuned["request"]["tune"] == true);
  CHECK(tuned["warnings"] == json::array());

  body["tune"] = false;
  const json fixed = wait_until_final(*client, start_study(*client, body));
  CHECK(fixed["status"] == "done");
  CHECK(fixed["tune"] == false);
  REQUIRE(fixed["warnings"].size() >= 1);
  CHECK(fixed["warnings"][0]["field"] == "tune");
  const std::string message = fixed["warnings"][0]["message"];
  CHECK(message.find("run " + run + "'s last weights, fixed over the whole path") != std::string::npos);

  // An offline run's weights are the tuned controller: its study simulates them by default.
  const std::string offline = start_run(*client, offline_small());
  REQUIRE(wait_for_status(*client, offline, {"done"}) == "done");
  body.erase("tune");
  body["run"] = offline;
  const json plain = wait_until_final(*client, start_study(*client, body));
  CHECK(plain["tune"] == false);
  CHECK(plain["warnings"] == json::array());
  CHECK(server.stop(SIGTERM, 5s));
}

TEST_CASE("a study's request posted again gives the same trials, byte for byte") {
  ServerProcess server;
  auto client = server.client();
  const std::string run = start_run(*client, online_small());
  REQUIRE(wait_for_status(*client, run, {"done"}) == "done");
  json from_run = small_study(3);
  from_run.erase("base");
  from_run["run"] = run;
  for (const json& body : {small_study(6), from_run}) {
    CAPTURE(body.dump());
    const std::string first = start_study(*client, body);
    const json done = wait_until_final(*client, first);
    REQUIRE(done["status"] == "done");
    const json request = done["request"];
    // The distributions as given, not only the fields' names.
    CHECK(request["variations"].size() == body["variations"].size());
    CHECK(request["variations"][0] == body["variations"][0]);
    CHECK(request["seed"] == 4);
    CHECK(request["trials"] == body["trials"]);
    CHECK_FALSE(request.contains("run"));
    const std::string again = start_study(*client, request);
    const json redone = wait_until_final(*client, again);
    REQUIRE(redone["status"] == "done");
    CHECK(redone["request"] == request);
    CHECK(get_text(*client, "/api/studies/" + again + "/trials") ==
          get_text(*client, "/api/studies/" + first + "/trials"));
    CHECK(redone["summary"] == done["summary"]);
  }
  CHECK(server.stop(SIGTERM, 5s));
}

TEST_CASE("a study's integers follow the one rule: integers or exact integral floats up to 2^53") {
  ServerProcess server;
  auto client = server.client();
  json body = small_study(2);
  body["seed"] = 3.0;
  body["trials"] = 2.0;
  const json done = wait_until_final(*client, start_study(*client, body));
  CHECK(done["seed"] == 3);
  CHECK(done["trials"] == 2);
  body["seed"] = json::parse("18446744073709551615");
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "seed",
            "seed must be an integer in [0, 9007199254740992], got 18446744073709551615");
  body["seed"] = json::parse("9007199254740993.0");
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "seed",
            "got the float 9007199254740992: a float of 2^53 or more is not exact");
  body["seed"] = 1;
  body["base"]["pso"]["seed"] = json::parse("9007199254740993.0");
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "base.pso.seed",
            "not exact; write it without a decimal point");
  body["base"]["pso"].erase("seed");
  body["trials"] = 2.5;
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "trials",
            "trials must be an integer, got 2.5");
  body["trials"] = 2;
  body.erase("base");
  body["run"] = 1.5;
  check_400(client->Post("/api/studies", body.dump(), "application/json"), "run", "run must be an integer");
  CHECK(server.stop(SIGTERM, 5s));
}

TEST_CASE("concurrent POSTs take at most --max-runs + --max-queued places, runs and studies alike") {
  // The queue's places are reserved under the lock that checks the cap: 60 POSTs at once (runs
  // and studies, into a store whose writes take time) are accepted at most 1 + 5 times, and
  // every refusal is a 503. Before, the cap was checked, the lock released for the store's
  // write, and the job queued after it, so concurrent POSTs got past the cap.
  TempDir data;
  ServerProcess server({"--max-runs", "1", "--max-queued", "5", "--data-dir", data.path});
  auto client = server.client();
  // The one slot is taken first, so that every accepted POST below waits in the queue.
  const std::string blocker = start_run(*client, long_busy());
  REQUIRE(wait_for_status(*client, blocker, {"running"}) == "running");
  constexpr int kPosts = 60;
  std::vector<int> statuses(kPosts, 0);
  std::vector<std::thread> posters;
  std::atomic<int> ready{0};
  for (int i = 0; i < kPosts; ++i) {
    posters.emplace_back([&, i] {
      auto own = server.client(30s);
      const bool study = i % 3 == 2;
      const std::string body = study ? long_study().dump() : long_busy().dump();
      ++ready;
      while (ready.load() < kPosts) std::this_thread::yield();
      auto res = own->Post(study ? "/api/studies" : "/api/runs", body, "application/json");
      statuses[static_cast<std::size_t>(i)] = res ? res->status : -1;
    });
  }
  for (auto& t : posters) t.join();
  const int accepted = static_cast<int>(std::count(statuses.begin(), statuses.end(), 201));
  const int refused = static_cast<int>(std::count(statuses.begin(), statuses.end(), 503));
  MESSAGE("accepted " << accepted << " of " << kPosts << " concurrent POSTs, refused " << refused);
  CHECK(accepted + refused == kPosts);
  // The blocker runs for minutes: nothing left the queue meanwhile.
  CHECK(accepted == 5);
  const json runs = body_json(client->Get("/api/runs?limit=100"));
  int queued = 0;
  for (const json& run : runs["runs"]) queued += run["status"] == "queued" ? 1 : 0;
  const json studies = body_json(client->Get("/api/studies"));
  CAPTURE(studies.dump());
  for (const json& study : studies["studies"]) {
    queued += study["status"] == "queued" ? 1 : 0;
  }
  CAPTURE(runs.dump());
  CHECK(queued == accepted);
  CHECK(server.stop(SIGTERM, 5s));
}
