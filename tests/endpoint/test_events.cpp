// Server-sent events: the order and content of a run's events, replay for a late subscriber,
// Last-Event-ID, pacing, keep-alive, many subscribers, and subscribers that leave early.
#include <doctest/doctest.h>

#include <atomic>
#include <thread>

#include "server_process.hpp"

using namespace endpoint;

namespace {

//! Ids 1, 2, 3 … in order, `done` last and only once, every data line JSON.
void check_well_formed(const SseStream& stream) {
  CHECK(stream.status == 200);
  CHECK(stream.content_type.rfind("text/event-stream", 0) == 0);
  CHECK_FALSE(stream.malformed);
  REQUIRE_FALSE(stream.events.empty());
  for (std::size_t i = 0; i < stream.events.size(); ++i) {
    CAPTURE(i);
    CHECK(stream.events[i].id == i + 1);
    CHECK(stream.events[i].data.is_object());
    if (i + 1 < stream.events.size()) CHECK(stream.events[i].event != "done");
  }
  CHECK(stream.saw_done);
  CHECK(stream.events.back().event == "done");
}

std::vector<std::uint64_t> ids_of(const SseStream& stream) {
  std::vector<std::uint64_t> ids;
  for (const auto& e : stream.events) ids.push_back(e.id);
  return ids;
}

std::vector<const SseEvent*> of_type(const SseStream& stream, const std::string& type) {
  std::vector<const SseEvent*> events;
  for (const auto& e : stream.events) {
    if (e.event == type) events.push_back(&e);
  }
  return events;
}

}  // namespace

