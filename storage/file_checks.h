// Checks on a results file before SQLite may open it for writing (internal to storage/): a
// read-only file or directory is refused (explicitly: access(2) lets root write whatever the
// mode), and an existing file's header must be an SQLite file with our application id (or none)
// and a schema version this program knows, so that a foreign database is never switched to WAL.
//
// Thread safety: plain functions over the file system.
#pragma once

#include <string>

namespace autogyro::storage::detail {

// ":memory:" or "" (an in-memory database).
bool is_memory_path(const std::string& path);
// @throws StorageError naming the path and the mode.
void check_writable(const std::string& path);
// Checks the 100-byte header of an existing file; true when it is ambiguous (an SQLite file with
// neither our tag nor a version: new only if it has no tables). @throws StorageError.
bool check_header(const std::string& path);
// For the ambiguous header: asks SQLite (read-only, it sees the WAL). @throws StorageError.
void check_no_foreign_schema(const std::string& path, int busy_timeout_ms);

}  // namespace autogyro::storage::detail
