// The run manager (run_manager.hpp): recovery, submission, the workers' queue shared with studies,
// cancellation, and how runs are written to the job table and kept. A run's execution is
// run_execution.cpp.
#include "jobs/run_manager.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "cdnc/io/json.hpp"
#include "store/job_store.hpp"

namespace cdnc::server {

namespace {

using io::json;

}  // namespace

// ---------------------------------------------------------------------------------------------
// RunManager

namespace {

//! Finished runs kept in memory after the store has them, so that a client that just watched a
//! run finish reads its result without a trip to the store.
constexpr std::size_t kRecentRuns = 16;
constexpr const char* kCapMessage = "finished runs are capped by --max-finished";
constexpr const char* kInterruptedError =
    "the server stopped before the run finished (it was killed or crashed)";

}  // namespace

RunManager::RunManager(const ServerConfig& config, JobStore& store, RunViews views)
    : config_(resolved(config)),
      store_(store),
      views_(std::move(views)),
      pool_(config_.tuning_threads),
      table_(store_, config_.max_finished_runs, table_hooks()) {
  recover();
  table_.start();
  workers_.reserve(static_cast<std::size_t>(config_.max_concurrent_runs));
  for (int i = 0; i < config_.max_concurrent_runs; ++i) workers_.emplace_back([this] { work(); });
}

RunManager::~RunManager() { stop(); }

std::string RunManager::store_location() const { return store_.location(); }

void RunManager::recover() {
  std::uint64_t next_id = std::max<std::uint64_t>(store_.next_id(), 1);
  WriteBatch batch;
  for (std::uint64_t id : store_.unfinished()) {
    auto record = store_.load(id);
    if (!record) continue;
    const std::uint64_t events = store_.events(id).size();
    next_id = std::max(next_id, id + 1);
    const std::string was = record->status;
    const json stored =
        interrupt_documents(record->summary, record->detail, kInterruptedError).value("progress", json(0.0));
    const double progress = stored.is_number() ? stored.get<double>() : std::nan("");
    record->status = to_string(RunStatus::interrupted);
    record->final = true;
    RunWrite write{*record, {events + 1, {}}};
    write.events.items.push_back(format_event(events + 1, EventType::status,
                                              run_status_data(RunStatus::interrupted, progress)));
    write.events.items.push_back(format_event(events + 2, EventType::done,
                                        json{{"status", to_string(RunStatus::interrupted)},
                                             {"mse", nullptr},
                                             {"error", kInterruptedError}}
                                            .dump()));
    batch.runs.push_back(std::move(write));
    spdlog::warn("run {} was {} when the server stopped: now interrupted", id, was);
  }
  batch.next_id = next_id;
  store_.write(batch);
  // Compare groups are not reused either: the next one follows the largest stored.
  for (const RunRecord& record : store_.list(0, std::numeric_limits<std::int64_t>::max())) {
    const json group = json::parse(record.summary).value("group", json(nullptr));
    if (group.is_number_unsigned()) {
      next_group_ = std::max(next_group_, group.get<std::uint64_t>() + 1);
    }
  }
  table_.recovered(next_id, store_.finished());
  enforce_retention();
  spdlog::info("runs kept in {}: {} finished, next id {}", store_.location(),
               store_.finished().size(), next_id);
}

std::shared_ptr<Run> RunManager::submit(const Config& config, double realtime_factor,
                                       const std::string& label) {
  return submit_group_impl({config}, realtime_factor, false, label).front();
}

std::vector<std::shared_ptr<Run>> RunManager::submit_group(const std::vector<Config>& configs,
                                                           double realtime_factor,
                                                           const std::string& label) {
  return submit_group_impl(configs, realtime_factor, true, label);
}

std::vector<std::shared_ptr<Run>> RunManager::submit_group_impl(const std::vector<Config>& configs,
                                                                double realtime_factor,
                                                                bool grouped,
                                                                const std::string& label) {
  std::vector<std::shared_ptr<Run>> runs;
  {
    std::lock_guard lock(mutex_);
    if (stopping_) throw ShuttingDown();
    if (static_cast<int>(queue_.size() + configs.size()) > config_.max_queued_runs) {
      const std::string group_size =
          configs.size() > 1 ? ", and this group needs " + std::to_string(configs.size()) : std::string();
      throw QueueFull("too many queued runs (at most " + std::to_string(config_.max_queued_runs) +
                      group_size + "); try again when one has started");
    }
    const std::optional<std::uint64_t> group =
        grouped ? std::optional<std::uint64_t>(next_group_++) : std::nullopt;
    for (const Config& config : configs) {
      runs.push_back(table_.add([&](std::uint64_t number) {
        auto run = std::make_shared<Run>(std::to_string(number), config, realtime_factor, group, label);
        std::lock_guard run_lock(run->mutex_);
        run->publish_status_locked();
        return run;
      }));
    }
  }
  for (const auto& run : runs) table_.touch(run);
  // The runs are in the store (and their ids taken for good) before anyone hears of them.
  if (!table_.flush()) {
    for (const auto& run : runs) cancel(run);
    throw StoreError("cannot store the run in " + store_.location() + " (see the server log)");
  }
  {
    std::lock_guard lock(mutex_);
    for (const auto& run : runs) queue_.push_back({run, nullptr});
  }
  for (const auto& run : runs) {
    queued_.notify_one();
    const Config& config = run->config();
    spdlog::info("run {} queued ({}, {}, {} particles, {} iterations, {} samples, realtime_factor {}{})",
                 run->id(), to_string(config.controller.kind), to_string(config.tuning.mode),
                 config.pso.particles, config.pso.iterations, sample_count(config), realtime_factor,
                 run->group() ? fmt::format(", group {}", *run->group()) : std::string());
  }
  return runs;
}

void SolveTimes::observe(double seconds) {
  const auto bucket = std::lower_bound(kBuckets.begin(), kBuckets.end(), seconds);
  if (bucket != kBuckets.end()) ++counts[static_cast<std::size_t>(bucket - kBuckets.begin())];
  ++count;
  sum += seconds;
}

SolveTimes RunManager::solve_times() const {
  std::lock_guard lock(solve_times_mutex_);
  return solve_times_;
}

std::shared_ptr<Run> RunManager::find(const std::string& id) const { return table_.find(id); }

std::vector<RunListing> RunManager::page(std::uint64_t before, std::size_t limit) const {
  std::vector<RunListing> listing;
  auto records = store_.list(before, limit);
  table_.read([&](const JobTable<Run>::Changes& active, const std::vector<std::uint64_t>& over) {
    for (auto& record : records) {
      if (std::find(over.begin(), over.end(), record.id) != over.end()) continue;
      RunListing entry;
      if (auto it = active.find(record.id); it != active.end()) entry.live = it->second;
      if (!entry.live) entry.summary = std::move(record.summary);
      listing.push_back(std::move(entry));
    }
  });
  return listing;
}

RunCounts RunManager::counts() const {
  RunCounts counts;
  for (RunStatus s : {RunStatus::queued, RunStatus::running, RunStatus::done, RunStatus::failed,
                      RunStatus::cancelled, RunStatus::interrupted}) {
    counts.by_status[to_string(s)] = 0;
  }
  std::set<std::uint64_t> live;
  {
    std::lock_guard lock(mutex_);
    counts.queued = static_cast<std::size_t>(
        std::count_if(queue_.begin(), queue_.end(), [](const QueueEntry& e) { return e.run != nullptr; }));
  }
  table_.read([&](const JobTable<Run>::Changes& active, const std::vector<std::uint64_t>&) {
    for (const auto& [id, run] : active) {
      ++counts.by_status[to_string(run->snapshot().status)];
      live.insert(id);
    }
  });
  for (const auto& [id, status] : store_.statuses()) {
    if (!live.count(id)) ++counts.by_status[status];
  }
  return counts;
}

bool RunManager::cancel(const std::shared_ptr<Run>& run) {
  RunStatus previous{};
  {
    std::lock_guard lock(run->mutex_);
    previous = run->state_.status;
    if (is_final(previous)) return false;
    run->cancel_ = true;
    run->finish_locked(RunStatus::cancelled);
  }
  run->cancelled_.notify_all();
  if (previous == RunStatus::queued) {
    std::lock_guard lock(mutex_);
    queue_.erase(std::remove_if(queue_.begin(), queue_.end(),
                                [&](const QueueEntry& e) { return e.run == run; }),
                 queue_.end());
  }
  table_.touch(run);
  spdlog::info("run {} cancelled (was {})", run->id(), to_string(previous));
  return true;
}

void RunManager::begin_stop() {
  std::vector<std::shared_ptr<Run>> runs;
  std::vector<std::shared_ptr<QueuedWork>> work = {};
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    stopping_ = true;
    runs = table_.active();
    for (auto& entry : queue_) {
      if (entry.work) work.push_back(std::move(entry.work));
    }
    queue_.erase(std::remove_if(queue_.begin(), queue_.end(),
                                [](const QueueEntry& e) { return e.run == nullptr; }),
                 queue_.end());
    work.insert(work.end(), running_work_.begin(), running_work_.end());
  }
  queued_.notify_all();
  for (auto& run : runs) cancel(run);
  // Streams send only stored events: the cancelled runs' final ones are stored at once, within
  // the moment a stopping server gives its streams to end.
  table_.flush();
  // Studies end like runs: cancelled, their streams closed with the final events.
  for (auto& w : work) w->cancel();
}

