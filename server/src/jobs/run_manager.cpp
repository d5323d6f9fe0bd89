// The run manager (run_manager.hpp): submission in the one order (places reserved, stored, then
// queued), the workers' one queue, cancellation and stopping. A run's execution is
// run_execution.cpp; what a run writes to the store is run.cpp; the table is job_table.cpp.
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

RunManager::RunManager(const ServerConfig& config, JobStore& store, RunViews views)
    : config_(resolved(config)),
      store_(store),
      views_(std::move(views)),
      pool_(config_.tuning_threads),
      // Streams send only stored events: a batch gathers no longer than a stream would
      // (--event-interval, at most the writer's 100 ms).
      table_(store_,
             {config_.max_finished_jobs, static_cast<std::size_t>(config_.max_data_mb) << 20},
             std::min(config_.event_interval, std::chrono::milliseconds{100})) {
  table_.recover();
  // Compare groups are not reused either: the next one follows the largest stored.
  for (const RunRecord& record : store_.list(0, std::numeric_limits<std::int64_t>::max())) {
    const json group = json::parse(record.summary).value("group", json(nullptr));
    if (group.is_number_unsigned()) {
      next_group_ = std::max(next_group_, group.get<std::uint64_t>() + 1);
    }
  }
  table_.start();
  workers_.reserve(static_cast<std::size_t>(config_.max_concurrent_runs));
  for (int i = 0; i < config_.max_concurrent_runs; ++i) workers_.emplace_back([this] { work(); });
}

RunManager::~RunManager() { stop(); }

std::string RunManager::store_location() const { return store_.location(); }

std::shared_ptr<Run> RunManager::submit(const Config& config, double realtime_factor,
                                       const std::string& label) {
  auto runs = submit_jobs(JobKind::run, 1, [&](std::uint64_t number) {
    return std::make_shared<Run>(number, config, realtime_factor, std::nullopt, label, views_, figures_);
  });
  return runs.front();
}

std::vector<std::shared_ptr<Run>> RunManager::submit_group(const std::vector<Config>& configs,
                                                           double realtime_factor,
                                                           const std::string& label) {
  std::vector<std::shared_ptr<Run>> runs;
  {
    std::lock_guard lock(mutex_);
    reserve_locked(configs.size(), true);
    const std::uint64_t group = next_group_++;
    for (const Config& config : configs) {
      runs.push_back(table_.add(JobKind::run, [&](std::uint64_t number) {
        return std::make_shared<Run>(number, config, realtime_factor, group, label, views_, figures_);
      }));
    }
  }
  enqueue_stored({runs.begin(), runs.end()}, {runs.begin(), runs.end()});
  return runs;
}

void RunManager::reserve_locked(std::size_t count, bool runs) {
  if (stopping_) throw ShuttingDown();
  if (queue_.size() + reserved_ + count > static_cast<std::size_t>(config_.max_queued_jobs)) {
    const std::string group_size =
        count > 1 ? ", and this group needs " + std::to_string(count) : std::string();
    throw QueueFull(std::string(runs ? "too many queued runs" : "too many queued runs and studies") + " (at most " +
                    std::to_string(config_.max_queued_jobs) + group_size +
                    "); try again when one has started");
  }
  reserved_ += count;
}

void RunManager::enqueue_stored(const std::vector<std::shared_ptr<Job>>& jobs,
                                const std::vector<std::shared_ptr<QueuedWork>>& work) {
  for (const auto& job : jobs) table_.touch(job);
  // The jobs are in the store (and their ids taken for good) before anyone hears of them.
  const bool stored = table_.flush();
  {
    std::lock_guard lock(mutex_);
    reserved_ -= jobs.size();
    if (stored) queue_.insert(queue_.end(), work.begin(), work.end());
  }
  if (!stored) {
    for (const auto& job : jobs) job->cancel();
    const std::string what = jobs.size() == 1 ? noun(jobs.front()->job_kind()) : plural(jobs.front()->job_kind());
    throw StoreError("cannot store the " + what + " in " + store_.location() + " (see the server log)");
  }
  for (const auto& job : jobs) {
    queued_.notify_one();
    if (const auto* run = dynamic_cast<const Run*>(job.get())) {
      const Config& config = run->config();
      spdlog::info("run {} queued ({}, {}, {} particles, {} iterations, {} samples, realtime_factor {}{})",
                   run->id(), to_string(config.controller.kind), to_string(config.tuning.mode),
                   config.pso.particles, config.pso.iterations, sample_count(config),
                   run->realtime_factor(),
                   run->group() ? fmt::format(", group {}", *run->group()) : std::string());
    }
  }
}

void SolveTimes::observe(double seconds) {
  const auto bucket = std::lower_bound(kBuckets.begin(), kBuckets.end(), seconds);
  if (bucket != kBuckets.end()) ++counts[static_cast<std::size_t>(bucket - kBuckets.begin())];
  ++count;
  sum += seconds;
}

SolveTimes RunManager::solve_times() const {
  std::lock_guard lock(figures_.solve_times_mutex);
  return *figures_.solve_times;
}

RunFigures::RunFigures() : solve_times(std::make_unique<SolveTimes>()) {}
RunFigures::~RunFigures() = default;

void RunFigures::observe_solve(double seconds) {
  std::lock_guard lock(solve_times_mutex);
  solve_times->observe(seconds);
}

std::shared_ptr<Run> RunManager::find(const std::string& id) const {
  return std::static_pointer_cast<Run>(table_.find(JobKind::run, id));
}

