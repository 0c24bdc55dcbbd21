#include "jobs/output_files.h"

#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <vector>

namespace autogyro::jobs {
namespace {

namespace fs = std::filesystem;

const char* const kDatabaseSuffixes[] = {"", "-wal", "-shm", "-journal"};

bool same_file(const std::string& a, const std::string& b) {
  struct stat first {}, second {};
  return ::stat(a.c_str(), &first) == 0 && ::stat(b.c_str(), &second) == 0 && first.st_dev == second.st_dev &&
         first.st_ino == second.st_ino;
}

fs::path canonical_path(const std::string& path) {
  std::error_code error;
  fs::path result = fs::weakly_canonical(fs::absolute(path, error), error);
  return error ? fs::path(path).lexically_normal() : result;
}

[[noreturn]] void refuse(const std::string& option, const std::string& output_path, const std::string& database_file) {
  throw std::invalid_argument(fmt::format(
      "{} '{}' is the results database file '{}': refusing to overwrite it; write the output to another file",
      option, output_path, database_file));
}

}  // namespace

void refuse_database_output(const std::string& option, const std::string& output_path, const std::string& database_path) {
  if (database_path.empty() || database_path == ":memory:") return;
  const fs::path output = canonical_path(output_path);
  for (const char* suffix : kDatabaseSuffixes) {
    const std::string database_file = database_path + suffix;
    if (same_file(output_path, database_file)) refuse(option, output_path, database_file);
    if (output == canonical_path(database_file)) refuse(option, output_path, database_file);
  }
}

void refuse_database_report(const std::string& option, const std::string& out_html, const std::string& database_path) {
  refuse_database_output(option, out_html, database_path);
  if (database_path.empty() || database_path == ":memory:") return;
  const fs::path page = canonical_path(out_html);
  const std::string prefix = page.stem().string() + "-";
  for (const char* suffix : kDatabaseSuffixes) {
    const std::string database_file = database_path + suffix;
    const fs::path file = canonical_path(database_file);
    const std::string name = file.filename().string();
    if (file.parent_path() == page.parent_path() && name.size() > prefix.size() + 4 && name.rfind(prefix, 0) == 0 &&
        name.compare(name.size() - 4, 4, ".csv") == 0) {
      throw std::invalid_argument(fmt::format(
          "{} '{}': its tables are written beside it as {}<table>.csv, and the results database file '{}' has such a "
          "name: refusing to risk overwriting it; choose another page name",
          option, out_html, prefix, database_file));
    }
  }
}

void write_output_file(const std::string& option, const std::string& path, const std::function<void(std::ostream&)>& write) {
  const auto cannot = [&](const std::string& why) {
    return std::invalid_argument(fmt::format("{}: cannot write '{}': {}", option, path, why));
  };
  struct stat info {};
  const bool exists = ::stat(path.c_str(), &info) == 0;  // follows symbolic links
  if (exists && S_ISDIR(info.st_mode)) throw cannot("it is a directory");
  if (exists && !S_ISREG(info.st_mode)) {
    // A FIFO, a device, a socket: write through it; renaming over it would replace it.
    std::ofstream out(path, std::ios::binary | std::ios::out);
    if (!out) throw cannot(std::strerror(errno));
    write(out);
    out.flush();
    if (!out) throw cannot("write failed");
    return;
  }
  // A regular file or none. A symbolic link (even a dangling one) is resolved, so the rename
  // replaces its target and the link stays.
  fs::path target(path);
  std::error_code error;
  for (int hops = 0; fs::is_symlink(fs::symlink_status(target, error)) && hops < 40; ++hops) {
    const fs::path link = fs::read_symlink(target, error);
    if (error) throw cannot(error.message());
    target = link.is_absolute() ? link : target.parent_path() / link;
  }
  const fs::path temporary = target.string() + fmt::format(".tmp{}", static_cast<long>(getpid()));
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw cannot(std::strerror(errno));
    try {
      write(out);
    } catch (...) {
      out.close();
      fs::remove(temporary, error);
      throw;
    }
    out.flush();
    if (!out) {
      out.close();
      fs::remove(temporary, error);
      throw cannot("write failed (disk full?)");
    }
  }
  if (exists) {  // keep the target's permission bits
    fs::permissions(temporary, static_cast<fs::perms>(info.st_mode & 07777), error);
  }
  fs::rename(temporary, target, error);
  if (error) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw cannot(error.message());
  }
}

}  // namespace autogyro::jobs
