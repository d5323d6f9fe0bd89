// JobTable and RunManager in-process: recovery from a store, retention (--max-finished per kind,
// hidden at once; --max-data-mb studies first), the find/drop race, the queue's cap under
// concurrent submissions, and concurrent touches and flushes (for TSan).
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "cdnc/server/server_config.hpp"
#include "jobs/job_table.hpp"
#include "jobs/run_manager.hpp"
#include "jobs/study_manager.hpp"
#include "store/job_store.hpp"

using namespace cdnc;
using namespace cdnc::server;
using namespace std::chrono_literals;

namespace {

// The tables log every drop and recovery at info; the tests read the store instead.
const bool quiet = (spdlog::set_level(spdlog::level::warn), true);

RunViews plain_views() {
  return {[](const Run& run) { return "{\"id\":\"" + run.id() + "\",\"status\":\"" + to_string(run.status()) + "\"}"; },
          [](const Run& run) {
            return "{\"id\":\"" + run.id() + "\",\"progress\":0.25,\"status\":\"" + to_string(run.status()) + "\"}";
          }};
}

//! A table over `store` with a writer that gathers for 1 ms, recovered and started.
struct Fixture {
  explicit Fixture(JobStore& store, RetentionLimits limits = {}) : table(store, limits, 1ms) {
    table.recover();
    table.start();
  }
  //! A run of this process (never executed), stored once flushed.
  std::shared_ptr<Run> add_run() {
    return table.add(JobKind::run, [&](std::uint64_t number) {
      return std::make_shared<Run>(number, Config{}, 0.0, std::nullopt, "", views, figures);
    });
  }
  //! Adds a run, stores it, cancels it (a final status) and stores that.
  std::shared_ptr<Run> finished_run() {
    auto run = add_run();
    table.touch(run);
    REQUIRE(table.flush());
    REQUIRE(run->cancel());
    REQUIRE(table.flush());
    return run;
  }
  RunViews views = plain_views();
  RunFigures figures;
  JobTable table;
};

std::vector<std::uint64_t> stored_finished(const JobStore& store) { return store.finished(); }

}  // namespace

TEST_CASE("JobTable: ids go on per kind, a final state is stored, a finished run is read back") {
  auto store = make_memory_store();
  Fixture f(*store);
  auto a = f.add_run();
  auto b = f.add_run();
  CHECK(a->id() == "1");
  CHECK(b->id() == "2");
  CHECK(f.table.next_id(JobKind::run) == 3);
  CHECK(f.table.next_id(JobKind::study) == 1);
  f.table.touch(a);
  f.table.touch(b);
  REQUIRE(f.table.flush());
  CHECK(store->next_id() == 3);
  CHECK(store->load(1)->status == "queued");
  CHECK(store->events(1).size() == 1);  // the queued status event
  REQUIRE(a->cancel());
  CHECK_FALSE(a->cancel());  // already final
  REQUIRE(f.table.flush());
  CHECK(store->load(1)->status == "cancelled");
  CHECK(store->load(1)->final);
  CHECK(stored_finished(*store) == std::vector<std::uint64_t>{1});
  // Still in memory (recent), the same object.
  CHECK(f.table.find(JobKind::run, "1") == a);
  CHECK(f.table.find(JobKind::run, "2") == b);
  CHECK(f.table.find(JobKind::run, "3") == nullptr);
  CHECK(f.table.find(JobKind::run, "x") == nullptr);
  CHECK(f.table.find(JobKind::study, "1") == nullptr);
}

