// Cancellation, the worker limit and queue, and stopping on SIGTERM or SIGINT.
#include <doctest/doctest.h>
#include <sys/wait.h>

#include <thread>

#include "server_process.hpp"

using namespace endpoint;

namespace {

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

TEST_CASE("DELETE cancels a running run within 100 ms and its stream ends with done") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_run(*client, long_paced());
  REQUIRE(wait_for_status(*client, id, {"running"}) == "running");

  SseStream stream;
  std::thread reader([&] { stream = read_events(server.port(), id); });
  std::this_thread::sleep_for(300ms);  // a few samples go out

  const auto start = Clock::now();
  auto cancelled = client->Delete("/api/runs/" + id);
  const double delete_ms = ms_since(start);
  REQUIRE(cancelled);
  CHECK(cancelled->status == 200);
  CHECK(body_json(cancelled)["status"] == "cancelled");
  const json run = body_json(client->Get("/api/runs/" + id));
  const double status_ms = ms_since(start);
  CHECK(run["status"] == "cancelled");
  reader.join();
  CAPTURE(delete_ms);
  CAPTURE(status_ms);
  CHECK_TIMING(status_ms < 100.0, "cancelled in " << status_ms << " ms");

  REQUIRE_FALSE(stream.events.empty());
  const SseEvent& done = stream.events.back();
  CHECK(done.event == "done");
  CHECK(done.data["status"] == "cancelled");
  const double done_ms = std::chrono::duration<double, std::milli>(done.received - start).count();
  CHECK_TIMING(done_ms < 100.0, "done arrived after " << done_ms << " ms");
  CHECK(stream.events.size() > 3);  // it was live before
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("runs beyond --max-runs queue, and cancelling frees the slot for the next") {
  ServerProcess server({"--max-runs", "1"});
  auto client = server.client();
  const std::string first = start_run(*client, long_busy());
  REQUIRE(wait_for_status(*client, first, {"running"}) == "running");
  const std::string second = start_run(*client, long_busy());
  const std::string third = start_run(*client, online_small());
  std::this_thread::sleep_for(100ms);
  CHECK(body_json(client->Get("/api/runs/" + second))["status"] == "queued");
  CHECK(body_json(client->Get("/api/runs/" + third))["status"] == "queued");

  // A queued run is cancelled at once and never starts.
  auto start = Clock::now();
  auto cancelled = client->Delete("/api/runs/" + second);
  REQUIRE(cancelled);
  CHECK(cancelled->status == 200);
  CHECK(body_json(client->Get("/api/runs/" + second))["status"] == "cancelled");
  CHECK(ms_since(start) < 100.0);

  // Cancelling the running one lets the third start and finish.
  start = Clock::now();
  REQUIRE(client->Delete("/api/runs/" + first));
  CHECK(wait_for_status(*client, third, {"done"}, 5s) == "done");
  CHECK(ms_since(start) < 2000.0);
  CHECK(body_json(client->Get("/api/runs/" + second))["status"] == "cancelled");

  const json list = body_json(client->Get("/api/runs"));
  REQUIRE(list["runs"].size() == 3);
  CHECK(list["runs"][0]["id"] == third);
  CHECK(list["runs"][2]["id"] == first);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("SIGTERM stops the server within a second with event streams and connections open") {
  ServerProcess server;
  auto client = server.client();
  const std::string running = start_run(*client, long_paced());
  REQUIRE(wait_for_status(*client, running, {"running"}) == "running");

  constexpr int kStreams = 4;
  std::vector<SseStream> streams(kStreams);
  std::vector<std::thread> readers;
  for (int i = 0; i < kStreams; ++i) {
    readers.emplace_back([&, i] { streams[i] = read_events(server.port(), running); });
  }
  // And an idle keep-alive connection, which httplib would otherwise wait out.
  auto idle = server.client();
  idle->set_keep_alive(true);
  auto health = idle->Get("/api/health");
  REQUIRE(health);
  CHECK(health->status == 200);
  std::this_thread::sleep_for(400ms);
  const auto stopped = server.stop(SIGTERM, 3s);
  REQUIRE(stopped);
  CAPTURE(stopped->count());
  CHECK(stopped->count() < 1000);
  CHECK(WIFEXITED(server.exit_status()));
  CHECK(WEXITSTATUS(server.exit_status()) == 0);
  for (auto& reader : readers) reader.join();
  for (const auto& stream : streams) {
    REQUIRE_FALSE(stream.events.empty());
    CHECK(stream.events.size() > 2);
    // The streams were told: the run ends cancelled.
    CHECK(stream.events.back().event == "done");
    CHECK(stream.events.back().data["status"] == "cancelled");
  }
  CHECK(server.log().find("stopping") != std::string::npos);
}

TEST_CASE("SIGINT stops an idle server within a second") {
  ServerProcess server;
  auto health = server.client()->Get("/api/health");
  REQUIRE(health);
  const auto stopped = server.stop(SIGINT, 3s);
  REQUIRE(stopped);
  CHECK(stopped->count() < 1000);
  CHECK(WIFEXITED(server.exit_status()));
}

TEST_CASE("each request and each run transition is logged") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_run(*client, online_small());
  REQUIRE(wait_for_status(*client, id, {"done"}) == "done");
  REQUIRE(server.stop(SIGTERM, 2s));
  const std::string log = server.log();
  CHECK(log.find("POST /api/runs 201") != std::string::npos);
  CHECK(log.find("GET /api/runs/" + id + " 200") != std::string::npos);
  CHECK(log.find(" ms") != std::string::npos);
  CHECK(log.find("run " + id + " queued") != std::string::npos);
  CHECK(log.find("run " + id + " running") != std::string::npos);
  CHECK(log.find("run " + id + " done") != std::string::npos);
}

TEST_CASE("--help describes the flags and a bad flag is an error") {
  for (const char* flag : {"--help"}) {
    CAPTURE(flag);
    const std::string command = std::string(CDNC_SERVER_BIN) + " " + flag;
    FILE* pipe = popen(command.c_str(), "r");
    REQUIRE(pipe);
    std::string out;
    char buffer[512];
    while (std::size_t n = fread(buffer, 1, sizeof buffer, pipe)) out.append(buffer, n);
    const int status = pclose(pipe);
    CHECK(WEXITSTATUS(status) == 0);
    for (const char* option : {"--host", "--port", "--web-root", "--max-runs", "--max-finished",
                               "--keep-alive", "--event-interval", "--help"}) {
      CHECK(out.find(option) != std::string::npos);
    }
  }
  const std::string bad = std::string(CDNC_SERVER_BIN) + " --port nope 2>/dev/null";
  CHECK(WEXITSTATUS(std::system(bad.c_str())) == 2);
  // Past 250 ms a stream could gather longer than the stop deadline allows.
  const std::string slow = std::string(CDNC_SERVER_BIN) + " --event-interval 251 2>/dev/null";
  CHECK(WEXITSTATUS(std::system(slow.c_str())) == 2);
  // More streams than the stream loop is measured to hold (10,000 and a margin) are refused.
  const std::string many = std::string(CDNC_SERVER_BIN) + " --max-streams 20001 2>/dev/null";
  CHECK(WEXITSTATUS(std::system(many.c_str())) == 2);
}

TEST_CASE("pacing holds no worker: a one-iteration run beside two 0.2x viewers finishes in under 5 s") {
  ServerProcess server;  // the default two workers
  auto client = server.client();
  json paced = json::object();  // the dashboard's default run, watched at 0.2x: ten minutes
  paced["realtime_factor"] = 0.2;
  const std::string first = start_run(*client, paced);
  const std::string second = start_run(*client, paced);
  REQUIRE(wait_for_status(*client, first, {"running"}) == "running");
  REQUIRE(wait_for_status(*client, second, {"running"}) == "running");
  const auto posted = Clock::now();
  const std::string quick = start_run(*client, {{"tuning", {{"mode", "offline"}}}, {"pso", {{"iterations", 1}}}});
  REQUIRE(wait_for_status(*client, quick, {"done"}, 5s) == "done");
  const double seconds = std::chrono::duration<double>(Clock::now() - posted).count();
  CHECK_MESSAGE(seconds < 5.0, "the one-iteration run took " << seconds << " s");
  // The paced runs still run at their pace, and a DELETE still stops them.
  CHECK(body_json(client->Get("/api/runs/" + first))["status"] == "running");
  REQUIRE(client->Delete("/api/runs/" + first));
  REQUIRE(client->Delete("/api/runs/" + second));
  CHECK(body_json(client->Get("/api/runs/" + second))["status"] == "cancelled");
  CHECK(server.stop(SIGTERM, 2s));
}
