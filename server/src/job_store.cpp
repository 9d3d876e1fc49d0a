#include "job_store.hpp"

#include <sqlite3.h>

#include <stdexcept>

namespace recoat::server {

const char* to_string(JobState s) {
  switch (s) {
    case JobState::queued: return "queued";
    case JobState::running: return "running";
    case JobState::succeeded: return "succeeded";
    case JobState::failed: return "failed";
    case JobState::cancelled: return "cancelled";
  }
  return "?";
}

std::optional<JobState> parse_job_state(const std::string& s) {
  for (JobState st : {JobState::queued, JobState::running, JobState::succeeded, JobState::failed, JobState::cancelled})
    if (s == to_string(st)) return st;
  return std::nullopt;
}

namespace {

constexpr const char* kColumns =
    "seq, id, state, kind, name, spec, spec_hash, idempotency_key, created, started, finished, progress, stage, "
    "error, attempts, particles, files, metrics, summary, wall_time, executor_ref";

// A prepared statement that finalizes itself; bind() by 1-based index.
class Statement {
 public:
  Statement(sqlite3* db, const std::string& sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt_, nullptr) != SQLITE_OK)
      throw std::runtime_error(std::string("SQLite prepare: ") + sqlite3_errmsg(db));
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement& bind(int i, const std::string& v) {
    sqlite3_bind_text(stmt_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Statement& bind_or_null(int i, const std::string& v) {
    if (v.empty()) sqlite3_bind_null(stmt_, i);
    else bind(i, v);
    return *this;
  }
  Statement& bind(int i, std::int64_t v) {
    sqlite3_bind_int64(stmt_, i, v);
    return *this;
  }
  Statement& bind(int i, double v) {
    sqlite3_bind_double(stmt_, i, v);
    return *this;
  }
  bool step() {  // true: a row is ready
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw std::runtime_error(std::string("SQLite step: ") + sqlite3_errmsg(db_));
  }
  std::string text(int c) const {
    const auto* t = sqlite3_column_text(stmt_, c);
    return t ? std::string(reinterpret_cast<const char*>(t), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, c)))
             : std::string();
  }
  std::int64_t integer(int c) const { return sqlite3_column_int64(stmt_, c); }
  double real(int c) const { return sqlite3_column_double(stmt_, c); }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

JobRecord read_row(const Statement& s) {
  JobRecord j;
  j.seq = s.integer(0);
  j.id = s.text(1);
  j.state = parse_job_state(s.text(2)).value_or(JobState::failed);
  j.kind = s.text(3);
  j.name = s.text(4);
  j.spec = s.text(5);
  j.spec_hash = s.text(6);
  j.idempotency_key = s.text(7);
  j.created = s.text(8);
  j.started = s.text(9);
  j.finished = s.text(10);
  j.progress = s.real(11);
  j.stage = s.text(12);
  j.error = s.text(13);
  j.attempts = static_cast<int>(s.integer(14));
  j.particles = s.integer(15);
  j.files = s.text(16);
  j.metrics = s.text(17);
  j.summary = s.text(18);
  j.wall_time = s.real(19);
  j.executor_ref = s.text(20);
  return j;
}

}  // namespace

JobStore::JobStore(const std::filesystem::path& file) : file_(file) {
  if (sqlite3_open_v2(file.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    throw std::runtime_error("cannot open job database " + file.string() + ": " + why);
  }
  sqlite3_busy_timeout(db_, 5000);
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=FULL");
  exec(
      "CREATE TABLE IF NOT EXISTS jobs ("
      " seq INTEGER PRIMARY KEY AUTOINCREMENT, id TEXT UNIQUE NOT NULL, state TEXT NOT NULL,"
      " kind TEXT NOT NULL, name TEXT NOT NULL, spec TEXT NOT NULL, spec_hash TEXT NOT NULL,"
      " idempotency_key TEXT UNIQUE, created TEXT NOT NULL, started TEXT, finished TEXT,"
      " progress REAL NOT NULL DEFAULT 0, stage TEXT, error TEXT, attempts INTEGER NOT NULL DEFAULT 0,"
      " particles INTEGER NOT NULL DEFAULT 0, files TEXT, metrics TEXT, summary TEXT, wall_time REAL)");
  exec("CREATE INDEX IF NOT EXISTS jobs_state ON jobs (state, seq)");
  // Added with the Slurm executor: a data folder from before it gets the column.
  bool has_executor_ref = false;
  {
    Statement columns(db_, "PRAGMA table_info(jobs)");
    while (columns.step()) has_executor_ref |= columns.text(1) == "executor_ref";
  }
  if (!has_executor_ref) exec("ALTER TABLE jobs ADD COLUMN executor_ref TEXT");
}

JobStore::~JobStore() {
  for (sqlite3* r : idle_readers_) sqlite3_close(r);
  sqlite3_close(db_);
}

class JobStore::Reader {
 public:
  explicit Reader(JobStore& store) : store_(store) {
    {
      std::lock_guard lock(store_.readers_mutex_);
      if (!store_.idle_readers_.empty()) {
        db_ = store_.idle_readers_.back();
        store_.idle_readers_.pop_back();
        return;
      }
    }
    if (sqlite3_open_v2(store_.file_.c_str(), &db_, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, nullptr) != SQLITE_OK) {
      const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      throw std::runtime_error("cannot open job database for reading: " + why);
    }
    sqlite3_busy_timeout(db_, 5000);
  }
  ~Reader() {
    std::lock_guard lock(store_.readers_mutex_);
    if (store_.idle_readers_.size() < kMaxIdle) store_.idle_readers_.push_back(db_);
    else sqlite3_close(db_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  sqlite3* db() const { return db_; }

 private:
  static constexpr std::size_t kMaxIdle = 8;
  JobStore& store_;
  sqlite3* db_ = nullptr;
};

void JobStore::exec(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string why = err ? err : "unknown error";
    sqlite3_free(err);
    throw std::runtime_error(std::string("SQLite: ") + why + " in: " + sql);
  }
}

std::optional<JobRecord> JobStore::insert_unless_key_exists(JobRecord& job) {
  std::lock_guard lock(mutex_);
  exec("BEGIN IMMEDIATE");
  try {
    if (!job.idempotency_key.empty()) {
      Statement q(db_, std::string("SELECT ") + kColumns + " FROM jobs WHERE idempotency_key = ?");
      q.bind(1, job.idempotency_key);
      if (q.step()) {
        JobRecord existing = read_row(q);
        exec("COMMIT");
        return existing;
      }
    }
    Statement ins(db_,
                  "INSERT INTO jobs (id, state, kind, name, spec, spec_hash, idempotency_key, created, particles) "
                  "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)");
    ins.bind(1, job.id).bind(2, std::string(to_string(job.state))).bind(3, job.kind).bind(4, job.name);
    ins.bind(5, job.spec).bind(6, job.spec_hash).bind_or_null(7, job.idempotency_key).bind(8, job.created);
    ins.bind(9, job.particles);
    ins.step();
    job.seq = sqlite3_last_insert_rowid(db_);
    exec("COMMIT");
  } catch (...) {
    exec("ROLLBACK");
    throw;
  }
  return std::nullopt;
}

void JobStore::save(const JobRecord& j) {
  std::lock_guard lock(mutex_);
  Statement s(db_,
              "UPDATE jobs SET state = ?, started = ?, finished = ?, progress = ?, stage = ?, error = ?, "
              "attempts = ?, files = ?, metrics = ?, summary = ?, wall_time = ?, executor_ref = ? WHERE id = ?");
  s.bind(1, std::string(to_string(j.state))).bind_or_null(2, j.started).bind_or_null(3, j.finished);
  s.bind(4, j.progress).bind(5, j.stage).bind_or_null(6, j.error).bind(7, std::int64_t{j.attempts});
  s.bind_or_null(8, j.files).bind_or_null(9, j.metrics).bind_or_null(10, j.summary).bind(11, j.wall_time);
  s.bind_or_null(12, j.executor_ref).bind(13, j.id);
  s.step();
}

void JobStore::save_progress(const std::string& id, double progress, const std::string& stage) {
  std::lock_guard lock(mutex_);
  Statement s(db_, "UPDATE jobs SET progress = ?, stage = ? WHERE id = ? AND state IN ('queued', 'running')");
  s.bind(1, progress).bind(2, stage).bind(3, id);
  s.step();
}

bool JobStore::remove(const std::string& id) {
  std::lock_guard lock(mutex_);
  Statement s(db_, "DELETE FROM jobs WHERE id = ?");
  s.bind(1, id);
  s.step();
  return sqlite3_changes(db_) > 0;
}

std::optional<JobRecord> JobStore::find_by_key(const std::string& key) {
  std::lock_guard lock(mutex_);
  Statement s(db_, std::string("SELECT ") + kColumns + " FROM jobs WHERE idempotency_key = ?");
  s.bind(1, key);
  if (!s.step()) return std::nullopt;
  return read_row(s);
}

std::optional<JobRecord> JobStore::get(const std::string& id) {
  Reader reader(*this);
  Statement s(reader.db(), std::string("SELECT ") + kColumns + " FROM jobs WHERE id = ?");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return read_row(s);
}

std::vector<JobRecord> JobStore::list(std::optional<JobState> state, std::int64_t after_seq, int limit) {
  Reader reader(*this);
  std::string sql = std::string("SELECT ") + kColumns + " FROM jobs WHERE seq > ?";
  if (state) sql += " AND state = ?";
  sql += " ORDER BY seq LIMIT ?";
  Statement s(reader.db(), sql);
  int i = 1;
  s.bind(i++, after_seq);
  if (state) s.bind(i++, std::string(to_string(*state)));
  s.bind(i, std::int64_t{limit});
  std::vector<JobRecord> out;
  while (s.step()) out.push_back(read_row(s));
  return out;
}

std::size_t JobStore::count(JobState state) {
  std::lock_guard lock(mutex_);
  Statement s(db_, "SELECT COUNT(*) FROM jobs WHERE state = ?");
  s.bind(1, std::string(to_string(state)));
  s.step();
  return static_cast<std::size_t>(s.integer(0));
}

}  // namespace recoat::server