void RunManager::submit_work(std::shared_ptr<QueuedWork> work) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) throw ShuttingDown();
    if (static_cast<int>(queue_.size()) >= config_.max_queued_runs) {
      throw QueueFull("too many queued runs and studies (at most " +
                      std::to_string(config_.max_queued_runs) + "); try again when one has started");
    }
    queue_.push_back({nullptr, std::move(work)});
  }
  queued_.notify_one();
}

bool RunManager::withdraw(const std::shared_ptr<QueuedWork>& work) {
  std::lock_guard lock(mutex_);
  const auto it = std::find_if(queue_.begin(), queue_.end(),
                               [&](const QueueEntry& e) { return e.work == work; });
  if (it == queue_.end()) return false;
  queue_.erase(it);
  return true;
}

void RunManager::set_data_trimmer(std::function<bool()> trimmer) {
  std::lock_guard lock(trimmer_mutex_);
  trimmer_ = std::move(trimmer);
}

void RunManager::stop() {
  begin_stop();
  for (auto& worker : workers_) {
    if (worker.joinable()) worker.join();
  }
  std::list<PacedThread> paced;
  {
    std::lock_guard lock(mutex_);
    paced.swap(paced_);
  }
  for (auto& p : paced) p.thread.join();
  table_.stop();
}

