#include "storage/file_checks.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "storage/database.h"
#include "storage/results_store.h"

namespace autogyro::storage::detail {

namespace {

std::string octal_mode(mode_t mode) {
  char text[8];
  std::snprintf(text, sizeof text, "%04o", static_cast<unsigned>(mode & 07777));
  return text;
}

}  // namespace

bool is_memory_path(const std::string& path) { return path.empty() || path == ":memory:"; }

// Refuses a file or directory the user made read-only. Permission bits are checked explicitly
// because access(2) grants root write access whatever the mode; for other users access(2) also
// covers ownership and read-only mounts.
void check_writable(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path file = fs::absolute(path);
  struct stat info {};
  if (::stat(file.c_str(), &info) == 0) {
    if (!S_ISREG(info.st_mode)) throw StorageError("database '" + path + "' is not a regular file");
    if ((info.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)) == 0 || ::access(file.c_str(), W_OK) != 0) {
      throw StorageError("database '" + path + "' is read-only (mode " + octal_mode(info.st_mode) +
                         "); cannot open it for writing. Open it with ResultsReader, or make it writable");
    }
  }
  const fs::path directory = file.parent_path();
  if (::stat(directory.c_str(), &info) != 0) {
    throw StorageError("database '" + path + "': directory '" + directory.string() +
                       "' does not exist: " + std::strerror(errno));
  }
  if ((info.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)) == 0 || ::access(directory.c_str(), W_OK) != 0) {
    throw StorageError("database '" + path + "': directory '" + directory.string() + "' is read-only (mode " +
                       octal_mode(info.st_mode) + "); SQLite must create the -wal and -shm files there");
  }
}

namespace {

std::uint32_t big_endian_u32(const unsigned char* bytes) {
  return (std::uint32_t{bytes[0]} << 24) | (std::uint32_t{bytes[1]} << 16) | (std::uint32_t{bytes[2]} << 8) |
         std::uint32_t{bytes[3]};
}

}  // namespace

// Checks an existing file's 100-byte SQLite header (format magic, user_version at offset 60,
// application_id at 68) before any SQLite connection can modify it (opening read-write would
// switch a foreign database to WAL). An empty or absent file is a new store. Returns true if the
// header is ambiguous (an SQLite file without our tag and version 0: new only if it has no tables).
bool check_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;  // absent: SQLite creates it
  unsigned char header[100] = {};
  in.read(reinterpret_cast<char*>(header), sizeof header);
  const auto bytes = in.gcount();
  if (bytes == 0) return false;  // empty file: SQLite treats it as a new database
  if (bytes < static_cast<std::streamsize>(sizeof header) || std::memcmp(header, "SQLite format 3", 16) != 0) {
    throw StorageError("database '" + path + "': file is not a database (no SQLite header); left unchanged");
  }
  const auto version = static_cast<std::int32_t>(big_endian_u32(header + 60));
  const auto application_id = static_cast<std::int32_t>(big_endian_u32(header + 68));
  if (application_id != kApplicationId && application_id != 0) {
    char text[64];
    std::snprintf(text, sizeof text, "application_id 0x%08x, expected 0x%08x",
                  static_cast<unsigned>(application_id), static_cast<unsigned>(kApplicationId));
    throw StorageError("database '" + path + "' is not an autogyro results file (" + text + "); left unchanged");
  }
  if (version > kSchemaVersion) {
    throw StorageError("database '" + path + "' has schema version " + std::to_string(version) +
                       ", newer than this program's " + std::to_string(kSchemaVersion) +
                       "; use a newer autogyro (file left unchanged)");
  }
  return application_id == 0;
}

// For the ambiguous header. The header on disk may be stale: another live connection may have
// created the schema, tag included, in the WAL without checkpointing it yet. So ask SQLite (read
// only, it sees the WAL): our tag, or no tag and no schema at all (a new file), is fine.
void check_no_foreign_schema(const std::string& path, int busy_timeout_ms) {
  Database probe(path, OpenMode::kReadOnly, busy_timeout_ms);
  const auto application_id = std::stoll(probe.pragma_text("application_id"));
  if (application_id == kApplicationId) return;  // the version is checked again by migrate()
  Statement count(probe, "SELECT count(*) FROM sqlite_schema");
  count.step();
  if (application_id != 0 || count.column_int(0) != 0) {
    throw StorageError("database '" + path + "' is an SQLite database but not an autogyro results file " +
                       "(application_id " + std::to_string(application_id) + ", " +
                       std::to_string(count.column_int(0)) + " schema objects); left unchanged");
  }
}

}  // namespace autogyro::storage::detail
