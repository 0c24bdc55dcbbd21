#include "storage/output_files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <utility>

namespace autogyro::storage {
namespace {

namespace fs = std::filesystem;

const char* const kDatabaseSuffixes[] = {"", "-wal", "-shm", "-journal"};

bool is_memory_database(const std::string& path) { return path.empty() || path == ":memory:"; }

std::string in_quotes(const std::string& text) { return "'" + text + "'"; }

// The path a write to `path` lands on: symbolic links followed (a dangling one to its target).
fs::path resolve_links(const fs::path& path) {
  fs::path target = path;
  std::error_code error;
  for (int hops = 0; hops < 40 && fs::is_symlink(fs::symlink_status(target, error)); ++hops) {
    const fs::path link = fs::read_symlink(target, error);
    if (error) break;
    target = link.is_absolute() ? link : target.parent_path() / link;
  }
  return target;
}

// Absolute, symbolic links resolved (those of the file itself, then of its folders), "." and ".."
// removed; for a path that does not exist, as far as it exists.
fs::path canonical_path(const std::string& path) {
  std::error_code error;
  const fs::path absolute = fs::absolute(resolve_links(path), error);
  if (error) return fs::path(path).lexically_normal();
  const fs::path result = fs::weakly_canonical(absolute, error);
  return error ? absolute.lexically_normal() : result;
}

struct Identity {
  dev_t device;
  ino_t inode;
  bool operator==(const Identity&) const = default;
};

std::optional<Identity> identity(const std::string& path) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) return std::nullopt;
  return Identity{info.st_dev, info.st_ino};
}

// One file of the plan, resolved once.
struct Resolved {
  std::string option;  // or what an input is
  std::string path;    // as given
  fs::path canonical;
  std::optional<Identity> id;
  bool may_create_folder = false;
};

Resolved resolve(const std::string& option, const std::string& path, bool may_create_folder = false) {
  return Resolved{option, path, canonical_path(path), identity(path), may_create_folder};
}

bool same_file(const Resolved& a, const Resolved& b) {
  if (a.id && b.id) return *a.id == *b.id;
  return a.canonical == b.canonical;
}

// Whether `name` is a companion table name of a page with this stem: <stem>-<table>.csv.
bool is_table_name(const std::string& name, const std::string& stem) {
  const std::string prefix = stem + "-";
  return name.size() > prefix.size() + 4 && name.compare(0, prefix.size(), prefix) == 0 &&
         name.compare(name.size() - 4, 4, ".csv") == 0;
}

[[noreturn]] void refuse(const std::string& message) { throw OutputRefused(message); }

// An output that is a directory, or whose nearest existing folder is not a directory.
void refuse_unwritable(const Resolved& output) {
  struct stat info {};
  if (::stat(output.path.c_str(), &info) == 0 && S_ISDIR(info.st_mode)) {
    refuse(output.option + " " + in_quotes(output.path) + " is a directory: expected the path of a file to write");
  }
  std::error_code error;
  const fs::path parent = output.canonical.parent_path();
  for (fs::path folder = parent; !folder.empty(); folder = folder.parent_path()) {
    const fs::file_status status = fs::status(folder, error);
    if (fs::exists(status)) {
      if (!fs::is_directory(status)) {
        refuse(output.option + " " + in_quotes(output.path) + ": cannot write it: " + in_quotes(folder.string()) +
               " is not a directory");
      }
      if (folder != parent && !output.may_create_folder) {
        refuse(output.option + " " + in_quotes(output.path) + ": cannot write it: its folder " + in_quotes(parent.string()) +
               " does not exist");
      }
      break;
    }
    if (folder == folder.root_path()) break;
  }
}

// Every existing file named like a companion table of a page in `folder` with this stem.
std::vector<Resolved> existing_tables(const fs::path& folder, const std::string& stem) {
  std::vector<Resolved> found;
  std::error_code error;
  fs::directory_iterator entries(folder, error);
  if (error) return found;
  for (const fs::directory_entry& entry : entries) {
    const std::string name = entry.path().filename().string();
    if (is_table_name(name, stem)) found.push_back(resolve("", entry.path().string()));
  }
  return found;
}

std::atomic<unsigned long> temporary_counter{0};