std::size_t RunManager::paced_slots() const {
  return static_cast<std::size_t>(std::max(8, 4 * config_.max_concurrent_runs));
}

bool RunManager::paced_entry(const QueueEntry& entry) {
  return entry.run && entry.run->realtime_factor() > 0;
}

std::deque<RunManager::QueueEntry>::iterator RunManager::next_entry_locked() {
  // First come, first served, but a paced run waits only for a paced slot, never for a worker.
  return std::find_if(queue_.begin(), queue_.end(), [&](const QueueEntry& e) {
    return !paced_entry(e) || paced_running_ < paced_slots();
  });
}

void RunManager::start_paced_locked(std::shared_ptr<Run> run) {
  // Join the paced threads that have ended (their runs are final) before adding one.
  for (auto it = paced_.begin(); it != paced_.end();) {
    if (it->ended->load()) {
      it->thread.join();
      it = paced_.erase(it);
    } else {
      ++it;
    }
  }
  ++paced_running_;
  auto ended = std::make_shared<std::atomic<bool>>(false);
  paced_.push_back({std::thread([this, run = std::move(run), ended] {
                      execute(run);
                      {
                        std::lock_guard lock(mutex_);
                        --paced_running_;
                        ended->store(true);
                      }
                      queued_.notify_all();  // a paced run may wait for this slot
                    }),
                    ended});
}

