#pragma once
// A thin RAII layer over SQLite's C API: a connection, prepared statements with bound values,
// and write transactions that begin IMMEDIATE (taking the write lock up front, so that two
// writers never deadlock on an upgrade) and retry while another process holds the lock.
// Errors throw RunError naming the database and what failed.

#include <sqlite3.h>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

namespace caldera::catalog {

/// A value as SQLite stores it: NULL, INTEGER, REAL or TEXT.
using Value = std::variant<std::monostate, std::int64_t, double, std::string>;

class Statement;

/// How a connection may use its file.
enum class Access {
  read_write,  ///< creates the file, switches it to WAL; every command that writes
  /// Never writes, beside the file included: a WAL database with no write-ahead log to read is
  /// opened immutable, any other with SQLite's mode=ro (db/README.md).
  read_only,
};

class Database {
 public:
  /// Opens (creating) the file in WAL mode with a busy timeout and foreign keys on. `check`, when
  /// given, runs on the open connection before anything is written (switching to WAL writes the
  /// file's header); what it throws closes the connection and propagates. With Access::read_only
  /// the file must exist and nothing is written; a write fails.
  explicit Database(const std::string& path, const std::function<void(Database&)>& check = {},
                    Access access = Access::read_write);
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;
  ~Database();

  void exec(const std::string& sql);
  Statement prepare(std::string_view sql);
  /// Runs `body` in BEGIN IMMEDIATE ... COMMIT, rolling back when it throws. Waits for the
  /// write lock (the busy timeout, then retries) instead of failing with "database is locked".
  void write(const std::function<void()>& body);
  /// Replaces the connection to the file by one to a copy of it in memory (SQLite's online
  /// backup), which the file never sees again; path() still names the file. How a read-only
  /// catalogue of an older schema is upgraded for reading without writing it.
  void copy_into_memory();
  std::int64_t changes() const { return sqlite3_changes64(db_); }
  const std::string& path() const { return path_; }
  bool read_only() const { return access_ == Access::read_only; }
  sqlite3* handle() { return db_; }

  [[noreturn]] void fail(const std::string& what) const;

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
  Access access_ = Access::read_write;
};

class Statement {
 public:
  Statement(Database& db, sqlite3_stmt* stmt) : db_(&db), stmt_(stmt) {}
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement(Statement&& o) noexcept : db_(o.db_), stmt_(o.stmt_) { o.stmt_ = nullptr; }
  ~Statement() { sqlite3_finalize(stmt_); }

  /// Binds parameter `index` (1-based).
  Statement& bind(int index, const Value& v);
  Statement& bind(int index, std::int64_t v) { return bind(index, Value{v}); }
  Statement& bind(int index, int v) { return bind(index, Value{std::int64_t{v}}); }
  Statement& bind(int index, double v) { return bind(index, Value{v}); }
  Statement& bind(int index, const std::string& v) { return bind(index, Value{v}); }
  Statement& bind(int index, const char* v) { return bind(index, Value{std::string(v)}); }
  /// Steps once: true while a row is available.
  bool step();
  /// Steps until done (for statements without rows).
  void run();
  void reset();

  int columns() const { return sqlite3_column_count(stmt_); }
  std::string name(int col) const { return sqlite3_column_name(stmt_, col); }
  Value value(int col) const;
  std::int64_t integer(int col) const { return sqlite3_column_int64(stmt_, col); }
  double real(int col) const { return sqlite3_column_double(stmt_, col); }
  std::string text(int col) const;
  bool is_null(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }

 private:
  Database* db_;
  sqlite3_stmt* stmt_;
};

}  // namespace caldera::catalog