// A new empty file beside `target` (created with mode 0666 less the umask), its path.
std::optional<fs::path> create_temporary(const fs::path& target, std::string& why) {
  const fs::path folder = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  for (int attempt = 0; attempt < 100; ++attempt) {
    const unsigned long serial = temporary_counter.fetch_add(1);
    std::string name = ".";  // appended piecewise: GCC 12 warns (-Wrestrict) on the chained operator+
    name += target.filename().string();
    name += ".tmp-";
    name += std::to_string(::getpid());
    name += '-';
    name += std::to_string(serial);
    const fs::path candidate = folder / name;
    const int descriptor = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (descriptor >= 0) {
      ::close(descriptor);
      return candidate;
    }
    if (errno != EEXIST) {
      why = std::strerror(errno);
      return std::nullopt;
    }
  }
  why = "no free temporary file name";
  return std::nullopt;
}

}  // namespace

void OutputPlan::input(std::string what, std::string path) { inputs_.push_back({std::move(what), std::move(path)}); }
void OutputPlan::database(std::string option, std::string path) {
  if (!is_memory_database(path)) databases_.push_back({std::move(option), std::move(path)});
}
void OutputPlan::file(std::string option, std::string path, Folder folder) {
  files_.push_back({std::move(option), std::move(path), folder});
}
void OutputPlan::page(std::string option, std::string path, Folder folder) {
  pages_.push_back({std::move(option), std::move(path), folder});
}
void OutputPlan::folder(std::string option, std::string path, const std::vector<std::string>& names) {
  for (const std::string& name : names) files_.push_back({option, (fs::path(path) / name).string(), Folder::kCreate});
  folders_.push_back({std::move(option), std::move(path)});
}

void OutputPlan::check() const {
  std::vector<Resolved> inputs, database_files, outputs;
  for (const Entry& input : inputs_) inputs.push_back(resolve(input.option, input.path));
  for (const Entry& database : databases_) {
    for (const char* suffix : kDatabaseSuffixes) database_files.push_back(resolve(database.option, database.path + suffix));
  }
  for (const Entry& folder : folders_) {
    struct stat info {};
    if (::stat(folder.path.c_str(), &info) == 0 && !S_ISDIR(info.st_mode)) {
      refuse(folder.option + " " + in_quotes(folder.path) + " is a file, not a folder: expected a folder to create or write into");
    }
  }
  // The database must not be a file this command reads as something else.
  for (const Entry& database : databases_) {
    const Resolved file = resolve(database.option, database.path);
    for (const Resolved& input : inputs) {
      if (same_file(file, input)) {
        refuse(database.option + " " + in_quotes(database.path) + " is " + input.option + " " + in_quotes(input.path) +
               " that this command reads: refusing to use it as the results database; give another --db file");
      }
    }
  }
  for (const std::vector<Entry>* entries : {&files_, &pages_}) {
    for (const Entry& entry : *entries) outputs.push_back(resolve(entry.option, entry.path, entry.folder == Folder::kCreate));
  }

  for (std::size_t k = 0; k < outputs.size(); ++k) {
    const Resolved& output = outputs[k];
    for (const Resolved& input : inputs) {
      if (same_file(output, input)) {
        refuse(output.option + " " + in_quotes(output.path) + " is " + input.option + " " + in_quotes(input.path) +
               " that this command reads: refusing to overwrite it; write the output to another file");
      }
    }
    for (const Resolved& database_file : database_files) {
      if (same_file(output, database_file)) {
        refuse(output.option + " " + in_quotes(output.path) + " is the results database file " + in_quotes(database_file.path) +
               ": refusing to overwrite it; write the output to another file");
      }
    }
    for (std::size_t j = 0; j < k; ++j) {
      if (same_file(output, outputs[j])) {
        refuse(output.option + " " + in_quotes(output.path) + " is also the output of " + outputs[j].option + " " +
               in_quotes(outputs[j].path) + ": one command writes each file once; give each output its own file");
      }
    }
  }

  for (const Resolved& output : outputs) refuse_unwritable(output);

  // Pages: their companion tables <folder>/<stem>-<table>.csv.
  for (std::size_t p = 0; p < pages_.size(); ++p) {
    const Entry& page = pages_[p];
    const fs::path given(page.path);
    const fs::path folder = canonical_path(given.parent_path().empty() ? "." : given.parent_path().string());
    const std::string stem = given.stem().string();
    const Resolved page_file = resolve(page.option, page.path);
    const std::string pattern = (folder / (stem + "-<table>.csv")).string();
    auto refuse_table = [&](const std::string& conflict) {
      refuse(page.option + " " + in_quotes(page.path) + ": its tables are written beside it as " + pattern + ", and " + conflict +
             ": refusing to risk overwriting it; choose another page name or folder");
    };
    std::vector<const Resolved*> others;
    for (const Resolved& input : inputs) others.push_back(&input);
    for (const Resolved& database_file : database_files) others.push_back(&database_file);
    for (const Resolved& output : outputs) {
      if (!same_file(output, page_file)) others.push_back(&output);
    }
    for (const Resolved* other : others) {
      if (other->canonical.parent_path() == folder && is_table_name(other->canonical.filename().string(), stem)) {
        refuse_table((other->option.empty() ? std::string("the file") : other->option) + " " + in_quotes(other->path) +
                     " has such a name");
      }
    }
    for (const Resolved& table : existing_tables(folder, stem)) {
      struct stat info {};
      if (::stat(table.path.c_str(), &info) == 0 && S_ISDIR(info.st_mode)) refuse_table(in_quotes(table.path) + " is a directory");
      for (const Resolved* other : others) {
        if (table.id && other->id && *table.id == *other->id) {
          refuse_table(in_quotes(table.path) + " is " + other->option + " " + in_quotes(other->path) + " under another name");
        }
      }
    }
    for (std::size_t q = 0; q < p; ++q) {
      const fs::path other(pages_[q].path);
      const fs::path other_folder = canonical_path(other.parent_path().empty() ? "." : other.parent_path().string());
      if (other_folder == folder && other.stem().string() == stem) {
        refuse_table(pages_[q].option + " " + in_quotes(pages_[q].path) + " writes its tables under the same names");
      }
    }
  }
}