TEST_CASE("JobTable::recover: unfinished runs and studies become interrupted, ids go on") {
  auto store = make_memory_store();
  {
    WriteBatch batch;
    RunWrite queued;
    queued.record = {1, "running", false, "{\"id\":\"1\",\"status\":\"running\"}",
                     "{\"id\":\"1\",\"progress\":0.5,\"status\":\"running\"}", std::nullopt, std::nullopt};
    queued.events = {1, {format_event(1, EventType::status, "{\"progress\":0.5,\"status\":\"running\"}")}};
    RunWrite done;
    done.record = {4, "done", true, "{\"id\":\"4\",\"status\":\"done\"}", "{\"id\":\"4\",\"status\":\"done\"}",
                   std::string("{}"), std::string("t\n")};
    batch.runs = {queued, done};
    batch.next_id = 5;
    StudyWrite study;
    study.record = {2, "queued", false, "{\"id\":\"2\",\"status\":\"queued\"}",
                    "{\"completed\":3,\"failed\":1,\"id\":\"2\",\"progress\":0.3,\"status\":\"queued\"}"};
    batch.studies = {study};
    batch.next_study_id = 3;
    store->write(batch);
  }
  Fixture f(*store);
  const auto run = store->load(1);
  REQUIRE(run);
  CHECK(run->status == "interrupted");
  CHECK(run->final);
  CHECK(run->summary == "{\"id\":\"1\",\"status\":\"interrupted\"}");
  const auto events = store->events(1);
  REQUIRE(events.size() == 3);
  CHECK(events[1] == format_event(2, EventType::status, "{\"progress\":0.5,\"status\":\"interrupted\"}"));
  CHECK(events[2].find("event: done") != std::string::npos);
  const auto study = store->load_study(2);
  REQUIRE(study);
  CHECK(study->status == "interrupted");
  CHECK(split_events(store->study_part(2, StudyPart::events)).size() == 2);
  CHECK(f.table.next_id(JobKind::run) == 5);
  CHECK(f.table.next_id(JobKind::study) == 3);
  // Read back from the store, as stored.
  auto loaded = f.table.find(JobKind::run, "4");
  REQUIRE(loaded);
  CHECK(loaded->status() == JobStatus::done);
  CHECK(std::static_pointer_cast<Run>(loaded)->result_csv() == "t\n");
  auto interrupted = f.table.find(JobKind::study, "2");
  REQUIRE(interrupted);
  CHECK(interrupted->status() == JobStatus::interrupted);
  // Recovering again changes nothing: the store is sound.
  f.table.stop();
  Fixture again(*store);
  CHECK(store->events(1).size() == 3);
  CHECK(again.table.next_id(JobKind::run) == 5);
}

TEST_CASE("JobTable retention: --max-finished per kind, hidden as soon as a job ends, dropped once stored") {
  auto store = make_memory_store();
  Fixture f(*store, {2, 0});
  std::vector<std::shared_ptr<Run>> runs;
  for (int i = 0; i < 4; ++i) runs.push_back(f.finished_run());
  CHECK(stored_finished(*store) == std::vector<std::uint64_t>{3, 4});
  CHECK(f.table.find(JobKind::run, "1") == nullptr);
  CHECK(f.table.find(JobKind::run, "2") == nullptr);
  CHECK(f.table.find(JobKind::run, "3") != nullptr);
  // A run that ends hides the oldest at once, before the writer has stored anything.
  auto fifth = f.add_run();
  f.table.touch(fifth);
  REQUIRE(f.table.flush());
  REQUIRE(fifth->cancel());  // touches it; the writer gathers for 1 ms
  CHECK(f.table.find(JobKind::run, "3") == nullptr);
  REQUIRE(f.table.flush());
  CHECK(stored_finished(*store) == std::vector<std::uint64_t>{4, 5});
  bool hidden_listed = false;
  f.table.read(JobKind::run, [&](const JobTable::Active&, auto hidden) { hidden_listed = hidden(3); });
  CHECK_FALSE(hidden_listed);  // dropped, so no longer counted
  CHECK(store->load(3) == std::nullopt);
}

TEST_CASE("JobTable retention: --max-data-mb drops the oldest finished study before any run") {
  auto store = make_memory_store();
  // A cap of one byte: everything finished goes, studies first.
  Fixture f(*store, {1000, 1});
  StudyViews study_views{[](const StudyJob& job, const StudySnapshot&) { return "{\"id\":\"" + job.id() + "\"}"; },
                         [](const StudyJob& job, const StudySnapshot&) { return "{\"id\":\"" + job.id() + "\"}"; }};
  auto views = std::make_shared<const StudyViews>(study_views);
  auto running = f.add_run();
  f.table.touch(running);
  REQUIRE(f.table.flush());
  Study study;
  study.base = Config{};
  study.trials = 1;
  auto job = f.table.add(JobKind::study, [&](std::uint64_t number) {
    return std::make_shared<StudyJob>(number, study, std::nullopt, views);
  });
  f.table.touch(job);
  REQUIRE(f.table.flush());
  REQUIRE(job->cancel());
  REQUIRE(f.table.flush());
  // The study went; the run is active (not finished), so it stays.
  CHECK(store->studies().empty());
  CHECK(store->load(1).has_value());
  REQUIRE(running->cancel());
  REQUIRE(f.table.flush());
  CHECK_FALSE(store->load(1).has_value());
}