TEST_CASE("an offline run streams status, iterations, then the samples of the best run, then done") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_run(*client, offline_small());
  const SseStream stream = read_events(server.port(), id);
  check_well_formed(stream);

  const auto& events = stream.events;
  CHECK(events[0].event == "status");
  CHECK(events[0].data["status"] == "queued");
  CHECK(events[1].event == "status");
  CHECK(events[1].data["status"] == "running");

  const auto iterations = of_type(stream, "iteration");
  const auto samples = of_type(stream, "sample");
  REQUIRE(iterations.size() == 3);
  REQUIRE(samples.size() == 20);
  double previous = 1e300;
  for (std::size_t i = 0; i < iterations.size(); ++i) {
    CHECK(iterations[i]->data["iteration"] == i + 1);
    const double best = iterations[i]->data["best_mse"].get<double>();
    CHECK(best <= previous);
    previous = best;
  }
  CHECK(iterations.back()->id < samples.front()->id);  // search first, then the tuned run

  const json result = body_json(client->Get("/api/runs/" + id + "/result"));
  for (std::size_t k = 0; k < samples.size(); ++k) {
    CAPTURE(k);
    const json& row = samples[k]->data;
    CHECK(row.size() == 17);
    for (const auto& [name, values] : result["samples"].items()) {
      const std::string& column = name;  // clang 14 cannot capture a structured binding
      CAPTURE(column);
      CHECK(row[column] == values[k]);
    }
  }

  double progress = 0;
  for (const auto* status : of_type(stream, "status")) {
    CHECK(status->data["progress"].get<double>() >= progress);
    progress = status->data["progress"].get<double>();
  }
  const auto& last_status = events[events.size() - 2];
  CHECK(last_status.event == "status");
  CHECK(last_status.data == json{{"status", "done"}, {"progress", 1.0}});
  CHECK(events.back().data["status"] == "done");
  CHECK(events.back().data["mse"] == result["mse"]);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("an online run sends one sample event per sample") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_run(*client, online_small());
  const SseStream stream = read_events(server.port(), id);
  check_well_formed(stream);
  CHECK(of_type(stream, "sample").size() == 10);
  CHECK(of_type(stream, "iteration").empty());
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("swarm events: one per offline iteration (none for the tuned run's samples), equal to the result's swarm") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_run(*client, offline_small());
  const SseStream stream = read_events(server.port(), id);
  check_well_formed(stream);
  const auto swarm = of_type(stream, "swarm");
  const auto iterations = of_type(stream, "iteration");
  const auto samples = of_type(stream, "sample");
  REQUIRE(swarm.size() == 3);
  REQUIRE(iterations.size() == 3);
  const json result = body_json(client->Get("/api/runs/" + id + "/result"));
  const json& columns = result["swarm"];
  REQUIRE(columns.is_object());
  CHECK(columns.size() == 6);
  for (std::size_t i = 0; i < swarm.size(); ++i) {
    CAPTURE(i);
    const json& data = swarm[i]->data;
    CHECK(data.size() == 6);
    CHECK(data["iteration"] == i + 1);
    CHECK(swarm[i]->id > iterations[i]->id);  // after its iteration (a status may come between)
    if (i + 1 < swarm.size()) CHECK(swarm[i]->id < iterations[i + 1]->id);
    CHECK(swarm[i]->id < samples.front()->id);
    for (const char* key : {"iteration", "best_fitness", "mean_fitness", "worst_fitness", "diversity", "best_weights"}) {
      CAPTURE(key);
      CHECK(data[key] == columns[key][i]);
    }
    CHECK(data["best_weights"].size() == 17);
    CHECK(data["best_fitness"].get<double>() <= data["mean_fitness"].get<double>());
    CHECK(data["mean_fitness"].get<double>() <= data["worst_fitness"].get<double>());
  }
  CHECK(columns["best_weights"].back() == result["weights"]);
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("swarm events: one per online sample, just before it, at its time") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_run(*client, online_small());
  const SseStream stream = read_events(server.port(), id);
  check_well_formed(stream);
  const auto swarm = of_type(stream, "swarm");
  const auto samples = of_type(stream, "sample");
  REQUIRE(swarm.size() == 10);
  REQUIRE(samples.size() == 10);
  const json result = body_json(client->Get("/api/runs/" + id + "/result"));
  for (std::size_t k = 0; k < swarm.size(); ++k) {
    CAPTURE(k);
    const json& data = swarm[k]->data;
    CHECK(data.size() == 6);
    CHECK(data["t"] == samples[k]->data["t"]);
    CHECK(swarm[k]->id < samples[k]->id);
    if (k > 0) CHECK(swarm[k]->id > samples[k - 1]->id);
    CHECK(data["diversity"] == result["swarm"]["diversity"][k]);
    CHECK(data["best_weights"] == result["swarm"]["best_weights"][k]);
  }
  CHECK(result["swarm"]["t"] == result["samples"]["t"]);
  CHECK_FALSE(result["swarm"].contains("iteration"));
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("Last-Event-ID resumes after that id") {
  ServerProcess server;
  auto client = server.client();
  const std::string id = start_run(*client, offline_small());
  const SseStream full = read_events(server.port(), id);
  check_well_formed(full);
  REQUIRE(full.events.size() > 10);

  for (std::uint64_t after : {std::uint64_t{0}, std::uint64_t{3}, std::uint64_t{10},
                              static_cast<std::uint64_t>(full.events.size() - 1)}) {
    CAPTURE(after);
    const SseStream header =
        read_events(server.port(), id, {{"Last-Event-ID", std::to_string(after)}});
    const SseStream query = read_events(server.port(), id, {}, SIZE_MAX,
                                        "?last_event_id=" + std::to_string(after));
    for (const SseStream* resumed : {&header, &query}) {
      REQUIRE(resumed->events.size() == full.events.size() - after);
      CHECK(resumed->events.front().id == after + 1);
      CHECK(resumed->events.back().event == "done");
      for (std::size_t i = 0; i < resumed->events.size(); ++i) {
        CHECK(resumed->events[i].data == full.events[after + i].data);
      }
    }
  }
  // Resuming at or after the last event: its done again, then the stream closes (a client that
  // saw the end, or holds ids a crashed server never kept, ends as one that read it all).
  for (const std::uint64_t after : {full.events.size(), full.events.size() + 7}) {
    CAPTURE(after);
    const SseStream after_all = read_events(server.port(), id, {{"Last-Event-ID", std::to_string(after)}});
    CHECK(after_all.status == 200);
    REQUIRE(after_all.events.size() == 1);
    CHECK(after_all.saw_done);
    CHECK(after_all.events[0].id == full.events.size());
    CHECK(after_all.events[0].raw == full.events.back().raw);
  }
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("a late subscriber gets the whole history, then live events, and samples are paced") {
  ServerProcess server;
  auto client = server.client();
  json body = offline_small();
  body["realtime_factor"] = 4.0;  // 20 samples 0.1 s apart: 0.475 s from first to last
  const auto posted = Clock::now();
  const std::string id = start_run(*client, body);

  SseStream early;
  std::thread early_reader([&] { early = read_events(server.port(), id); });
  // Join once some samples have gone out, so that part of the stream is history.
  const auto deadline = Clock::now() + 5s;
  while (Clock::now() < deadline) {
    const json run = body_json(client->Get("/api/runs/" + id));
    if (run["progress"].get<double>() > 0.85 && run["status"] == "running") break;
    std::this_thread::sleep_for(5ms);
  }
  const json mid = body_json(client->Get("/api/runs/" + id));
  CHECK(mid["status"] == "running");
  const SseStream late = read_events(server.port(), id);
  early_reader.join();

  check_well_formed(early);
  check_well_formed(late);
  CHECK(ids_of(late) == ids_of(early));
  for (std::size_t i = 0; i < late.events.size() && i < early.events.size(); ++i) {
    CHECK(late.events[i].data == early.events[i].data);
  }

  // Pacing: sample k goes out no earlier than t_k / factor after the first, which itself goes
  // out after the POST. (Measured from the first arrival, a late first delivery would skew it.)
  const auto samples = of_type(early, "sample");
  REQUIRE(samples.size() == 20);
  const double t0 = samples.front()->data["t"].get<double>();
  for (const auto* sample : samples) {
    const double due = (sample->data["t"].get<double>() - t0) / 4.0;
    const double seen = std::chrono::duration<double>(sample->received - posted).count();
    CAPTURE(due);
    CHECK(seen >= due);
  }
  const double span =
      std::chrono::duration<double>(samples.back()->received - samples.front()->received).count();
  CHECK(span > 0.3);  // unpaced, 20 samples would take a few milliseconds
  CHECK_TIMING(span < 2.0, "samples spanned " << span << " s (0.475 s due)");
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("an idle stream gets keep-alive comments") {
  // One worker busy with a long run: the second stays queued, and its stream is idle.
  ServerProcess server({"--max-runs", "1"});
  auto client = server.client();
  const std::string busy = start_run(*client, long_busy());
  const std::string idle = start_run(*client, online_small());
  REQUIRE(wait_for_status(*client, idle, {"queued"}) == "queued");

  SseStream stream;
  std::thread reader([&] { stream = read_events(server.port(), idle); });
  std::this_thread::sleep_for(1000ms);  // keep-alive every 0.2 s in these tests: 2 with margin
  REQUIRE(client->Delete("/api/runs/" + idle));
  reader.join();
  check_well_formed(stream);
  CHECK(stream.keep_alive_comments >= 2);
  CHECK(stream.events.front().data["status"] == "queued");
  CHECK(stream.events.back().data["status"] == "cancelled");
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("64 subscribers each receive every event while /api/health answers within 250 ms") {
  ServerProcess server;
  auto client = server.client();
  json body = offline_small();
  body["realtime_factor"] = 2.0;  // about a second of samples
  const std::string id = start_run(*client, body);

  constexpr int kSubscribers = 64;
  std::vector<SseStream> streams(kSubscribers);
  std::atomic<int> finished{0};
  std::vector<std::thread> readers;
  for (int i = 0; i < kSubscribers; ++i) {
    readers.emplace_back([&, i] {
      streams[i] = read_events(server.port(), id);
      ++finished;
    });
  }
  double worst_ms = 0;
  int probes = 0;
  while (finished.load() < kSubscribers) {
    const auto start = Clock::now();
    auto health = client->Get("/api/health");
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    REQUIRE(health);
    CHECK(health->status == 200);
    worst_ms = std::max(worst_ms, ms);
    ++probes;
    std::this_thread::sleep_for(10ms);
  }
  for (auto& reader : readers) reader.join();
  CAPTURE(probes);
  // Every probe answered 200 (checked above); how fast, and how many fit in the run, is timing.
  CHECK_TIMING(worst_ms < latency_budget_ms(), "worst health probe " << worst_ms << " ms");
  CHECK_TIMING(probes > 5, probes << " health probes during the run");
  CHECK(probes >= 1);
  const SseStream reference = read_events(server.port(), id);
  check_well_formed(reference);
  for (int i = 0; i < kSubscribers; ++i) {
    CAPTURE(i);
    check_well_formed(streams[i]);
    CHECK(ids_of(streams[i]) == ids_of(reference));
  }
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("clients that disconnect mid-stream do not disturb the run or other subscribers") {
  ServerProcess server({"--log-level", "debug"});
  auto client = server.client();
  const std::string id = start_run(*client, long_paced());  // a sample every 0.1 s
  REQUIRE(wait_for_status(*client, id, {"running"}) == "running");

  constexpr int kLeavers = 8;
  std::vector<std::thread> leavers;
  std::vector<SseStream> partial(kLeavers);
  for (int i = 0; i < kLeavers; ++i) {
    leavers.emplace_back([&, i] { partial[i] = read_events(server.port(), id, {}, 2 + i); });
  }
  for (auto& t : leavers) t.join();
  for (int i = 0; i < kLeavers; ++i) {
    CAPTURE(i);
    CHECK(partial[i].events.size() == static_cast<std::size_t>(2 + i));
    CHECK_FALSE(partial[i].saw_done);
  }

  // The server notices each departure at its next writes (events or keep-alive comments) and
  // frees the stream's thread.
  auto departures = [&] {
    const std::string log = server.log();
    int count = 0;
    for (std::size_t at = 0; (at = log.find("disconnected", at)) != std::string::npos; ++at) ++count;
    return count;
  };
  const auto deadline = Clock::now() + 3s;
  while (departures() < kLeavers && Clock::now() < deadline) std::this_thread::sleep_for(20ms);
  CHECK(departures() == kLeavers);

  // The run is still live: a new subscriber gets the history and then new samples.
  const json before = body_json(client->Get("/api/runs/" + id));
  CHECK(before["status"] == "running");
  const auto live_from = Clock::now();
  const SseStream next = read_events(server.port(), id, {}, 1);
  const SseStream later = read_events(server.port(), id, {}, 60);
  REQUIRE(later.events.size() == 60);
  CHECK(later.events.back().received - live_from > 200ms);  // some had to be waited for
  CHECK(next.events.front().id == 1);

  auto health = client->Get("/api/health");
  REQUIRE(health);
  CHECK(health->status == 200);
  REQUIRE(client->Delete("/api/runs/" + id));
  CHECK(server.stop(SIGTERM, 2s));
}

TEST_CASE("event data are written as the JSON library writes them, and batching changes no byte") {
  // Runs are deterministic: the same run on a server that writes every event at once and on
  // one that gathers them for 200 ms must stream the same bytes.
  ServerProcess eager({"--event-interval", "0"});
  ServerProcess batched({"--event-interval", "200"});
  for (const json& body : {offline_small(), online_small()}) {
    CAPTURE(body.dump());
    auto eager_client = eager.client();
    auto batched_client = batched.client();
    const SseStream one = read_events(eager.port(), start_run(*eager_client, body));
    const SseStream other = read_events(batched.port(), start_run(*batched_client, body));
    check_well_formed(one);
    check_well_formed(other);
    CHECK(one.text == other.text);
    // The data are the JSON library's own text (sorted keys, its number format), as before
    // they were written without building a JSON tree.
    for (const SseEvent& event : one.events) {
      CAPTURE(event.raw);
      CHECK(event.raw == event.data.dump());
    }
    CHECK(of_type(one, "sample").size() > 1);
    CHECK(of_type(one, "swarm").size() > 1);
  }
  CHECK(eager.stop(SIGTERM, 2s));
  CHECK(batched.stop(SIGTERM, 2s));
}

TEST_CASE("a busy run's events go out in batches, at most one write an --event-interval") {
  // 20 samples 25 ms apart (0.475 s): written as they come, nearly each is a read of its own;
  // gathered for 200 ms, the whole run takes a handful of writes (the first at once, `done`
  // at once).
  auto paced = [](int interval_ms) {
    ServerProcess server({"--event-interval", std::to_string(interval_ms)});
    auto client = server.client();
    json body = offline_small();
    body["realtime_factor"] = 4.0;
    const SseStream stream = read_events(server.port(), start_run(*client, body));
    check_well_formed(stream);
    CHECK(server.stop(SIGTERM, 2s));
    return stream;
  };
  const SseStream eager = paced(0);
  const SseStream batched = paced(200);
  CHECK(ids_of(eager) == ids_of(batched));
  CAPTURE(eager.deliveries);
  CAPTURE(batched.deliveries);
  CHECK_TIMING(eager.deliveries >= 15, eager.deliveries << " deliveries unbatched");
  CHECK(batched.deliveries <= 10);
}
