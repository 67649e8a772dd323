#include "catalog/sqlite.hpp"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "core/error.hpp"

namespace caldera::catalog {

namespace {

/// A path as the file: URI SQLite reads (sqlite.org, "Uniform Resource Identifiers"): made
/// absolute, with one leading '/' (after "file://" an empty authority; "//x" would name host x),
/// and '?', '#', '%' and every byte outside printable ASCII percent-encoded, since they would
/// end or escape the path.
std::string file_uri(const std::string& path, const char* query) {
  std::string absolute = std::filesystem::absolute(path).string();
  const std::size_t first = absolute.find_first_not_of('/');
  absolute = "/" + (first == std::string::npos ? std::string() : absolute.substr(first));
  std::string uri = "file://";
  for (const unsigned char c : absolute) {
    if (c == '?' || c == '#' || c == '%' || c <= 0x20 || c >= 0x7f) {
      static const char* const hex = "0123456789ABCDEF";
      uri += '%';
      uri += hex[c >> 4];
      uri += hex[c & 15];
    } else {
      uri += static_cast<char>(c);
    }
  }
  return uri + "?" + query;
}

/// Opens `uri` read-only and reads its header, so that a file SQLite cannot open so fails here
/// rather than at the first query, waiting out another process's lock as every connection does.
/// Empty on success; else SQLite's message, with `db` closed.
std::string open_read_only(const std::string& uri, sqlite3** db) {
  int rc = sqlite3_open_v2(uri.c_str(), db, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI | SQLITE_OPEN_FULLMUTEX,
                           nullptr);
  if (rc == SQLITE_OK) {
    sqlite3_busy_timeout(*db, 30000);
    rc = sqlite3_exec(*db, "PRAGMA user_version", nullptr, nullptr, nullptr);
  }
  if (rc == SQLITE_OK) return {};
  std::string msg = *db != nullptr ? sqlite3_errmsg(*db) : sqlite3_errstr(rc);
  sqlite3_close(*db);
  *db = nullptr;
  return msg.empty() ? "unknown error" : msg;
}

}  // namespace

Database::Database(const std::string& path, const std::function<void(Database&)>& check, Access access)
    : path_(path), access_(access) {
  if (access == Access::read_only) {
    // Reading a WAL database with SQLite's mode=ro creates its -wal and -shm files where they are
    // missing, owned by this process, and leaves them: the catalogue's owner could then no longer
    // write it. So a WAL catalogue with no write-ahead log to read (none, or an empty one: no
    // process has it open, or the last one checkpointed it) is read as immutable, which creates
    // nothing and takes no locks; one with a log is read through its -shm file, which must exist.
    std::error_code ec;
    const auto wal = std::filesystem::file_size(path + "-wal", ec);
    const bool has_log = !ec && wal > 0;
    // Bytes 18 and 19 of the header are 2 for a WAL database (sqlite.org, "Database File
    // Format"). A rollback-journal database is read with mode=ro, which locks as it reads and
    // creates nothing there: immutable would read a file another process may be rewriting.
    char header[20] = {};
    std::ifstream(path, std::ios::binary).read(header, sizeof header);
    const bool in_wal = header[18] == 2 && header[19] == 2;
    if (has_log && !std::filesystem::exists(path + "-shm", ec)) {
      throw InputError(path + ": a write-ahead log (" + path +
                       "-wal) is left beside the catalogue without its -shm file, by a process that did not "
                       "close it, and reading it would create that file; a caldera command that may write "
                       "the catalogue (such as `caldera status`, run by its owner) recovers it");
    }
    const std::string error =
        open_read_only(file_uri(path, in_wal && !has_log ? "immutable=1" : "mode=ro"), &db_);
    if (!error.empty()) throw RunError(path + ": cannot open the catalogue to read: " + error);
  } else if (sqlite3_open_v2(path.c_str(), &db_,
                             SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                             nullptr) != SQLITE_OK) {
    const std::string msg = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw RunError(path + ": cannot open the catalogue: " + msg);
  }
  // Another process may hold the write lock for a moment: wait up to 30 s on every statement.
  sqlite3_busy_timeout(db_, 30000);
  if (check) {
    try {
      check(*this);
    } catch (...) {
      sqlite3_close(db_);
      db_ = nullptr;
      throw;
    }
  }
  if (access == Access::read_only) return;
  // Switching a new file to WAL takes an exclusive lock, and SQLite answers SQLITE_BUSY at once,
  // without its busy handler, when another process is opening the same new file: retry for as
  // long as the busy timeout would have waited.
  for (int attempt = 0;; ++attempt) {
    const int rc = sqlite3_exec(db_, "PRAGMA journal_mode = WAL", nullptr, nullptr, nullptr);
    if (rc == SQLITE_OK) break;
    if ((rc != SQLITE_BUSY && rc != SQLITE_LOCKED) || attempt >= 3000) {
      const std::string msg = sqlite3_errmsg(db_);
      sqlite3_close(db_);
      db_ = nullptr;
      throw RunError(path + ": catalogue: cannot switch to WAL mode: " + msg);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  // FULL: each commit is on disk when it returns (the WAL is fsynced), so a run's `done` row or
  // a checkpoint's record survives a power loss as the files it names do; NORMAL would keep
  // the file whole but might lose the last commits. The catalogue commits a few times a run.
  exec("PRAGMA synchronous = FULL");
  exec("PRAGMA foreign_keys = ON");
}

Database::~Database() { sqlite3_close(db_); }

void Database::copy_into_memory() {
  sqlite3* memory = nullptr;
  if (sqlite3_open_v2(":memory:", &memory, SQLITE_OPEN_READWRITE | SQLITE_OPEN_FULLMUTEX, nullptr) !=
      SQLITE_OK) {
    sqlite3_close(memory);
    throw RunError(path_ + ": catalogue: cannot open an in-memory copy: out of memory");
  }
  sqlite3_backup* backup = sqlite3_backup_init(memory, "main", db_, "main");
  const int rc = backup != nullptr ? sqlite3_backup_step(backup, -1) : sqlite3_errcode(memory);
  sqlite3_backup_finish(backup);
  if (rc != SQLITE_DONE) {
    const std::string msg = sqlite3_errmsg(memory);
    sqlite3_close(memory);
    throw RunError(path_ + ": catalogue: cannot copy it into memory to read: " + msg);
  }
  sqlite3_close(db_);
  db_ = memory;
  exec("PRAGMA foreign_keys = ON");
}

void Database::fail(const std::string& what) const {
  // SQLite's "disk I/O error" names no cause; the usual ones are the folder's.
  const bool io = (sqlite3_extended_errcode(db_) & 0xff) == SQLITE_IOERR;
  throw RunError(
      path_ + ": catalogue: " + what + ": " + sqlite3_errmsg(db_) +
      (io ? " (is the disk full, or the catalogue's folder not writable for its -wal and -shm files?)" : ""));
}

void Database::exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err != nullptr ? err : "unknown error";
    sqlite3_free(err);
    throw RunError(path_ + ": catalogue: " + msg + " (in: " + sql.substr(0, 80) + ")");
  }
}

Statement Database::prepare(std::string_view sql) {
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &stmt, nullptr) != SQLITE_OK) {
    fail("cannot prepare '" + std::string(sql.substr(0, 80)) + "'");
  }
  return Statement(*this, stmt);
}

