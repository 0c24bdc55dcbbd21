#include "storage/database.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>
#include <utility>

namespace autogyro::storage {

namespace {

bool has_write_bits(const struct stat& info) { return (info.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)) != 0; }

// Whether nobody can be writing the file: it or its directory has no write permission bits, or
// access(2) says it cannot be written (a read-only mount: EROFS, also for root).
bool cannot_be_written(const std::string& path) {
  const std::filesystem::path file = std::filesystem::absolute(path);
  const std::filesystem::path directory = file.parent_path();
  struct stat info {};
  if (::stat(file.c_str(), &info) != 0) return false;  // absent: SQLite reports it
  if (!has_write_bits(info) || ::access(file.c_str(), W_OK) != 0) return true;
  if (::stat(directory.c_str(), &info) != 0) return false;
  return !has_write_bits(info) || ::access(directory.c_str(), W_OK) != 0;
}

std::string percent_encoded(const std::string& path) {
  std::string encoded;
  for (const unsigned char c : path) {
    if (std::isalnum(c) || c == '/' || c == '-' || c == '_' || c == '.' || c == '~') {
      encoded += static_cast<char>(c);
    } else {
      char hex[4];
      std::snprintf(hex, sizeof hex, "%%%02X", static_cast<unsigned>(c));
      encoded += hex;
    }
  }
  return encoded;
}

}  // namespace

std::string read_only_uri(const std::string& path) {
  if (path.empty() || path == ":memory:") return path;
  // immutable=1 tells SQLite the file cannot change: it takes no locks and opens no -wal or -shm
  // file, which a read-only directory or mount could not hold anyway. Only when nobody can write
  // the file (a writer's changes would be missed), and not when a non-empty -wal holds committed
  // transactions (an archive copied with its WAL): those are read through the WAL as usual.
  bool immutable = cannot_be_written(path);
  struct stat wal {};
  if (immutable && ::stat((path + "-wal").c_str(), &wal) == 0 && wal.st_size > 0) immutable = false;
  return "file://" + percent_encoded(std::filesystem::absolute(path).string()) + "?mode=ro" +
         (immutable ? "&immutable=1" : "");
}

Database::Database(const std::string& path, OpenMode mode, int busy_timeout_ms)
    : path_(path), busy_timeout_ms_(busy_timeout_ms) {
  const bool read_only = mode == OpenMode::kReadOnly;
  const int flags = read_only ? (SQLITE_OPEN_READONLY | SQLITE_OPEN_URI) : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  const std::string name = read_only ? read_only_uri(path) : path;
  if (sqlite3_open_v2(name.c_str(), &connection_, flags | SQLITE_OPEN_NOMUTEX, nullptr) != SQLITE_OK) {
    const std::string message = connection_ ? sqlite3_errmsg(connection_) : "out of memory";
    sqlite3_close(connection_);
    connection_ = nullptr;
    throw StorageError("cannot open database '" + path + "': " + message);
  }
  sqlite3_extended_result_codes(connection_, 1);
  sqlite3_busy_timeout(connection_, busy_timeout_ms_);
  try {
    // Reading the schema detects a file that is not a database before anything is written.
    execute("SELECT count(*) FROM sqlite_master");
    if (mode == OpenMode::kReadWrite) {
      set_wal_mode();
      execute("PRAGMA synchronous=NORMAL");
      execute("PRAGMA foreign_keys=ON");
      execute("PRAGMA journal_size_limit=67108864");
    }
  } catch (...) {
    sqlite3_close(connection_);
    connection_ = nullptr;
    throw;
  }
}

