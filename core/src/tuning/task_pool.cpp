#include "cdnc/tuning/task_pool.hpp"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "tuning/spin_wait.hpp"

namespace cdnc {

namespace {

using detail::spin_briefly;

//! One call of run(): its indices cut into blocks that any participant may claim.
struct Job {
  void* context = nullptr;            ///< the borrowed task
  void (*call)(void*, int) = nullptr;  ///< calls it with one index
  int count = 0;
  int blocks = 0;
  std::atomic<int> next{0};     ///< the next unclaimed block
  std::atomic<int> done{0};     ///< blocks finished
  std::atomic<int> helpers{0};  ///< workers holding a pointer to this job

  //! Claims and runs blocks until none is left; true if it ran any.
  bool work() {
    bool ran = false;
    for (int b; (b = next.fetch_add(1, std::memory_order_relaxed)) < blocks;) {
      const int begin = static_cast<int>(static_cast<long long>(count) * b / blocks);
      const int end = static_cast<int>(static_cast<long long>(count) * (b + 1) / blocks);
      for (int i = begin; i < end; ++i) call(context, i);
      done.fetch_add(1, std::memory_order_acq_rel);
      ran = true;
    }
    if (ran) done.notify_all();
    return ran;
  }
};

}  // namespace

struct TaskPool::Impl {
  explicit Impl(int count) : threads(std::max(1, count)) {
    for (int w = 0; w + 1 < threads; ++w) workers.emplace_back([this] { serve(); });
  }

  ~Impl() {
    stop.store(true, std::memory_order_release);
    generation.fetch_add(1, std::memory_order_acq_rel);
    generation.notify_all();
    for (auto& t : workers) t.join();
  }

  //! Workers that may help now: the threads the leased runs do not occupy themselves.
  int spare() const { return threads - std::max(1, leases.load(std::memory_order_relaxed)); }

  //! A job with unclaimed blocks, taken in turn from the open jobs (fair between callers).
  Job* take() {
    std::lock_guard lock(mutex);
    if (helping >= spare()) return nullptr;
    for (std::size_t n = 0; n < jobs.size(); ++n) {
      Job* job = jobs[(turn + n) % jobs.size()];
      if (job->next.load(std::memory_order_relaxed) < job->blocks) {
        turn = (turn + n + 1) % jobs.size();
        job->helpers.fetch_add(1, std::memory_order_relaxed);
        ++helping;
        return job;
      }
    }
    return nullptr;
  }

  void serve() {
    std::uint32_t seen = generation.load(std::memory_order_acquire);
    for (;;) {
      if (stop.load(std::memory_order_acquire)) return;
      if (Job* job = take()) {
        // The job's remaining blocks (a caller's own share); then take() picks the next job in
        // turn, so with several callers every job gets a worker's help.
        job->work();
        {
          // Under the lock, so that the caller waiting in run() cannot miss the last release,
          // and nothing touches the job (on the caller's stack) after the unlock.
          std::lock_guard lock(mutex);
          --helping;
          if (job->helpers.fetch_sub(1, std::memory_order_release) == 1) released.notify_all();
        }
        continue;
      }
      // Nothing open: wait for the next run() (a short spin, then sleep on the counter).
      if (!spin_briefly([&] { return generation.load(std::memory_order_acquire) != seen; })) {
        generation.wait(seen, std::memory_order_acquire);
      }
      seen = generation.load(std::memory_order_acquire);
    }
  }

  void run(int count, void* context, void (*call)(void*, int)) {
    if (count <= 0) return;
    if (workers.empty() || count == 1 || spare() <= 0) {
      for (int i = 0; i < count; ++i) call(context, i);
      return;
    }
    Job job;
    job.context = context;
    job.call = call;
    job.count = count;
    job.blocks = std::min(count, threads);  // fixed blocks: a particle's data stays in one cache
    {
      std::lock_guard lock(mutex);
      jobs.push_back(&job);
    }
    generation.fetch_add(1, std::memory_order_acq_rel);
    generation.notify_all();
    job.work();
    auto all_done = [&] { return job.done.load(std::memory_order_acquire) == job.blocks; };
    if (!spin_briefly(all_done)) {
      for (int finished; (finished = job.done.load(std::memory_order_acquire)) != job.blocks;) {
        job.done.wait(finished, std::memory_order_acquire);
      }
    }
    // A worker that took the job just before it was closed lets go of it at once (it holds no
    // block); one still inside work() is woken by the release.
    std::unique_lock lock(mutex);
    jobs.erase(std::find(jobs.begin(), jobs.end(), &job));
    released.wait(lock, [&] { return job.helpers.load(std::memory_order_acquire) == 0; });
  }

  const int threads;
  std::vector<std::thread> workers;
  std::mutex mutex;
  std::condition_variable released;  ///< a job's last helper has let go of it
  std::vector<Job*> jobs;  ///< open calls of run()
  std::size_t turn = 0;
  int helping = 0;                ///< workers inside a job (guarded by mutex)
  std::atomic<int> leases{0};
  std::atomic<std::uint32_t> generation{0};
  std::atomic<bool> stop{false};
};

TaskPool::TaskPool(int threads) : impl_(std::make_unique<Impl>(threads)) {}
TaskPool::~TaskPool() = default;
int TaskPool::threads() const { return impl_->threads; }
void TaskPool::run_borrowed(int count, void* context, void (*call)(void*, int)) {
  impl_->run(count, context, call);
}

TaskPool::Lease::Lease(TaskPool& pool) : pool_(pool) {
  pool_.impl_->leases.fetch_add(1, std::memory_order_relaxed);
}
TaskPool::Lease::~Lease() { pool_.impl_->leases.fetch_sub(1, std::memory_order_relaxed); }

}  // namespace cdnc
