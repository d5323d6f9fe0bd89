// The SQLite JobStore: the only file with SQL. A thin RAII wrapper of our own over the C API
// (one handle type, one statement type) rather than SQLiteCpp: it runs a dozen fixed statements, and the
// C API through Debian's libsqlite3-dev is one dependency fewer for the image and the build.
//
// Layout: runs(id, status, final, summary, detail, result, csv), events(run_id, first_event,
// last_event, text) with one row per written batch of a run's formatted events, meta(next_id,
// next_study_id); studies(id, status, final, entry, detail) and study_parts(study_id, part,
// first_item, last_item, text) with one row per written batch of a part (StudyPart).
// WAL mode with synchronous=NORMAL: a committed batch survives the process being killed (the
// OS has it); a power cut may lose the last batches, never the file's consistency.
#include <sqlite3.h>

#include <filesystem>
#include <mutex>
#include <utility>

#include "store/job_store.hpp"

namespace cdnc::server {

namespace {

//! One connection.
class Database {
 public:
  Database(const std::string& path, int flags) : path_(path) {
    if (sqlite3_open_v2(path.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
      const std::string message = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      db_ = nullptr;
      throw StoreError("cannot open " + path + ": " + message);
    }
    sqlite3_busy_timeout(db_, 5000);
    sqlite3_extended_result_codes(db_, 1);
  }
  ~Database() { sqlite3_close(db_); }
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  sqlite3* get() const { return db_; }
  const std::string& path() const { return path_; }

  [[noreturn]] void fail(const std::string& what) const {
    throw StoreError(path_ + ": " + what + ": " + sqlite3_errmsg(db_));
  }

  void exec(const char* sql) const {
    char* error = nullptr;
    if (sqlite3_exec(db_, sql, nullptr, nullptr, &error) != SQLITE_OK) {
      const std::string message = error ? error : sqlite3_errmsg(db_);
      sqlite3_free(error);
      throw StoreError(path_ + ": " + message);
    }
  }

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
};

//! One prepared statement; bind(), then step() until it returns false.
class Statement {
 public:
  Statement(const Database& db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db.get(), sql, -1, &stmt_, nullptr) != SQLITE_OK) db.fail("prepare");
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, std::int64_t value) {
    check(sqlite3_bind_int64(stmt_, i, value));
    return *this;
  }
  Statement& bind(int i, const std::string& text) {
    check(sqlite3_bind_text(stmt_, i, text.data(), static_cast<int>(text.size()), SQLITE_TRANSIENT));
    return *this;
  }
  Statement& bind(int i, const std::optional<std::string>& text) {
    if (text) return bind(i, *text);
    check(sqlite3_bind_null(stmt_, i));
    return *this;
  }
  //! True while there is a row.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    db_.fail("step");
  }
  void run() {
    while (step()) {
    }
    sqlite3_reset(stmt_);
  }
  std::int64_t integer(int column) const { return sqlite3_column_int64(stmt_, column); }
  bool is_null(int column) const { return sqlite3_column_type(stmt_, column) == SQLITE_NULL; }
  std::string text(int column) const {
    const auto* data = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, column));
    return data ? std::string(data, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, column)))
                : std::string();
  }
  std::optional<std::string> optional_text(int column) const {
    if (is_null(column)) return std::nullopt;
    return text(column);
  }

 private:
  void check(int rc) const {
    if (rc != SQLITE_OK) db_.fail("bind");
  }
  const Database& db_;
  sqlite3_stmt* stmt_ = nullptr;
};

constexpr const char* kSchema = R"(
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
  id INTEGER PRIMARY KEY,
  status TEXT NOT NULL,
  final INTEGER NOT NULL,
  summary TEXT NOT NULL,
  detail TEXT NOT NULL,
  result TEXT,
  csv TEXT
);
CREATE TABLE IF NOT EXISTS events (
  run_id INTEGER NOT NULL,
  first_event INTEGER NOT NULL,
  last_event INTEGER NOT NULL,
  text TEXT NOT NULL,
  PRIMARY KEY (run_id, first_event)
) WITHOUT ROWID;
INSERT OR IGNORE INTO meta (key, value) VALUES ('next_id', 1);
CREATE TABLE IF NOT EXISTS studies (
  id INTEGER PRIMARY KEY,
  status TEXT NOT NULL,
  final INTEGER NOT NULL,
  entry TEXT NOT NULL,
  detail TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS study_parts (
  study_id INTEGER NOT NULL,
  part INTEGER NOT NULL,
  first_item INTEGER NOT NULL,
  last_item INTEGER NOT NULL,
  text TEXT NOT NULL,
  PRIMARY KEY (study_id, part, first_item)
) WITHOUT ROWID;
INSERT OR IGNORE INTO meta (key, value) VALUES ('next_study_id', 1);
)";

