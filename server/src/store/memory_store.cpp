// The in-memory JobStore (`--data-dir ""`): the same contract as SQLite, kept in maps.
#include <map>
#include <mutex>

#include "store/job_store.hpp"

namespace cdnc::server {

namespace {

class MemoryStore final : public JobStore {
 public:
  void write(const WriteBatch& batch) override {
    std::lock_guard lock(mutex_);
    for (const RunWrite& w : batch.runs) {
      Entry& entry = runs_[w.record.id];
      bytes_ -= entry.bytes();
      const auto result = entry.record.result;
      const auto csv = entry.record.csv;
      entry.record = w.record;
      if (!entry.record.result) entry.record.result = result;
      if (!entry.record.csv) entry.record.csv = csv;
      if (!w.events.items.empty() && w.events.first == entry.events.size() + 1) {
        entry.events.insert(entry.events.end(), w.events.items.begin(), w.events.items.end());
      }
      bytes_ += entry.bytes();
    }
    for (std::uint64_t id : batch.removed) {
      auto it = runs_.find(id);
      if (it == runs_.end()) continue;
      bytes_ -= it->second.bytes();
      runs_.erase(it);
    }
    next_id_ = std::max(next_id_, batch.next_id);
    for (const StudyWrite& w : batch.studies) {
      StudyEntry& entry = studies_[w.record.id];
      bytes_ -= entry.bytes();
      entry.record = w.record;
      const std::pair<StudyPart, const Appended*> parts[] = {
          {StudyPart::events, &w.events}, {StudyPart::trials, &w.trials}, {StudyPart::paths, &w.paths}};
      for (const auto& [part, items] : parts) {
        auto& stored = entry.parts[static_cast<int>(part)];
        if (!items->items.empty() && items->first == stored.size() + 1) {
          stored.insert(stored.end(), items->items.begin(), items->items.end());
        }
      }
      bytes_ += entry.bytes();
    }
    for (std::uint64_t id : batch.removed_studies) {
      auto it = studies_.find(id);
      if (it == studies_.end()) continue;
      bytes_ -= it->second.bytes();
      studies_.erase(it);
    }
    next_study_id_ = std::max(next_study_id_, batch.next_study_id);
  }

  std::vector<StudyRecord> studies() const override {
    std::lock_guard lock(mutex_);
    std::vector<StudyRecord> out;
    for (const auto& [id, entry] : studies_) {
      StudyRecord r = entry.record;
      r.detail.clear();
      out.push_back(std::move(r));
    }
    return out;
  }

  std::optional<StudyRecord> load_study(std::uint64_t id) const override {
    std::lock_guard lock(mutex_);
    auto it = studies_.find(id);
    if (it == studies_.end()) return std::nullopt;
    return it->second.record;
  }

  std::string study_part(std::uint64_t id, StudyPart part) const override {
    std::lock_guard lock(mutex_);
    auto it = studies_.find(id);
    std::string out;
    if (it == studies_.end()) return out;
    for (const auto& item : it->second.parts[static_cast<int>(part)]) out += item;
    return out;
  }

  std::uint64_t next_study_id() const override {
    std::lock_guard lock(mutex_);
    return next_study_id_;
  }

  std::vector<RunRecord> list(std::uint64_t before, std::size_t limit) const override {
    std::lock_guard lock(mutex_);
    std::vector<RunRecord> out;
    auto it = before == 0 ? runs_.end() : runs_.lower_bound(before);
    while (it != runs_.begin() && out.size() < limit) {
      --it;
      RunRecord r;
      r.id = it->first;
      r.status = it->second.record.status;
      r.final = it->second.record.final;
      r.summary = it->second.record.summary;
      out.push_back(std::move(r));
    }
    return out;
  }

  std::optional<RunRecord> load(std::uint64_t id) const override {
    std::lock_guard lock(mutex_);
    auto it = runs_.find(id);
    if (it == runs_.end()) return std::nullopt;
    return it->second.record;
  }

  std::vector<std::string> events(std::uint64_t id) const override {
    std::lock_guard lock(mutex_);
    auto it = runs_.find(id);
    return it == runs_.end() ? std::vector<std::string>{} : it->second.events;
  }

  std::vector<std::uint64_t> unfinished() const override { return ids(false); }
  std::vector<std::pair<std::uint64_t, std::string>> statuses() const override {
    std::lock_guard lock(mutex_);
    std::vector<std::pair<std::uint64_t, std::string>> out;
    for (const auto& [id, entry] : runs_) out.emplace_back(id, entry.record.status);
    return out;
  }
  std::vector<std::uint64_t> finished() const override { return ids(true); }

  std::size_t data_bytes() const override {
    std::lock_guard lock(mutex_);
    return bytes_;
  }
  std::uint64_t next_id() const override {
    std::lock_guard lock(mutex_);
    return next_id_;
  }
  std::string location() const override { return "memory"; }

 private:
  struct Entry {
    RunRecord record;
    std::vector<std::string> events;
    std::size_t bytes() const {
      std::size_t n = record.summary.size() + record.detail.size() +
                      (record.result ? record.result->size() : 0) +
                      (record.csv ? record.csv->size() : 0);
      for (const auto& e : events) n += e.size();
      return n;
    }
  };

  struct StudyEntry {
    StudyRecord record;
    std::vector<std::string> parts[3];  ///< by StudyPart
    std::size_t bytes() const {
      std::size_t n = record.entry.size() + record.detail.size();
      for (const auto& part : parts) {
        for (const auto& item : part) n += item.size();
      }
      return n;
    }
  };

  std::vector<std::uint64_t> ids(bool final) const {
    std::lock_guard lock(mutex_);
    std::vector<std::uint64_t> out;
    for (const auto& [id, entry] : runs_) {
      if (entry.record.final == final) out.push_back(id);
    }
    return out;
  }

  mutable std::mutex mutex_;
  std::map<std::uint64_t, Entry> runs_;
  std::size_t bytes_ = 0;
  std::uint64_t next_id_ = 1;
  std::map<std::uint64_t, StudyEntry> studies_;
  std::uint64_t next_study_id_ = 1;
};

}  // namespace

std::unique_ptr<JobStore> make_memory_store() { return std::make_unique<MemoryStore>(); }

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string::npos) {
      lines.push_back(text.substr(start));
      break;
    }
    lines.push_back(text.substr(start, end + 1 - start));
    start = end + 1;
  }
  return lines;
}

std::vector<std::string> split_events(const std::string& text) {
  std::vector<std::string> events;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find("\n\n", start);
    if (end == std::string::npos) {
      events.push_back(text.substr(start));
      break;
    }
    events.push_back(text.substr(start, end + 2 - start));
    start = end + 2;
  }
  return events;
}

}  // namespace cdnc::server