std::vector<RunListing> RunManager::page(std::uint64_t before, std::size_t limit) const {
  std::vector<RunListing> listing;
  auto records = store_.list(before, limit);
  table_.read(JobKind::run, [&](const JobTable::Active& active, auto hidden) {
    for (auto& record : records) {
      if (hidden(record.id)) continue;
      RunListing entry;
      if (auto it = active.find(record.id); it != active.end()) {
        entry.live = std::static_pointer_cast<Run>(it->second);
      }
      if (!entry.live) entry.summary = std::move(record.summary);
      listing.push_back(std::move(entry));
    }
  });
  return listing;
}

RunCounts RunManager::counts() const {
  RunCounts counts;
  for (JobStatus s : {JobStatus::queued, JobStatus::running, JobStatus::done, JobStatus::failed,
                      JobStatus::cancelled, JobStatus::interrupted}) {
    counts.by_status[to_string(s)] = 0;
  }
  std::set<std::uint64_t> live;
  {
    std::lock_guard lock(mutex_);
    counts.queued = static_cast<std::size_t>(std::count_if(
        queue_.begin(), queue_.end(), [](const auto& w) { return dynamic_cast<const Run*>(w.get()) != nullptr; }));
  }
  table_.read(JobKind::run, [&](const JobTable::Active& active, auto) {
    for (const auto& [id, run] : active) {
      ++counts.by_status[to_string(run->status())];
      live.insert(id);
    }
  });
  for (const auto& [id, status] : store_.statuses()) {
    if (!live.count(id)) ++counts.by_status[status];
  }
  return counts;
}

bool RunManager::cancel(const std::shared_ptr<Job>& job) {
  const JobStatus previous = job->status();
  if (!job->cancel()) return false;
  withdraw(job);
  // Streams send only stored events: a study's final ones are stored now, not a batch later
  // (a stopping server gives its streams a moment to end; begin_stop flushes the runs').
  if (job->job_kind() == JobKind::study) table_.flush();
  spdlog::info("{} {} cancelled (was {})", noun(job->job_kind()), job->id(), to_string(previous));
  return true;
}

bool RunManager::stopping() const { return stopping_.load(); }

void RunManager::begin_stop() {
  std::vector<std::shared_ptr<Job>> jobs;
  std::vector<std::shared_ptr<QueuedWork>> work;
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    stopping_ = true;
    jobs = table_.active();
    work.assign(queue_.begin(), queue_.end());
    work.insert(work.end(), running_work_.begin(), running_work_.end());
    queue_.clear();
  }
  queued_.notify_all();
  slot_freed_.notify_all();
  for (auto& job : jobs) {
    if (job->cancel()) spdlog::info("{} {} cancelled (the server is stopping)", noun(job->job_kind()), job->id());
  }
  // Streams send only stored events: the cancelled jobs' final ones are stored at once, within
  // the moment a stopping server gives its streams to end.
  table_.flush();
  // Other work (comparisons) ends cancelled too.
  for (auto& w : work) w->cancel();
}

void RunManager::submit_work(std::shared_ptr<QueuedWork> work) {
  {
    std::lock_guard lock(mutex_);
    reserve_locked(1, false);
    --reserved_;
    queue_.push_back(std::move(work));
  }
  queued_.notify_one();
}

bool RunManager::withdraw(const std::shared_ptr<QueuedWork>& work) {
  std::lock_guard lock(mutex_);
  const auto it = std::find(queue_.begin(), queue_.end(), work);
  if (it == queue_.end()) return false;
  queue_.erase(it);
  return true;
}

std::shared_ptr<void> RunManager::take_slot(std::chrono::milliseconds wait) {
  std::unique_lock lock(mutex_);
  const auto free = [&] {
    return running_work_.size() + leased_ < static_cast<std::size_t>(config_.max_concurrent_runs) &&
           std::none_of(queue_.begin(), queue_.end(), [](const auto& w) { return !w->paced(); });
  };
  if (!slot_freed_.wait_for(lock, wait, [&] { return stopping_ || free(); }) || stopping_) return nullptr;
  ++leased_;
  return std::shared_ptr<void>(static_cast<void*>(this), [this](void*) {
    {
      std::lock_guard release(mutex_);
      --leased_;
    }
    queued_.notify_all();  // a queued job may take the slot now
    slot_freed_.notify_all();
  });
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

std::deque<std::shared_ptr<QueuedWork>>::iterator RunManager::next_entry_locked() {
  // First come, first served, but a paced run waits only for a paced slot, never for a worker;
  // other work waits while the slots are leased (take_slot).
  const bool worker_free =
      running_work_.size() + leased_ < static_cast<std::size_t>(config_.max_concurrent_runs);
  return std::find_if(queue_.begin(), queue_.end(), [&](const std::shared_ptr<QueuedWork>& w) {
    return w->paced() ? paced_running_ < paced_slots() : worker_free;
  });
}

void RunManager::start_paced_locked(std::shared_ptr<QueuedWork> work) {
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
  paced_.push_back({std::thread([this, work = std::move(work), ended] {
                      work->execute(pool_);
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
    std::shared_ptr<QueuedWork> next;
    {
      std::unique_lock lock(mutex_);
      queued_.wait(lock, [&] { return stopping_ || next_entry_locked() != queue_.end(); });
      if (stopping_) return;
      const auto it = next_entry_locked();
      next = std::move(*it);
      queue_.erase(it);
      if (next->paced()) {
        // A paced run sleeps between its samples most of the time: it gets a thread of its own
        // (one of paced_slots()), and this worker takes the next entry at once.
        start_paced_locked(std::move(next));
        continue;
      }
      running_work_.push_back(next);
    }
    next->execute(pool_);
    {
      std::lock_guard lock(mutex_);
      running_work_.erase(std::find(running_work_.begin(), running_work_.end(), next));
    }
    slot_freed_.notify_all();
  }
}

}  // namespace cdnc::server
