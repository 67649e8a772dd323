#include "catalog/sqlite.hpp"

#include <chrono>
#include <filesystem>
#include <thread>

#include "core/error.hpp"

namespace caldera::catalog {

namespace {

/// A path as the file: URI SQLite reads (sqlite.org, "Uniform Resource Identifiers"): '?', '#'
/// and '%' would end or escape the path, so they and every byte outside printable ASCII are
/// percent-encoded.
std::string file_uri(const std::string& path, const char* query) {
  std::string uri = "file:";
  for (const unsigned char c : path) {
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

/// Opens `path` read-only and reads its header, so that a file SQLite cannot open in this mode
/// fails here rather than at the first query; SQLITE_OK or the error code, with `db` closed.
int open_read_only(const std::string& uri, sqlite3** db) {
  int rc = sqlite3_open_v2(uri.c_str(), db, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI | SQLITE_OPEN_FULLMUTEX,
                           nullptr);
  if (rc == SQLITE_OK) rc = sqlite3_exec(*db, "PRAGMA user_version", nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_close(*db);
    *db = nullptr;
  }
  return rc;
}

}  // namespace

Database::Database(const std::string& path, const std::function<void(Database&)>& check, Access access)
    : path_(path), access_(access) {
  if (access == Access::read_only) {
    // mode=ro still needs the -shm file of a WAL database, and creates it where it can. Where it
    // cannot, only an immutable open reads the file, and that ignores a write-ahead log: refuse
    // then, rather than show what the last checkpoint left.
    int rc = open_read_only(file_uri(path, "mode=ro"), &db_);
    // Which of the two SQLite answers depends on why the -shm file cannot be made.
    if ((rc & 0xff) == SQLITE_CANTOPEN || (rc & 0xff) == SQLITE_READONLY) {
      std::error_code ec;
      const auto wal = std::filesystem::file_size(path + "-wal", ec);
      if (ec || wal == 0) {
        rc = open_read_only(file_uri(path, "immutable=1"), &db_);
      } else {
        throw InputError(
            path + ": the catalogue is read-only here and has a write-ahead log (" + path +
            "-wal) that SQLite cannot read without writing beside it; checkpoint it where it can "
            "be written (sqlite3 " +
            path +
            " 'PRAGMA wal_checkpoint(TRUNCATE)'), or copy both "
            "files somewhere writable");
      }
    }
    if (rc != SQLITE_OK) throw RunError(path + ": cannot open the catalogue to read: " + sqlite3_errstr(rc));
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
  exec("PRAGMA synchronous = NORMAL");  // WAL: durable at checkpoints, never corrupt
  exec("PRAGMA foreign_keys = ON");
}

Database::~Database() { sqlite3_close(db_); }

void Database::fail(const std::string& what) const {
  throw RunError(path_ + ": catalogue: " + what + ": " + sqlite3_errmsg(db_));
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