TEST_CASE("JobTable: a job dropped while a lookup reads it from the store does not come back") {
  // Lookups of finished runs that are no longer in memory (more than the 16 recent ones) read
  // the store outside the lock, while new runs finish and push the oldest over the cap. Once the
  // drops are done, no dropped id is found, and every kept one is.
  auto store = make_memory_store();
  constexpr int kKept = 20;
  Fixture f(*store, {kKept, 0});
  for (int i = 0; i < kKept; ++i) f.finished_run();
  std::atomic<bool> done{false};
  std::vector<std::thread> readers;
  for (int r = 0; r < 2; ++r) {
    readers.emplace_back([&, r] {
      std::uint64_t id = 1 + static_cast<std::uint64_t>(r);
      while (!done.load()) {
        f.table.find(JobKind::run, std::to_string(id));
        id = id % 60 + 1;
      }
    });
  }
  for (int i = 0; i < 40; ++i) f.finished_run();
  done = true;
  for (auto& t : readers) t.join();
  const auto kept = stored_finished(*store);
  REQUIRE(kept.size() == kKept);
  CHECK(kept.front() == 41);
  for (std::uint64_t id = 1; id <= 60; ++id) {
    CAPTURE(id);
    CHECK((f.table.find(JobKind::run, std::to_string(id)) != nullptr) == (id > 40));
  }
}

TEST_CASE("JobTable: touches from many threads while the writer batches and others flush") {
  auto store = make_memory_store();
  Fixture f(*store);
  std::vector<std::shared_ptr<Run>> runs;
  for (int i = 0; i < 8; ++i) runs.push_back(f.add_run());
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int k = 0; k < 200; ++k) {
        const auto& run = runs[static_cast<std::size_t>((t * 200 + k) % 8)];
        f.table.touch(run);
        if (k % 50 == 0) CHECK(f.table.flush());
        if (k % 70 == 0) f.table.find(JobKind::run, run->id());
      }
    });
  }
  for (auto& t : threads) t.join();
  for (auto& run : runs) run->cancel();
  REQUIRE(f.table.flush());
  CHECK(stored_finished(*store).size() == 8);
  for (std::uint64_t id = 1; id <= 8; ++id) CHECK(store->load(id)->status == "cancelled");
}

TEST_CASE("RunManager: concurrent submissions take at most --max-queued places (+ the one running)") {
  auto store = make_memory_store();
  ServerConfig config;
  config.max_concurrent_runs = 1;
  config.max_queued_jobs = 5;
  config.tuning_threads = 1;
  RunManager manager(config, *store, plain_views());
  // A run of minutes: offline, 100 particles, 3000 iterations. It never ends in this test.
  Config busy;
  busy.tuning.mode = TuningMode::offline;
  busy.pso.particles = 100;
  busy.pso.iterations = 3000;
  constexpr int kSubmitters = 60;
  std::atomic<int> accepted{0}, refused{0}, ready{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kSubmitters; ++i) {
    threads.emplace_back([&] {
      ++ready;
      while (ready.load() < kSubmitters) std::this_thread::yield();
      try {
        manager.submit(busy, 0.0);
        ++accepted;
      } catch (const QueueFull&) {
        ++refused;
      }
    });
  }
  for (auto& t : threads) t.join();
  MESSAGE("accepted " << accepted.load() << " of " << kSubmitters);
  CHECK(accepted + refused == kSubmitters);
  CHECK(accepted >= 5);
  CHECK(accepted <= 6);  // five queued, and one the worker may have taken meanwhile
  CHECK(manager.counts().queued <= 5);
  manager.stop();
  CHECK(stored_finished(*store).size() == static_cast<std::size_t>(accepted.load()));
}
