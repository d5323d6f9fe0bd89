#pragma once
// A fork-join pool that several tuning runs can share: run(count, task) calls task(0 … count−1)
// on the calling thread and the pool's workers and returns when all are done. Callers on
// different threads may call run() at once; idle workers then serve their jobs in turn, so
// concurrent runs share the cores and a lone run gets all of them. Which thread runs which
// index never changes a result: each task writes only its own slot.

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
