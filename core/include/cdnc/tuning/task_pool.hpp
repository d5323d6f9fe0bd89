#pragma once
// A fork-join pool that several tuning runs can share: run(count, task) calls task(0 … count−1)
// on the calling thread and the pool's workers and returns when all are done. Callers on
// different threads may call run() at once. A run holds a Lease while it lasts, and the workers
// only help while the leased runs leave cores free: a lone run gets every core, two runs on two
// cores get one each (no forking at all then), and a run left alone gets the others back. Which
// thread runs which index never changes a result: each task writes only its own slot.

#include <memory>
#include <type_traits>

namespace cdnc {

class TaskPool {
 public:
  //! `threads` counts the caller: a pool of N has N − 1 workers, and 1 runs everything inline.
  explicit TaskPool(int threads);
  ~TaskPool();
  TaskPool(const TaskPool&) = delete;
  TaskPool& operator=(const TaskPool&) = delete;

  //! Threads a lone caller computes with (the workers plus itself).
  int threads() const;

  //! A run using the pool, for as long as the lease lives: N leases leave threads() − N
  //! workers to help them.
  class Lease {
   public:
    explicit Lease(TaskPool& pool);
    ~Lease();
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;

   private:
    TaskPool& pool_;
  };

  //! Calls task(i) for every i in [0, count) and returns when all calls have returned.
  //! Thread-safe; a task must not call run() on the same pool. The task is borrowed, not
  //! copied into a std::function: tuning forks thousands of times a second, and a std::function
  //! of a lambda that captures more than two references allocates on every fork.
  template <class Task>
  void run(int count, Task&& task) {
    using Callable = std::remove_reference_t<Task>;
    run_borrowed(count, const_cast<void*>(static_cast<const void*>(&task)),
                 [](void* context, int i) { (*static_cast<Callable*>(context))(i); });
  }

 private:
  void run_borrowed(int count, void* context, void (*call)(void*, int));

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cdnc