void Database::write(const std::function<void()>& body) {
  // BEGIN IMMEDIATE waits out the busy timeout; past it, keep trying (a long checkpoint of
  // another process) rather than hand "database is locked" to the user.
  for (int attempt = 0;; ++attempt) {
    const int rc = sqlite3_exec(db_, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr);
    if (rc == SQLITE_OK) break;
    if ((rc != SQLITE_BUSY && rc != SQLITE_LOCKED) || attempt >= 20) fail("cannot begin a write");
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  try {
    body();
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
  if (sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr) != SQLITE_OK) {
    const std::string msg = sqlite3_errmsg(db_);
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw RunError(path_ + ": catalogue: cannot commit: " + msg);
  }
}

Statement& Statement::bind(int index, const Value& v) {
  int rc = SQLITE_OK;
  if (std::holds_alternative<std::monostate>(v)) rc = sqlite3_bind_null(stmt_, index);
  if (const auto* i = std::get_if<std::int64_t>(&v)) rc = sqlite3_bind_int64(stmt_, index, *i);
  if (const auto* d = std::get_if<double>(&v)) rc = sqlite3_bind_double(stmt_, index, *d);
  if (const auto* s = std::get_if<std::string>(&v)) {
    rc = sqlite3_bind_text(stmt_, index, s->data(), static_cast<int>(s->size()), SQLITE_TRANSIENT);
  }
  if (rc != SQLITE_OK) db_->fail("cannot bind parameter " + std::to_string(index));
  return *this;
}

bool Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  db_->fail("statement failed");
}

void Statement::run() {
  while (step()) {
  }
}

void Statement::reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

Value Statement::value(int col) const {
  switch (sqlite3_column_type(stmt_, col)) {
    case SQLITE_INTEGER:
      return sqlite3_column_int64(stmt_, col);
    case SQLITE_FLOAT:
      return sqlite3_column_double(stmt_, col);
    case SQLITE_TEXT:
      return text(col);
    default:
      return std::monostate{};
  }
}

std::string Statement::text(int col) const {
  const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, col));
  return p != nullptr ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col))) : "";
}

}  // namespace caldera::catalog
