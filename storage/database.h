// RAII layer over the SQLite C API: one connection, prepared statements, immediate transactions
// and schema migrations by PRAGMA user_version (engineering-notes A3).
//
// Thread safety: a Database (and its Statements) belongs to one thread at a time. The service
// keeps a single read-write connection, owned by its writer; readers open their own read-only one.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace autogyro::storage {

// Any SQLite failure; what() names the file, the operation and SQLite's own message.
class StorageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  // `sqlite_code`: SQLite's (extended) result code of the failure, 0 when not from SQLite.
  StorageError(const std::string& message, int sqlite_code) : std::runtime_error(message), sqlite_code_(sqlite_code) {}
  int sqlite_code() const { return sqlite_code_; }
  // Another connection held the lock beyond the busy timeout (SQLITE_BUSY or SQLITE_LOCKED):
  // trying again later may succeed.
  bool is_busy() const { return (sqlite_code_ & 0xff) == SQLITE_BUSY || (sqlite_code_ & 0xff) == SQLITE_LOCKED; }

 private:
  int sqlite_code_ = 0;
};

class Database;

// A prepared statement. Bind by 1-based index, step, read columns, reset to reuse.
class Statement {
 public:
  Statement(Database& database, std::string_view sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&&) = delete;

  Statement& bind(int index, std::int64_t value);
  Statement& bind(int index, double value);
  Statement& bind(int index, std::string_view text);
  // A zero-length blob (bytes == 0) is bound as an empty BLOB, never as NULL.
  Statement& bind_blob(int index, const void* data, std::size_t bytes);
  Statement& bind_null(int index);

  // Steps once; returns true while a row is available, false when done.
  // @throws StorageError on any error.
  bool step();
  // Steps to completion, expecting no rows.
  void run();
  void reset();

  std::int64_t column_int(int index) const;
  double column_double(int index) const;
  std::string column_text(int index) const;
  std::vector<unsigned char> column_blob(int index) const;
  bool column_is_null(int index) const;

 private:
  Database* database_;
  sqlite3_stmt* statement_ = nullptr;
};

enum class OpenMode { kReadWrite, kReadOnly };

class Database {
 public:
  // Opens (creating in read-write mode) the file at path; ":memory:" for an in-memory database.
  // Read-only: opened by read_only_uri(path) (immutable when the file cannot be written).
  // Read-write: WAL, synchronous=NORMAL, foreign keys on. Both modes: busy_timeout_ms [ms], how
  // long a statement waits for another connection's lock before failing with "database is locked".
  // @throws StorageError if the file cannot be opened, is not a database, or is locked.
  explicit Database(const std::string& path, OpenMode mode = OpenMode::kReadWrite,
                    int busy_timeout_ms = kDefaultBusyTimeoutMs);
  static constexpr int kDefaultBusyTimeoutMs = 5000;
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  void execute(std::string_view sql);  // for fixed SQL only, never user text
  std::int64_t user_version();
  std::string pragma_text(std::string_view pragma_name);  // e.g. "journal_mode"
  std::int64_t last_insert_rowid() const;
  std::int64_t changes() const;  // rows changed by the last INSERT, UPDATE or DELETE
  int busy_timeout_ms() const { return busy_timeout_ms_; }

  // Applies migrations[k] for every k >= user_version, each in its own immediate transaction,
  // then bumps user_version to k + 1. The version is re-read under the write lock, so several
  // connections may migrate the same file at once: each step runs exactly once.
  // @throws StorageError if the file's version is newer than this program knows.
  void migrate(const std::vector<std::string>& migrations);

  sqlite3* handle() const { return connection_; }
  const std::string& path() const { return path_; }
  [[noreturn]] void fail(std::string_view operation) const;

 private:
  // SQLite's message for the last error plus a hint for the common causes (locked, read-only).
  std::string describe_last_error() const;
  void set_wal_mode();

  sqlite3* connection_ = nullptr;
  std::string path_;
  int busy_timeout_ms_ = kDefaultBusyTimeoutMs;
};

// BEGIN IMMEDIATE ... COMMIT, rolled back by the destructor unless commit() was called.
class ImmediateTransaction {
 public:
  explicit ImmediateTransaction(Database& database);
  ~ImmediateTransaction();
  ImmediateTransaction(const ImmediateTransaction&) = delete;
  ImmediateTransaction& operator=(const ImmediateTransaction&) = delete;
  void commit();

 private:
  Database& database_;
  bool open_ = true;
};

// The name a read-only connection opens: "file://<absolute path, percent-encoded>?mode=ro", plus
// "&immutable=1" when nobody can write the file (it or its directory has no write permission bits,
// or the mount is read-only) and no non-empty -wal file is beside it: then SQLite creates no -wal
// or -shm file and takes no lock, so an archive on a read-only mount can be read.
std::string read_only_uri(const std::string& path);

// The SQLite library version this program runs with, e.g. "3.40.1".
std::string sqlite_version();

}  // namespace autogyro::storage
