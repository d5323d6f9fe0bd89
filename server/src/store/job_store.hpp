#pragma once
// Where runs and studies are kept (private to cdnc_server): the one interface between the job
// managers and storage.
//
//  - A run is stored as the documents the API serves (summary, detail, result, CSV) and its
//    formatted event stream, so whatever a document holds (controller kind, compare group,
//    scorecard) is kept without a column per field, and a restart serves the same bytes.
//  - A study is kept the same way, beside the runs (ids of their own): its documents as text, and
//    its event stream, trial lines and paths appended batch by batch.
//  - Two implementations: SQLite in a data directory (sqlite_store.cpp, the only file with SQL)
//    and memory (`--data-dir ""`).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace cdnc::server {

//! One run as stored. Documents are JSON text as served.
struct RunRecord {
  std::uint64_t id = 0;
  std::string status;   ///< JobStatus name
  bool final = false;   ///< the status is final (done, failed, cancelled, interrupted)
  std::string summary;  ///< GET /api/runs entry
  std::string detail;   ///< GET /api/runs/{id}
  std::optional<std::string> result; ///< GET /api/runs/{id}/result, once done
  std::optional<std::string> csv;    ///< GET /api/runs/{id}/result.csv, once done
};

//! What a job appends to one of its growing parts (a run's or a study's events, a study's trial
//! lines or paths) in one batch: the items that follow those stored.
struct Appended {
  std::uint64_t first = 0;         ///< 1-based index (event id) of items.front(); 0 if none
  std::vector<std::string> items;  ///< formatted as stored (with their terminators)
};

//! What a run adds to the store in one batch: its record (written whole) and the events that
//! follow those stored, formatted as sent.
struct RunWrite {
  RunRecord record;
  Appended events;
};

//! One study as stored. Documents are JSON text as served.
struct StudyRecord {
  std::uint64_t id = 0;
  std::string status;  ///< JobStatus name
  bool final = false;
  std::string entry;   ///< GET /api/studies entry
  std::string detail;  ///< GET /api/studies/{id} (with the summary once done)
};

//! The parts of a study that grow: each an append-only sequence of items.
enum class StudyPart {
  events = 0, ///< formatted events ("id: …\n\n" each), ids 1, 2, …
  trials = 1, ///< trial lines, each ending in "\n", in trial order
  paths = 2,  ///< {"path", "trial"} documents of the first trials, each ending in "\n"
};

//! What a study adds to the store in one batch: its record (written whole) and, per part, the
//! items that follow those stored.
struct StudyWrite {
  StudyRecord record;
  Appended events, trials, paths;
};

//! One transaction.
struct WriteBatch {
  std::vector<RunWrite> runs;
  std::vector<std::uint64_t> removed; ///< runs to delete with their events
  std::uint64_t next_id = 0;          ///< the next run id to hand out (never decreases)
  std::vector<StudyWrite> studies;
  std::vector<std::uint64_t> removed_studies; ///< studies to delete with their parts
  std::uint64_t next_study_id = 0;            ///< the next study id (never decreases)
};

//! The store failed (I/O error, corrupt file, full disk). The message names the path.
class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class JobStore {
 public:
  virtual ~JobStore() = default;

  //! Applies the batch atomically. Throws StoreError.
  virtual void write(const WriteBatch& batch) = 0;

  //! Records newest first with ids below `before` (0: from the newest), at most `limit`;
  //! summary and status only (no detail, result or CSV).
  virtual std::vector<RunRecord> list(std::uint64_t before, std::size_t limit) const = 0;
  //! The whole record, or nothing if there is no such run.
  virtual std::optional<RunRecord> load(std::uint64_t id) const = 0;
  //! The run's events in id order (ids 1, 2, …).
  virtual std::vector<std::string> events(std::uint64_t id) const = 0;

  //! Ids of the runs whose status is not final, oldest first.
  virtual std::vector<std::uint64_t> unfinished() const = 0;
  //! Every run's id and status, oldest first.
  virtual std::vector<std::pair<std::uint64_t, std::string>> statuses() const = 0;
  //! Ids of the runs whose status is final, oldest first.
  virtual std::vector<std::uint64_t> finished() const = 0;
  //! Bytes the stored runs and studies take (live pages for SQLite).
  virtual std::size_t data_bytes() const = 0;
  //! The first id never handed out (1 for an empty store).
  virtual std::uint64_t next_id() const = 0;
  //! Where the data lives, for messages ("memory" or the database file).
  virtual std::string location() const = 0;

  //! Every stored study, oldest first: id, status, final and entry (no detail).
  virtual std::vector<StudyRecord> studies() const = 0;
  //! The whole record, or nothing if there is no such study.
  virtual std::optional<StudyRecord> load_study(std::uint64_t id) const = 0;
  //! One part of a study: its items concatenated, in order ("" if none).
  virtual std::string study_part(std::uint64_t id, StudyPart part) const = 0;
  //! The first study id never handed out (1 for an empty store).
  virtual std::uint64_t next_study_id() const = 0;
};

//! Everything in this process's memory, lost at exit.
std::unique_ptr<JobStore> make_memory_store();

//! The SQLite database `runs.sqlite3` in `data_dir` (created with the directory if missing), in
//! WAL mode. Throws StoreError naming the path if the directory cannot be created or written,
//! or the file is not a sound database.
std::unique_ptr<JobStore> open_sqlite_store(const std::string& data_dir);

//! Splits concatenated lines (each ending in "\n") back into lines, "\n" kept.
std::vector<std::string> split_lines(const std::string& text);

//! Splits concatenated formatted events ("id: …\n…\n\n" each) back into single events.
std::vector<std::string> split_events(const std::string& text);

}  // namespace cdnc::server
