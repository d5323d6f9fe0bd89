// /api/optimizers: an equal-budget comparison of optimisers (`cdnc optimizers`, docs/tuning.md)
// run as a job in the runs' queue: POST queues it, GET reads its progress and, once done, its
// summary and run lines, DELETE cancels it. Comparisons are kept in memory only (the newest
// kMaxKept), not in the store: they are measurements to read, not runs to replay.
#include "api/api.hpp"

// cdnc headers before <httplib.h>: httplib pulls in <resolv.h>, whose macros break Eigen.
#include "cdnc/io/json.hpp"
#include "cdnc/io/optimizers_json.hpp"
#include "cdnc/tuning/optimizer_study.hpp"
#include "cdnc/tuning/task_pool.hpp"
#include "jobs/run_manager.hpp"

#include <httplib.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <map>
#include <mutex>

namespace cdnc::server {
namespace {

using nlohmann::json;

constexpr std::size_t kMaxKept = 32;  ///< comparisons kept, the oldest finished dropped first
constexpr std::size_t kMaxRuns = 200; ///< optimisers × seeds of one comparison

enum class ComparisonStatus { queued, running, done, cancelled, failed };

const char* to_string(ComparisonStatus status) {
  switch (status) {
    case ComparisonStatus::queued: return "queued";
    case ComparisonStatus::running: return "running";
    case ComparisonStatus::done: return "done";
    case ComparisonStatus::cancelled: return "cancelled";
    case ComparisonStatus::failed: return "failed";
  }
  return "?";
}

//! One comparison: every (optimiser, seed) run in the optimiser-major order, on a run worker
//! with the runs' shared pool.
class Comparison final : public QueuedWork {
 public:
  Comparison(std::string id, Config base, std::vector<OptimizerKind> optimizers, std::vector<std::uint64_t> seeds)
      : id_(std::move(id)), base_(std::move(base)), optimizers_(std::move(optimizers)), seeds_(std::move(seeds)) {}

  const std::string& id() const { return id_; }

  void execute(TaskPool& pool) override {
    {
      std::lock_guard lock(mutex_);
      if (status_ != ComparisonStatus::queued) return;
      status_ = ComparisonStatus::running;
    }
    try {
      for (OptimizerKind optimizer : optimizers_) {
        for (std::uint64_t seed : seeds_) {
          if (cancel_.load()) break;
          TuningOptions options;
          options.pool = &pool;
          options.cancel = &cancel_;
          const auto start = std::chrono::steady_clock::now();
          const TuningResult result = tune(optimizer_config(base_, optimizer, seed), {}, options);
          if (result.outcome == Outcome::cancelled) break;
          OptimizerRun run = optimizer_run(result, seed);
          run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          std::lock_guard lock(mutex_);
          runs_.push_back(std::move(run));
        }
      }
      std::lock_guard lock(mutex_);
      if (status_ != ComparisonStatus::running) return;  // cancelled meanwhile
      if (cancel_.load()) {
        status_ = ComparisonStatus::cancelled;
      } else {
        summary_ = io::optimizer_summary_to_json(summarise_optimizer_runs(runs_));
        status_ = ComparisonStatus::done;
      }
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex_);
      if (status_ != ComparisonStatus::running) return;
      status_ = ComparisonStatus::failed;
      error_ = e.what();
    }
  }

  //! Final at once: a running worker stops at the core's next check and keeps the status.
  bool cancel() override {
    cancel_.store(true);
    std::lock_guard lock(mutex_);
    if (status_ == ComparisonStatus::queued || status_ == ComparisonStatus::running) {
      status_ = ComparisonStatus::cancelled;
      return true;
    }
    return false;
  }

  bool final() const {
    std::lock_guard lock(mutex_);
    return status_ != ComparisonStatus::queued && status_ != ComparisonStatus::running;
  }

  ComparisonStatus status() const {
    std::lock_guard lock(mutex_);
    return status_;
  }

  //! {"id", "status", "optimizers", "seeds", "runs_done", "runs_total", "summary" (null until
  //! done), "runs": [run lines], "error" (failed only)}.
  json document() const {
    std::lock_guard lock(mutex_);
    json names = json::array();
    for (OptimizerKind k : optimizers_) names.push_back(cdnc::to_string(k));
    json runs = json::array();
    for (const OptimizerRun& run : runs_) runs.push_back(json::parse(io::optimizer_run_to_json(run).dump()));
    json doc = {{"id", id_},
                {"status", to_string(status_)},
                {"optimizers", std::move(names)},
                {"seeds", seeds_},
                {"runs_done", runs_.size()},
                {"runs_total", optimizers_.size() * seeds_.size()},
                {"summary", summary_.is_null() ? json(nullptr) : json::parse(summary_.dump())},
                {"runs", std::move(runs)}};
    if (status_ == ComparisonStatus::failed) doc["error"] = error_;
    return doc;
  }

