#pragma once
// A tiny fork-join pool for evaluating a swarm: run(count, task) calls task(0 … count−1) on the
// calling thread and the workers, and returns when all are done. Online tuning forks thousands
// of times a second, so idle workers spin briefly before they sleep, and each thread takes a
// fixed block of indices, so a particle's data stays in one core's cache from fork to fork.

#include <atomic>
#include <cstdint>
#include <type_traits>
#include <memory>
#include <thread>
#include <vector>

namespace cdnc::detail {

class ParallelFor {
 public:
  //! `threads` counts the caller: 1 runs everything inline.
  explicit ParallelFor(int threads) {
    acks_ = std::make_unique<std::atomic<std::uint32_t>[]>(threads > 1 ? threads - 1 : 1);
    for (int w = 0; w + 1 < threads; ++w) {
      acks_[w].store(0);
      workers_.emplace_back([this, w] { work(w); });
    }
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
    // No worker is running a block here: each acknowledged the previous generation.
    task_context_ = static_cast<void*>(&task);
    task_ = [](void* context, int i) { (*static_cast<std::remove_reference_t<Task>*>(context))(i); };
    count_ = count;
    const std::uint32_t generation = generation_.fetch_add(1, std::memory_order_acq_rel) + 1;
    if (!workers_.empty()) generation_.notify_all();
    run_block(0);
    for (std::size_t w = 0; w < workers_.size(); ++w) await(acks_[w], generation);
  }

 private:
  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }

  //! Waits until `value` equals `target`: a short spin, then sleep on the atomic.
  static void await(std::atomic<std::uint32_t>& value, std::uint32_t target) {
    for (int spin = 0; spin < 20000; ++spin) {
      if (value.load(std::memory_order_acquire) == target) return;
      pause();
    }
    for (std::uint32_t seen; (seen = value.load(std::memory_order_acquire)) != target;) value.wait(seen);
  }

  //! Participant t of threads() runs indices [count·t/threads, count·(t+1)/threads).
  void run_block(int t) {
    const int threads = static_cast<int>(workers_.size()) + 1;
    const int begin = count_ * t / threads;
    const int end = count_ * (t + 1) / threads;
    for (int i = begin; i < end; ++i) task_(task_context_, i);
  }

  void work(int w) {
    for (std::uint32_t seen = 0;;) {
      await(generation_, seen + 1);
      seen += 1;
      if (stop_.load(std::memory_order_acquire)) return;
      run_block(w + 1);
      acks_[w].store(seen, std::memory_order_release);
      acks_[w].notify_one();
    }
  }

  std::vector<std::thread> workers_;
  std::unique_ptr<std::atomic<std::uint32_t>[]> acks_;
  std::atomic<std::uint32_t> generation_{0};
  void (*task_)(void*, int) = nullptr;  ///< calls the borrowed task at task_context_
  void* task_context_ = nullptr;
  int count_ = 0;
  std::atomic<bool> stop_{false};
};

}  // namespace cdnc::detail