std::string page_table_path(const std::string& page_path, const std::string& table) {
  const fs::path path(page_path);
  return (path.parent_path() / path.stem()).string() + "-" + table + ".csv";
}

OutputFiles::~OutputFiles() {
  std::error_code ignored;
  for (const Staged& file : staged_) {
    if (!file.temporary.empty()) fs::remove(file.temporary, ignored);
  }
}

void OutputFiles::add(const std::string& option, const std::string& path, const std::function<void(std::ostream&)>& write) {
  const auto cannot = [&](const std::string& why) {
    return OutputRefused(option + ": cannot write " + in_quotes(path) + ": " + why);
  };
  struct stat info {};
  const bool exists = ::stat(path.c_str(), &info) == 0;  // follows symbolic links
  if (exists && S_ISDIR(info.st_mode)) throw cannot("it is a directory");
  if (exists && !S_ISREG(info.st_mode)) {
    // A FIFO, a device, a socket: written through; renaming over it would replace it.
    std::ofstream out(path, std::ios::binary | std::ios::out);
    if (!out) throw cannot(std::strerror(errno));
    write(out);
    out.flush();
    if (!out) throw cannot("write failed");
    return;
  }
  // A regular file or none; a symbolic link (even a dangling one) is resolved, so the rename
  // replaces its target and the link stays.
  const fs::path target = resolve_links(path);
  std::error_code error;
  if (!target.parent_path().empty() && !fs::is_directory(target.parent_path(), error)) {
    fs::create_directories(target.parent_path(), error);
    if (error) throw cannot("cannot create its folder: " + error.message());
  }
  std::string why;
  const std::optional<fs::path> temporary = create_temporary(target, why);
  if (!temporary) throw cannot(why);
  // Removes the temporary file unless it was staged (a failed write leaves nothing behind).
  struct Discard {
    const fs::path& path;
    bool keep = false;
    ~Discard() {
      std::error_code ignored;
      if (!keep) fs::remove(path, ignored);
    }
  } discard{*temporary};
  {
    std::ofstream out(*temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw cannot(std::strerror(errno));
    write(out);
    out.flush();
    out.close();
    if (!out) throw cannot("write failed (disk full?)");
  }
  if (exists) fs::permissions(*temporary, static_cast<fs::perms>(info.st_mode & 07777), error);  // keep the target's bits
  staged_.push_back({option, target.string(), temporary->string()});
  discard.keep = true;
}

void OutputFiles::add_text(const std::string& option, const std::string& path, std::string_view text) {
  add(option, path, [&](std::ostream& out) { out.write(text.data(), static_cast<std::streamsize>(text.size())); });
}

void OutputFiles::commit() {
  for (Staged& file : staged_) {
    std::error_code error;
    fs::rename(file.temporary, file.target, error);
    if (error) {
      throw OutputRefused(file.option + ": cannot write " + in_quotes(file.target) + ": " + error.message());
    }
    file.temporary.clear();
  }
  staged_.clear();
}

void write_output_file(const std::string& option, const std::string& path, const std::function<void(std::ostream&)>& write) {
  OutputFiles files;
  files.add(option, path, write);
  files.commit();
}

}  // namespace autogyro::storage