 private:
  const std::string id_;
  const Config base_;
  const std::vector<OptimizerKind> optimizers_;
  const std::vector<std::uint64_t> seeds_;
  std::atomic<bool> cancel_{false};
  mutable std::mutex mutex_;
  ComparisonStatus status_ = ComparisonStatus::queued;
  std::vector<OptimizerRun> runs_;
  nlohmann::ordered_json summary_;
  std::string error_;
};

//! The comparisons of this process, by id.
class Comparisons {
 public:
  std::shared_ptr<Comparison> add(Config base, std::vector<OptimizerKind> optimizers, std::vector<std::uint64_t> seeds) {
    std::lock_guard lock(mutex_);
    auto job = std::make_shared<Comparison>(std::to_string(++last_id_), std::move(base), std::move(optimizers),
                                            std::move(seeds));
    order_.push_back(job->id());
    jobs_[job->id()] = job;
    // Drop the oldest finished ones beyond the cap (unfinished ones are kept).
    for (auto it = order_.begin(); jobs_.size() > kMaxKept && it != order_.end();) {
      auto found = jobs_.find(*it);
      if (found != jobs_.end() && found->second->final()) {
        jobs_.erase(found);
        it = order_.erase(it);
      } else {
        ++it;
      }
    }
    return job;
  }
  void remove(const std::string& id) {
    std::lock_guard lock(mutex_);
    jobs_.erase(id);
    order_.erase(std::remove(order_.begin(), order_.end(), id), order_.end());
  }
  std::shared_ptr<Comparison> find(const std::string& id) const {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    return it == jobs_.end() ? nullptr : it->second;
  }
  std::vector<std::shared_ptr<Comparison>> list() const {
    std::lock_guard lock(mutex_);
    std::vector<std::shared_ptr<Comparison>> out;
    for (auto it = order_.rbegin(); it != order_.rend(); ++it) out.push_back(jobs_.at(*it));
    return out;
  }

 private:
  mutable std::mutex mutex_;
  std::uint64_t last_id_ = 0;
  std::deque<std::string> order_;
  std::map<std::string, std::shared_ptr<Comparison>> jobs_;
};

//! {"config": {partial configuration}, "seeds": "1-15", "optimizers": "pso,cmaes,xnes,sade"},
//! validated; every field is optional.
struct ComparisonRequest {
  Config base;
  std::vector<OptimizerKind> optimizers;
  std::vector<std::uint64_t> seeds;
};

ComparisonRequest request_from(const json& doc) {
  if (!doc.is_object()) throw ConfigError("", "the document must be an object");
  for (const auto& [key, value] : doc.items()) {
    if (key != "config" && key != "seeds" && key != "optimizers") {
      throw ConfigError(key, key + " is not a field of an optimizer comparison (config, seeds, optimizers)");
    }
  }
  auto text = [&](const char* field, const char* fallback) {
    if (!doc.contains(field)) return std::string(fallback);
    if (!doc[field].is_string()) throw ConfigError(field, std::string(field) + " must be a string, got " + doc[field].dump());
    return doc[field].get<std::string>();
  };
  ComparisonRequest r;
  r.seeds = io::seeds_from_list(text("seeds", "1-15"), "seeds");
  r.optimizers = io::optimizers_from_list(text("optimizers", "pso,cmaes,xnes,sade"), "optimizers");
  if (r.seeds.size() * r.optimizers.size() > kMaxRuns) {
    throw ConfigError("seeds", "seeds × optimizers must be at most " + std::to_string(kMaxRuns) + " runs, got " +
                                   std::to_string(r.seeds.size() * r.optimizers.size()));
  }
  try {
    r.base = io::config_from_json(doc.value("config", json::object()));
    for (OptimizerKind k : r.optimizers) validate_for_tuning(optimizer_config(r.base, k, r.seeds.front()));
  } catch (const ConfigError& e) {
    // The configuration's fields are named as the request holds them.
    std::vector<FieldError> errors = e.errors();
    for (FieldError& f : errors) f.field = f.field.empty() ? "config" : "config." + f.field;
    throw ConfigError(std::move(errors));
  }
  return r;
}

}  // namespace

void install_optimizer_routes(const AddRoute& add, const ApiContext& api) {
  RunManager& runs = api.runs;
  auto comparisons = std::make_shared<Comparisons>();

  add("POST", "/api/optimizers", [comparisons, &runs](const httplib::Request& req, httplib::Response& res) {
    ComparisonRequest r = request_from(parse_body(req));
    auto job = comparisons->add(std::move(r.base), std::move(r.optimizers), std::move(r.seeds));
    try {
      runs.submit_work(job);
    } catch (...) {
      comparisons->remove(job->id());
      throw;
    }
    res.set_header("Location", "/api/optimizers/" + job->id());
    send_json(res, 201, {{"id", job->id()}, {"status", to_string(job->status())}});
  });

  add("GET", "/api/optimizers", [comparisons](const httplib::Request&, httplib::Response& res) {
    json list = json::array();
    for (const auto& job : comparisons->list()) {
      json doc = job->document();
      list.push_back({{"id", doc["id"]}, {"status", doc["status"]}, {"runs_done", doc["runs_done"]},
                      {"runs_total", doc["runs_total"]}});
    }
    send_json(res, 200, {{"comparisons", std::move(list)}});
  });

  add("GET", R"(/api/optimizers/([^/]+))", [comparisons](const httplib::Request& req, httplib::Response& res) {
    if (auto job = find_or_not_found(*comparisons, "optimizer comparison", req, res)) send_json(res, 200, job->document());
  });

  add("DELETE", R"(/api/optimizers/([^/]+))", [comparisons, &runs](const httplib::Request& req, httplib::Response& res) {
    auto job = find_or_not_found(*comparisons, "optimizer comparison", req, res);
    if (!job) return;
    if (job->final()) {
      send_status_conflict(res, "optimizer comparison", job->id(), to_string(job->status()),
                           "only a queued or running comparison can be cancelled");
      return;
    }
    job->cancel();
    runs.withdraw(job);
    send_json(res, 200, job->document());
  });
}

}  // namespace cdnc::server
