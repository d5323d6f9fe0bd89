#pragma once
// A tiny fork-join pool for evaluating a swarm: run(count, task) calls task(0 … count−1) on the
// calling thread and the workers, and returns when all are done. Online tuning forks thousands
// of times a second, so idle workers spin briefly before they sleep.
//
// The indices are cut into one block per thread; thread t runs block t, so a particle's data
// stays in one core's cache from fork to fork. A block nobody has started yet is taken by
// whichever thread is free first (the caller included), so a worker the OS has not scheduled
// (more runnable threads than cores: several runs at once on the server) delays nothing; the
// caller waits only for blocks already being run. Which thread runs an index never changes the
// numbers: every task(i) writes only its own results.

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>
#include <thread>
#include <type_traits>
#include <vector>

namespace cdnc::detail {

class ParallelFor {
 public:
  //! `threads` counts the caller: 1 runs everything inline.
  explicit ParallelFor(int threads)
      : threads_(std::max(threads, 1)), claims_(std::make_unique<std::atomic<std::uint32_t>[]>(threads_)) {
    for (int b = 0; b < threads_; ++b) claims_[b].store(0);
    for (int t = 1; t < threads_; ++t) workers_.emplace_back([this, t] { work(t); });
  }
  ParallelFor(const ParallelFor&) = delete;
  ParallelFor& operator=(const ParallelFor&) = delete;

  ~ParallelFor() {
    stop_.store(true, std::memory_order_release);
    generation_.fetch_add(1, std::memory_order_acq_rel);
    generation_.notify_all();
    for (std::thread& t : workers_) t.join();
  }

  //! Calls task(i) for i in [0, count). The task is borrowed, not copied (no std::function,
  //! so a fork allocates nothing however much the task captures).
  template <class Task>
  void run(int count, Task&& task) {
    // Every block of the previous generation is done: nobody reads these until the next one.
    task_context_ = static_cast<void*>(&task);
    task_ = [](void* context, int i) { (*static_cast<std::remove_reference_t<Task>*>(context))(i); };
    count_ = count;
    remaining_.store(threads_, std::memory_order_relaxed);
    const std::uint32_t generation = generation_.fetch_add(1, std::memory_order_acq_rel) + 1;
    if (!workers_.empty()) generation_.notify_all();
    take_blocks(0, generation);
    for (int spin = 0;; ++spin) {  // only blocks other threads have started are left
      const int left = remaining_.load(std::memory_order_acquire);
      if (left == 0) return;
      if (spin < kSpins) {
        pause();
      } else {
        remaining_.wait(left, std::memory_order_acquire);
      }
    }
  }

 private:
  static constexpr int kSpins = 20000;

  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }

  //! Thread t runs block t unless someone already has, then any block nobody has started.
  //! A block's claim holds the generation that claimed it: claiming in generation g turns g−1
  //! into g, so a thread that woke for an older generation claims nothing.
  void take_blocks(int t, std::uint32_t generation) {
    for (int i = 0; i < threads_; ++i) {
      const int b = (t + i) % threads_;
      std::uint32_t unclaimed = generation - 1;
      if (!claims_[b].compare_exchange_strong(unclaimed, generation, std::memory_order_acq_rel)) continue;
      // Claimed in the running generation: the caller is still in run(), task_ is its task.
      const int begin = count_ * b / threads_;
      const int end = count_ * (b + 1) / threads_;
      for (int index = begin; index < end; ++index) task_(task_context_, index);
      if (remaining_.fetch_sub(1, std::memory_order_acq_rel) == 1 && t != 0) remaining_.notify_one();
    }
  }

  void work(int t) {
    for (std::uint32_t seen = 0;;) {
      for (int spin = 0; generation_.load(std::memory_order_acquire) == seen; ++spin) {
        if (spin < kSpins) {
          pause();
        } else {
          generation_.wait(seen, std::memory_order_acquire);
        }
      }
      seen = generation_.load(std::memory_order_acquire);
      if (stop_.load(std::memory_order_acquire)) return;
      take_blocks(t, seen);
    }
  }

  const int threads_;
  std::unique_ptr<std::atomic<std::uint32_t>[]> claims_;  ///< per block: generation that claimed it
  std::vector<std::thread> workers_;
  std::atomic<std::uint32_t> generation_{0};
  std::atomic<int> remaining_{0};  ///< blocks of this generation not yet finished
  void (*task_)(void*, int) = nullptr;  ///< calls the borrowed task at task_context_
  void* task_context_ = nullptr;
  int count_ = 0;
  std::atomic<bool> stop_{false};
};

}  // namespace cdnc::detail