void RunManager::work() {
  for (;;) {
    QueueEntry next;
    {
      std::unique_lock lock(mutex_);
      queued_.wait(lock, [&] { return stopping_ || next_entry_locked() != queue_.end(); });
      if (stopping_) return;
      const auto it = next_entry_locked();
      next = std::move(*it);
      queue_.erase(it);
      if (paced_entry(next)) {
        // A paced run sleeps between its samples most of the time: it gets a thread of its own
        // (one of paced_slots()), and this worker takes the next entry at once.
        start_paced_locked(std::move(next.run));
        continue;
      }
      if (next.work) running_work_.push_back(next.work);
    }
    if (next.run) {
      execute(next.run);
      continue;
    }
    next.work->execute(pool_);
    std::lock_guard lock(mutex_);
    running_work_.erase(std::find(running_work_.begin(), running_work_.end(), next.work));
  }
}

JobTable<Run>::Hooks RunManager::table_hooks() {
  JobTable<Run>::Hooks hooks;
  hooks.noun = "run";
  hooks.plural = "runs";
  hooks.ids = kRunIds;
  hooks.recent = kRecentRuns;
  hooks.add_changes = [this](WriteBatch& batch, std::uint64_t id, Run& run) {
    RunWrite w;
    const RunSnapshot state = run.snapshot();
    w.record.id = id;
    w.record.status = to_string(state.status);
    w.record.final = is_final(state.status);
    w.record.summary = views_.summary(run);
    w.record.detail = views_.detail(run);
    // A final status is set and the log closed under one lock: the events read now are all.
    w.events.first = run.stored_events_ + 1;
    w.events.items = run.events_.events_after(run.stored_events_);
    if (state.status == RunStatus::done && !run.stored_result_) {
      w.record.result = run.result_document();
      w.record.csv = run.result_csv();
    }
    batch.runs.push_back(std::move(w));
    return is_final(state.status);
  };
  hooks.stored = [](const WriteBatch& batch, std::size_t index, Run& run) {
    const RunWrite& w = batch.runs[index];
    run.stored_events_ += w.events.items.size();
    run.events_.mark_stored(run.stored_events_);  // now they may be sent
    if (w.record.result) run.stored_result_ = true;
  };
  hooks.load = [this](std::uint64_t id) -> std::shared_ptr<Run> {
    auto record = store_.load(id);
    if (!record) return nullptr;
    return std::make_shared<Run>(*record, store_.events(id));
  };
  // Streams send only stored events: a batch gathers no longer than a stream would
  // (--event-interval, at most the writer's 100 ms).
  hooks.gather = std::min(config_.event_interval, std::chrono::milliseconds{100});
  hooks.is_final = [](const Run& run) { return is_final(run.snapshot().status); };
  hooks.after_final = [this] { enforce_retention(); };
  return hooks;
}

void RunManager::enforce_retention() {
  table_.enforce_cap(kCapMessage);
  const std::size_t max_bytes = static_cast<std::size_t>(config_.max_data_mb) << 20;
  while (max_bytes > 0 && store_.data_bytes() > max_bytes) {
    {
      // Finished studies go first (README, "Robustness studies").
      std::lock_guard lock(trimmer_mutex_);
      if (trimmer_ && trimmer_()) continue;
    }
    if (!table_.drop_oldest("stored runs are capped by --max-data-mb")) break;
  }
}

}  // namespace cdnc::server