void Database::set_wal_mode() {
  // Switching a new file to WAL needs an exclusive lock, and when another connection is switching
  // at the same moment SQLite returns SQLITE_BUSY at once, without calling the busy handler (to
  // avoid a deadlock). Retry until the busy timeout, so workers may open a new file together.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(busy_timeout_ms_);
  for (;;) {
    const int code = sqlite3_exec(connection_, "PRAGMA journal_mode=WAL", nullptr, nullptr, nullptr);
    if (code == SQLITE_OK) return;
    if ((code & 0xff) != SQLITE_BUSY || std::chrono::steady_clock::now() >= deadline) {
      fail("'PRAGMA journal_mode=WAL'");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

Database::~Database() {
  if (connection_ != nullptr) sqlite3_close(connection_);
}

std::string Database::describe_last_error() const {
  std::string message = sqlite3_errmsg(connection_);
  switch (sqlite3_errcode(connection_) & 0xff) {
    case SQLITE_BUSY:
      message += " (another connection holds the lock; waited up to the busy timeout of " +
                 std::to_string(busy_timeout_ms_) + " ms)";
      break;
    case SQLITE_READONLY:
      message += " (the file, its directory or this connection is read-only)";
      break;
    default:
      break;
  }
  return message;
}

void Database::fail(std::string_view operation) const {
  throw StorageError("database '" + path_ + "': " + std::string(operation) + " failed: " + describe_last_error(),
                     sqlite3_extended_errcode(connection_));
}

void Database::execute(std::string_view sql) {
  char* message = nullptr;
  const std::string text(sql);
  if (const int code = sqlite3_exec(connection_, text.c_str(), nullptr, nullptr, &message); code != SQLITE_OK) {
    std::string reason = describe_last_error();
    if (message != nullptr && reason.rfind(message, 0) != 0) reason = message;
    sqlite3_free(message);
    throw StorageError("database '" + path_ + "': '" + text.substr(0, 60) + "' failed: " + reason, code);
  }
}

std::int64_t Database::user_version() {
  Statement statement(*this, "PRAGMA user_version");
  statement.step();
  return statement.column_int(0);
}

std::string Database::pragma_text(std::string_view pragma_name) {
  Statement statement(*this, "PRAGMA " + std::string(pragma_name));
  if (!statement.step()) return {};
  return statement.column_text(0);
}

std::int64_t Database::last_insert_rowid() const { return sqlite3_last_insert_rowid(connection_); }
std::int64_t Database::changes() const { return sqlite3_changes64(connection_); }

void Database::migrate(const std::vector<std::string>& migrations) {
  const auto known = static_cast<std::int64_t>(migrations.size());
  const auto check = [&](std::int64_t version) {
    if (version > known) {
      throw StorageError("database '" + path_ + "' has schema version " + std::to_string(version) +
                         ", newer than this program's " + std::to_string(known) + "; use a newer autogyro");
    }
  };
  std::int64_t version = user_version();
  check(version);
  while (version < known) {
    ImmediateTransaction transaction(*this);
    // Read again under the write lock: another connection may have migrated since (workers
    // opening a new file at the same time).
    version = user_version();
    check(version);
    if (version >= known) break;  // nothing to do; the transaction rolls back, having written nothing
    try {
      execute(migrations[static_cast<std::size_t>(version)]);
    } catch (const StorageError&) {
      throw StorageError("database '" + path_ + "': migration to schema version " + std::to_string(version + 1) +
                         " failed: " + sqlite3_errmsg(connection_));
    }
    execute("PRAGMA user_version=" + std::to_string(version + 1));
    transaction.commit();
    ++version;
  }
}

Statement::Statement(Database& database, std::string_view sql) : database_(&database) {
  if (sqlite3_prepare_v3(database.handle(), sql.data(), static_cast<int>(sql.size()),
                         SQLITE_PREPARE_PERSISTENT, &statement_, nullptr) != SQLITE_OK) {
    database.fail("preparing '" + std::string(sql.substr(0, 60)) + "'");
  }
}

Statement::~Statement() { sqlite3_finalize(statement_); }

Statement::Statement(Statement&& other) noexcept
    : database_(other.database_), statement_(std::exchange(other.statement_, nullptr)) {}

Statement& Statement::bind(int index, std::int64_t value) {
  if (sqlite3_bind_int64(statement_, index, value) != SQLITE_OK) database_->fail("bind");
  return *this;
}
Statement& Statement::bind(int index, double value) {
  if (sqlite3_bind_double(statement_, index, value) != SQLITE_OK) database_->fail("bind");
  return *this;
}
Statement& Statement::bind(int index, std::string_view text) {
  if (sqlite3_bind_text(statement_, index, text.data(), static_cast<int>(text.size()), SQLITE_TRANSIENT) != SQLITE_OK) {
    database_->fail("bind");
  }
  return *this;
}
Statement& Statement::bind_blob(int index, const void* data, std::size_t bytes) {
  // sqlite3_bind_blob64 with a null pointer binds NULL; an empty vector's data() may be null.
  const int code = bytes == 0 ? sqlite3_bind_zeroblob(statement_, index, 0)
                              : sqlite3_bind_blob64(statement_, index, data, bytes, SQLITE_TRANSIENT);
  if (code != SQLITE_OK) database_->fail("bind");
  return *this;
}
Statement& Statement::bind_null(int index) {
  if (sqlite3_bind_null(statement_, index) != SQLITE_OK) database_->fail("bind");
  return *this;
}

bool Statement::step() {
  const int code = sqlite3_step(statement_);
  if (code == SQLITE_ROW) return true;
  if (code == SQLITE_DONE) return false;
  const std::string sql = sqlite3_sql(statement_) ? sqlite3_sql(statement_) : "";
  // Built by append: GCC 12 at -O3 warns falsely (-Wrestrict, GCC bug 105329) on "lit" + string&&.
  std::string operation(1, '\'');
  operation.append(sql, 0, 60).push_back('\'');
  database_->fail(operation);
}

void Statement::run() {
  while (step()) {
  }
  reset();
}

void Statement::reset() {
  sqlite3_reset(statement_);
  sqlite3_clear_bindings(statement_);
}

std::int64_t Statement::column_int(int index) const { return sqlite3_column_int64(statement_, index); }
double Statement::column_double(int index) const { return sqlite3_column_double(statement_, index); }
std::string Statement::column_text(int index) const {
  // By length, not up to the first NUL: text with a NUL character (a name typed "a\u0000b") is
  // stored whole and must read back whole.
  const unsigned char* text = sqlite3_column_text(statement_, index);
  if (text == nullptr) return std::string();
  return std::string(reinterpret_cast<const char*>(text), static_cast<std::size_t>(sqlite3_column_bytes(statement_, index)));
}
std::vector<unsigned char> Statement::column_blob(int index) const {
  const auto* data = static_cast<const unsigned char*>(sqlite3_column_blob(statement_, index));
  const int bytes = sqlite3_column_bytes(statement_, index);
  return data ? std::vector<unsigned char>(data, data + bytes) : std::vector<unsigned char>();
}
bool Statement::column_is_null(int index) const { return sqlite3_column_type(statement_, index) == SQLITE_NULL; }

ImmediateTransaction::ImmediateTransaction(Database& database) : database_(database) {
  database_.execute("BEGIN IMMEDIATE");
}

ImmediateTransaction::~ImmediateTransaction() {
  if (open_) sqlite3_exec(database_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
}

void ImmediateTransaction::commit() {
  database_.execute("COMMIT");
  open_ = false;
}

std::string sqlite_version() { return sqlite3_libversion(); }

}  // namespace autogyro::storage
