// BatchedWriter: batches gather changes, flush_and_wait writes at once and reports a failure, a
// failed batch is retried, a job marked during a write goes into the next batch, stop() writes
// what is left.
#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "jobs/batched_writer.hpp"

using namespace cdnc::server;
using namespace std::chrono_literals;

namespace {

struct Item {
  int value = 0;
};

//! Records every batch's ids; can be told to fail or to block inside a write.
struct Recorder {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<std::vector<std::uint64_t>> batches;
  int failures_left = 0;
  int failures_seen = 0;
  bool block = false;
  bool inside = false;

  void write(BatchedWriter<Item>::Changes changes) {
    std::unique_lock lock(mutex);
    inside = true;
    cv.notify_all();
    cv.wait(lock, [&] { return !block; });
    inside = false;
    if (failures_left > 0) {
      --failures_left;
      throw std::runtime_error("disk full");
    }
    std::vector<std::uint64_t> ids;
    for (const auto& [id, item] : changes) ids.push_back(id);
    batches.push_back(ids);
  }
  std::size_t count() {
    std::lock_guard lock(mutex);
    return batches.size();
  }
};

struct Writer {
  explicit Writer(std::chrono::milliseconds gather)
      : writer([this](BatchedWriter<Item>::Changes c) { recorder.write(std::move(c)); },
               [this](const std::exception&) { ++recorder.failures_seen; }, gather) {
    writer.start();
  }
  Recorder recorder;
  BatchedWriter<Item> writer;
};

}  // namespace

TEST_CASE("BatchedWriter: changes marked within the gathering time go into one batch") {
  Writer w(200ms);
  for (std::uint64_t id = 1; id <= 5; ++id) w.writer.mark(id, std::make_shared<Item>());
  w.writer.mark(3, std::make_shared<Item>());  // marked twice: once in the batch
  const auto until = std::chrono::steady_clock::now() + 2s;
  while (w.recorder.count() == 0 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(5ms);
  w.writer.stop();
  REQUIRE(w.recorder.batches.size() == 1);
  CHECK(w.recorder.batches[0] == std::vector<std::uint64_t>{1, 2, 3, 4, 5});
}

TEST_CASE("BatchedWriter: flush_and_wait writes without the gathering delay") {
  Writer w(10s);
  w.writer.mark(7, std::make_shared<Item>());
  const auto start = std::chrono::steady_clock::now();
  CHECK(w.writer.flush_and_wait());
  CHECK(std::chrono::steady_clock::now() - start < 5s);
  REQUIRE(w.recorder.count() == 1);
  CHECK(w.recorder.batches[0] == std::vector<std::uint64_t>{7});
  // Nothing marked: a flush still returns once the writer has looked.
  CHECK(w.writer.flush_and_wait());
}

TEST_CASE("BatchedWriter: a failed write is reported to the flush, logged, and retried") {
  Writer w(1ms);
  {
    std::lock_guard lock(w.recorder.mutex);
    w.recorder.failures_left = 1;
  }
  w.writer.mark(1, std::make_shared<Item>());
  CHECK_FALSE(w.writer.flush_and_wait());
  CHECK(w.recorder.failures_seen == 1);
  // The writer of a job table marks the jobs again after a failure (JobTable::write_changes);
  // here the next mark is written once the retry delay has passed.
  w.writer.mark(1, std::make_shared<Item>());
  CHECK(w.writer.flush_and_wait());
  REQUIRE(w.recorder.count() == 1);
  CHECK(w.recorder.batches[0] == std::vector<std::uint64_t>{1});
}

TEST_CASE("BatchedWriter: a job marked while its batch is written goes into the next one") {
  Writer w(1ms);
  {
    std::lock_guard lock(w.recorder.mutex);
    w.recorder.block = true;
  }
  w.writer.mark(1, std::make_shared<Item>());
  {
    std::unique_lock lock(w.recorder.mutex);
    w.recorder.cv.wait(lock, [&] { return w.recorder.inside; });
  }
  w.writer.mark(1, std::make_shared<Item>());
  w.writer.mark(2, std::make_shared<Item>());
  {
    std::lock_guard lock(w.recorder.mutex);
    w.recorder.block = false;
  }
  w.recorder.cv.notify_all();
  CHECK(w.writer.flush_and_wait());
  w.writer.stop();
  REQUIRE(w.recorder.batches.size() == 2);
  CHECK(w.recorder.batches[0] == std::vector<std::uint64_t>{1});
  CHECK(w.recorder.batches[1] == std::vector<std::uint64_t>{1, 2});
}

TEST_CASE("BatchedWriter: stop() writes what is marked, and is idempotent; flushes from many threads") {
  Writer w(10s);
  std::vector<std::thread> threads;
  std::atomic<int> ok{0};
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int k = 0; k < 20; ++k) {
        w.writer.mark(static_cast<std::uint64_t>(t * 100 + k), std::make_shared<Item>());
        if (w.writer.flush_and_wait()) ++ok;
      }
    });
  }
  for (auto& t : threads) t.join();
  CHECK(ok == 80);
  w.writer.mark(999, std::make_shared<Item>());
  w.writer.stop();
  w.writer.stop();
  std::size_t written = 0;
  for (const auto& batch : w.recorder.batches) written += batch.size();
  CHECK(written == 81);
  CHECK(w.recorder.batches.back().back() == 999);
}
