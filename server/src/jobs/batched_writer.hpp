#pragma once
// The store writer of a job table (private to cdnc_server):
//
//  - One thread writes the jobs marked changed, in batches, gathering for up to `gather` (100 ms
//    unless told otherwise) unless someone waits for the write.
//  - A failed batch is retried after a second; stop() writes what is left.
//  - A job marked again while its batch is being written goes into the next batch.
//  - Unit tests: tests/unit/server/test_batched_writer.cpp.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>

namespace cdnc::server {

template <class Job>
class BatchedWriter {
 public:
  using Changes = std::map<std::uint64_t, std::shared_ptr<Job>>;
  //! write(changes) stores one batch or throws; on_failure(e) logs a batch that threw.
  BatchedWriter(std::function<void(Changes)> write, std::function<void(const std::exception&)> on_failure,
                std::chrono::milliseconds gather = std::chrono::milliseconds{100})
      : write_(std::move(write)), on_failure_(std::move(on_failure)), gather_(gather) {}
  ~BatchedWriter() { stop(); }
  BatchedWriter(const BatchedWriter&) = delete;
  BatchedWriter& operator=(const BatchedWriter&) = delete;

  void start() { thread_ = std::thread([this] { loop(); }); }

  //! Marks job `id` changed (the caller keeps a dirty flag, so it marks only once a batch).
  void mark(std::uint64_t id, std::shared_ptr<Job> job) {
    bool wake = false;
    {
      std::lock_guard lock(mutex_);
      wake = changed_.empty();
      changed_.emplace(id, std::move(job));
    }
    if (wake) wanted_.notify_one();
  }

  //! Writes everything marked so far without the batching delay; false if that write failed
  //! or the writer stopped first.
  bool flush_and_wait() {
    std::unique_lock lock(mutex_);
    const std::uint64_t ticket = ++requested_;
    urgent_ = true;
    wanted_.notify_one();
    written_.wait(lock, [&] { return done_ >= ticket || stop_; });
    return done_ >= ticket && !failed_;
  }

  //! Writes what is marked and ends the thread (idempotent).
  void stop() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wanted_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

 private:
  static constexpr std::chrono::milliseconds kRetry{1000};    ///< after a failed write

  void loop() {
    std::unique_lock lock(mutex_);
    for (;;) {
      wanted_.wait(lock, [&] { return stop_ || !changed_.empty() || requested_ > done_; });
      // Gather more changes for a while unless a request waits or the server stops.
      if (!urgent_ && !stop_ && gather_.count() > 0) {
        wanted_.wait_for(lock, gather_, [&] { return urgent_ || stop_; });
      }
      const bool stopping = stop_;
      Changes changed = std::move(changed_);
      changed_.clear();
      const std::uint64_t ticket = requested_;
      urgent_ = false;
      lock.unlock();
      bool failed = false;
      try {
        // A flush or a stop with nothing marked writes nothing (but still answers the flush).
        if (!changed.empty()) write_(std::move(changed));
      } catch (const std::exception& e) {
        failed = true;
        on_failure_(e);
      }
      lock.lock();
      failed_ = failed;
      done_ = ticket;
      written_.notify_all();
      if (failed && !stopping) wanted_.wait_for(lock, kRetry, [&] { return stop_; });
      // Stopping: done once nothing is left, or when the store refuses (not retried forever).
      if (stopping && (changed_.empty() || failed)) return;
    }
  }

  const std::function<void(Changes)> write_;
  const std::function<void(const std::exception&)> on_failure_;
  const std::chrono::milliseconds gather_;  ///< a batch gathers this long
  std::mutex mutex_;
  std::condition_variable wanted_;
  std::condition_variable written_;
  Changes changed_;
  std::uint64_t requested_ = 0;  ///< tickets: a flush_and_wait() waits for its own
  std::uint64_t done_ = 0;
  bool failed_ = false;  ///< the last batch failed
  bool urgent_ = false;  ///< a request waits: write without the batching delay
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace cdnc::server