class SqliteStore final : public JobStore {
 public:
  explicit SqliteStore(const std::string& path)
      : writer_(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX) {
    // A file that is not a database fails here (SQLITE_NOTADB), one that is damaged at the
    // integrity check.
    writer_.exec("PRAGMA journal_mode=WAL");
    {
      Statement mode(writer_, "PRAGMA journal_mode");
      if (!mode.step() || mode.text(0) != "wal") {
        throw StoreError(path + ": cannot switch to WAL mode (journal_mode " + mode.text(0) + ")");
      }
    }
    writer_.exec("PRAGMA synchronous=NORMAL");
    {
      Statement check(writer_, "PRAGMA quick_check");
      std::string problems;
      while (check.step()) {
        if (check.text(0) != "ok") problems += (problems.empty() ? "" : "; ") + check.text(0);
      }
      if (!problems.empty()) throw StoreError(path + ": the database is damaged: " + problems);
    }
    // Creating the schema is also the proof that the file can be written.
    writer_.exec("BEGIN IMMEDIATE");
    writer_.exec(kSchema);
    writer_.exec("UPDATE meta SET value = value WHERE key = 'next_id'");
    writer_.exec("COMMIT");
    reader_ = std::make_unique<Database>(path, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX);
  }

  void write(const WriteBatch& batch) override {
    std::lock_guard lock(write_mutex_);
    writer_.exec("BEGIN IMMEDIATE");
    try {
      Statement put(writer_,
                    "INSERT INTO runs (id, status, final, summary, detail, result, csv) "
                    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7) ON CONFLICT (id) DO UPDATE SET "
                    "status = ?2, final = ?3, summary = ?4, detail = ?5, "
                    "result = coalesce(?6, result), csv = coalesce(?7, csv)");
      Statement add_events(writer_,
                           "INSERT OR REPLACE INTO events (run_id, first_event, last_event, text) "
                           "VALUES (?1, ?2, ?3, ?4)");
      for (const RunWrite& w : batch.runs) {
        const RunRecord& r = w.record;
        put.bind(1, static_cast<std::int64_t>(r.id)).bind(2, r.status)
            .bind(3, std::int64_t{r.final ? 1 : 0}).bind(4, r.summary).bind(5, r.detail)
            .bind(6, r.result).bind(7, r.csv);
        put.run();
        if (!w.events.items.empty()) {
          std::string text;
          for (const auto& e : w.events.items) text += e;
          add_events.bind(1, static_cast<std::int64_t>(r.id))
              .bind(2, static_cast<std::int64_t>(w.events.first))
              .bind(3, static_cast<std::int64_t>(w.events.first + w.events.items.size() - 1))
              .bind(4, text);
          add_events.run();
        }
      }
      Statement remove_run(writer_, "DELETE FROM runs WHERE id = ?1");
      Statement remove_events(writer_, "DELETE FROM events WHERE run_id = ?1");
      for (std::uint64_t id : batch.removed) {
        remove_run.bind(1, static_cast<std::int64_t>(id)).run();
        remove_events.bind(1, static_cast<std::int64_t>(id)).run();
      }
      Statement next(writer_, "UPDATE meta SET value = max(value, ?1) WHERE key = 'next_id'");
      next.bind(1, static_cast<std::int64_t>(batch.next_id)).run();
      write_studies(batch);
      writer_.exec("COMMIT");
    } catch (...) {
      sqlite3_exec(writer_.get(), "ROLLBACK", nullptr, nullptr, nullptr);
      throw;
    }
  }

  std::vector<RunRecord> list(std::uint64_t before, std::size_t limit) const override {
    std::lock_guard lock(read_mutex_);
    Statement query(*reader_,
                    "SELECT id, status, final, summary FROM runs WHERE ?1 = 0 OR id < ?1 "
                    "ORDER BY id DESC LIMIT ?2");
    query.bind(1, static_cast<std::int64_t>(before)).bind(2, static_cast<std::int64_t>(limit));
    std::vector<RunRecord> out;
    while (query.step()) {
      RunRecord r;
      r.id = static_cast<std::uint64_t>(query.integer(0));
      r.status = query.text(1);
      r.final = query.integer(2) != 0;
      r.summary = query.text(3);
      out.push_back(std::move(r));
    }
    return out;
  }

  std::optional<RunRecord> load(std::uint64_t id) const override {
    std::lock_guard lock(read_mutex_);
    Statement query(*reader_,
                    "SELECT status, final, summary, detail, result, csv FROM runs WHERE id = ?1");
    query.bind(1, static_cast<std::int64_t>(id));
    if (!query.step()) return std::nullopt;
    RunRecord r;
    r.id = id;
    r.status = query.text(0);
    r.final = query.integer(1) != 0;
    r.summary = query.text(2);
    r.detail = query.text(3);
    r.result = query.optional_text(4);
    r.csv = query.optional_text(5);
    return r;
  }

  std::vector<std::string> events(std::uint64_t id) const override {
    std::lock_guard lock(read_mutex_);
    Statement query(*reader_, "SELECT text FROM events WHERE run_id = ?1 ORDER BY first_event");
    query.bind(1, static_cast<std::int64_t>(id));
    std::vector<std::string> out;
    while (query.step()) {
      for (auto& e : split_events(query.text(0))) out.push_back(std::move(e));
    }
    return out;
  }

  std::vector<std::uint64_t> unfinished() const override { return ids(0); }
  std::vector<std::pair<std::uint64_t, std::string>> statuses() const override {
    std::lock_guard lock(read_mutex_);
    Statement query(*reader_, "SELECT id, status FROM runs ORDER BY id");
    std::vector<std::pair<std::uint64_t, std::string>> out;
    while (query.step()) out.emplace_back(static_cast<std::uint64_t>(query.integer(0)), query.text(1));
    return out;
  }
  std::vector<std::uint64_t> finished() const override { return ids(1); }

  std::size_t data_bytes() const override {
    std::lock_guard lock(read_mutex_);
    auto pragma = [&](const char* sql) {
      Statement query(*reader_, sql);
      return query.step() ? query.integer(0) : 0;
    };
    const std::int64_t pages = pragma("PRAGMA page_count") - pragma("PRAGMA freelist_count");
    return static_cast<std::size_t>(std::max<std::int64_t>(pages, 0) * pragma("PRAGMA page_size"));
  }

  std::uint64_t next_id() const override {
    std::lock_guard lock(read_mutex_);
    Statement query(*reader_, "SELECT value FROM meta WHERE key = 'next_id'");
    return query.step() ? static_cast<std::uint64_t>(query.integer(0)) : 1;
  }

  std::string location() const override { return writer_.path(); }

  std::vector<StudyRecord> studies() const override {
    std::lock_guard lock(read_mutex_);
    Statement query(*reader_, "SELECT id, status, final, entry FROM studies ORDER BY id");
    std::vector<StudyRecord> out;
    while (query.step()) {
      StudyRecord r;
      r.id = static_cast<std::uint64_t>(query.integer(0));
      r.status = query.text(1);
      r.final = query.integer(2) != 0;
      r.entry = query.text(3);
      out.push_back(std::move(r));
    }
    return out;
  }

  std::optional<StudyRecord> load_study(std::uint64_t id) const override {
    std::lock_guard lock(read_mutex_);
    Statement query(*reader_, "SELECT status, final, entry, detail FROM studies WHERE id = ?1");
    query.bind(1, static_cast<std::int64_t>(id));
    if (!query.step()) return std::nullopt;
    StudyRecord r;
    r.id = id;
    r.status = query.text(0);
    r.final = query.integer(1) != 0;
    r.entry = query.text(2);
    r.detail = query.text(3);
    return r;
  }

  std::string study_part(std::uint64_t id, StudyPart part) const override {
    std::lock_guard lock(read_mutex_);
    Statement query(*reader_,
                    "SELECT text FROM study_parts WHERE study_id = ?1 AND part = ?2 "
                    "ORDER BY first_item");
    query.bind(1, static_cast<std::int64_t>(id)).bind(2, static_cast<std::int64_t>(part));
    std::string out;
    while (query.step()) out += query.text(0);
    return out;
  }

  std::uint64_t next_study_id() const override {
    std::lock_guard lock(read_mutex_);
    Statement query(*reader_, "SELECT value FROM meta WHERE key = 'next_study_id'");
    return query.step() ? static_cast<std::uint64_t>(query.integer(0)) : 1;
  }

 private:
  //! The studies of a batch, inside write()'s transaction.
  void write_studies(const WriteBatch& batch) {
    Statement put(writer_,
                  "INSERT INTO studies (id, status, final, entry, detail) VALUES (?1, ?2, ?3, ?4, ?5) "
                  "ON CONFLICT (id) DO UPDATE SET status = ?2, final = ?3, entry = ?4, detail = ?5");
    Statement add_part(writer_,
                       "INSERT OR REPLACE INTO study_parts (study_id, part, first_item, last_item, text) "
                       "VALUES (?1, ?2, ?3, ?4, ?5)");
    for (const StudyWrite& w : batch.studies) {
      const StudyRecord& r = w.record;
      put.bind(1, static_cast<std::int64_t>(r.id)).bind(2, r.status)
          .bind(3, std::int64_t{r.final ? 1 : 0}).bind(4, r.entry).bind(5, r.detail);
      put.run();
      const std::pair<StudyPart, const Appended*> parts[] = {
          {StudyPart::events, &w.events}, {StudyPart::trials, &w.trials}, {StudyPart::paths, &w.paths}};
      for (const auto& [part, items] : parts) {
        if (items->items.empty()) continue;
        std::string text;
        for (const auto& item : items->items) text += item;
        add_part.bind(1, static_cast<std::int64_t>(r.id))
            .bind(2, static_cast<std::int64_t>(part))
            .bind(3, static_cast<std::int64_t>(items->first))
            .bind(4, static_cast<std::int64_t>(items->first + items->items.size() - 1))
            .bind(5, text);
        add_part.run();
      }
    }
    Statement remove_study(writer_, "DELETE FROM studies WHERE id = ?1");
    Statement remove_parts(writer_, "DELETE FROM study_parts WHERE study_id = ?1");
    for (std::uint64_t id : batch.removed_studies) {
      remove_study.bind(1, static_cast<std::int64_t>(id)).run();
      remove_parts.bind(1, static_cast<std::int64_t>(id)).run();
    }
    Statement next(writer_, "UPDATE meta SET value = max(value, ?1) WHERE key = 'next_study_id'");
    next.bind(1, static_cast<std::int64_t>(batch.next_study_id)).run();
  }

  std::vector<std::uint64_t> ids(int final) const {
    std::lock_guard lock(read_mutex_);
    Statement query(*reader_, "SELECT id FROM runs WHERE final = ?1 ORDER BY id");
    query.bind(1, std::int64_t{final});
    std::vector<std::uint64_t> out;
    while (query.step()) out.push_back(static_cast<std::uint64_t>(query.integer(0)));
    return out;
  }

  Database writer_;
  std::unique_ptr<Database> reader_;
  std::mutex write_mutex_;
  mutable std::mutex read_mutex_;
};

}  // namespace

std::unique_ptr<JobStore> open_sqlite_store(const std::string& data_dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(data_dir, ec);
  if (ec) throw StoreError("cannot create data directory " + data_dir + ": " + ec.message());
  if (!fs::is_directory(data_dir, ec)) {
    throw StoreError("data directory " + data_dir + " is not a directory");
  }
  // Only the server's user reads runs (a directory or database made by an older version was
  // 0755 / 0644).
  fs::permissions(data_dir, fs::perms::owner_all, fs::perm_options::replace, ec);
  const std::string path = (fs::path(data_dir) / "runs.sqlite3").string();
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) {
    if (fs::exists(path + suffix, ec)) {
      fs::permissions(path + suffix, fs::perms::owner_read | fs::perms::owner_write, fs::perm_options::replace, ec);
    }
  }
  return std::make_unique<SqliteStore>(path);
}

}  // namespace cdnc::server
