// The output rule: every file the program writes (report pages and their CSV tables, exports,
// series, timeseries.csv, metrics.json, equilibrium tables, baseline files) goes through this
// module, so that no command destroys a file by a mistyped option and no failure or kill leaves a
// truncated file where a whole one was.
//
// 1. Plan, then check, before any work. A command names every file it reads (scenario, spec,
//    suite, baseline), its results database and every file it will write in an OutputPlan, and
//    calls check() before its first flight or write. check() refuses an output that
//      - is a directory, lies under a path that is not a directory, or (unless planned with
//        Folder::kCreate) in a folder that does not exist;
//      - is one of the command's inputs;
//      - is its database or the database's -wal, -shm or -journal file;
//      - is another output of the same command;
//    and a database that is one of the inputs. Files are compared by identity (device and inode,
//    following symbolic links: a hard link, a symbolic link or another spelling is caught) when
//    they exist and by canonical path (symbolic links resolved) when they do not. A page's
//    companion tables, <folder>/<stem>-<table>.csv, are planned with it as a pattern: any input,
//    database file or other output named by the pattern, and any existing file matching it that is
//    a directory or one of those files under another name, refuses the page.
// 2. Write together. OutputFiles stages each file into a temporary file in its target's folder
//    (created if missing) and commit() renames them all into place; until then, and whenever
//    staging fails (a full disk, an exception), every target keeps its previous content. Regular
//    files are replaced (a symbolic link to one is kept and its target replaced, with the target's
//    permission bits); a FIFO, a device or a socket is written through directly, never replaced; a
//    directory is refused.
//
// Errors: OutputRefused (an std::invalid_argument) naming the option, the path and the conflict.
//
// Thread safety: an OutputPlan or OutputFiles is used by one thread; different objects may be used
// concurrently on different files.
#pragma once

#include <functional>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace autogyro::storage {

class OutputRefused : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class OutputPlan {
 public:
  // A file the command reads; `what` names it in messages, e.g. "the scenario file".
  void input(std::string what, std::string path);
  // The results database the command reads or writes, named by its option (e.g. "--db"); ""
  // and ":memory:" are no file.
  void database(std::string option, std::string path);
  // How an output's folder is treated: refused when it does not exist (a mistyped folder), or
  // created when the files are written (options documented to create it, e.g. simulate --report).
  enum class Folder { kMustExist, kCreate };
  // A file the command writes, named by its option (e.g. "--csv").
  void file(std::string option, std::string path, Folder folder = Folder::kMustExist);
  // A report page and its companion tables <folder>/<stem>-<table>.csv.
  void page(std::string option, std::string path, Folder folder = Folder::kMustExist);
  // A folder the command creates if missing and writes `names` into (e.g. simulate --out).
  void folder(std::string option, std::string path, const std::vector<std::string>& names);

  // @throws OutputRefused for the first conflict found (see the top of this file).
  void check() const;

 private:
  struct Entry {
    std::string option;  // or, for an input, what it is
    std::string path;
    Folder folder = Folder::kMustExist;
  };
  std::vector<Entry> inputs_, databases_, files_, pages_, folders_;
};

// The companion table of a page: <folder>/<stem>-<table>.csv beside `page_path`.
std::string page_table_path(const std::string& page_path, const std::string& table);

// Files written together (see the top of this file). Destroyed before commit(), it removes every
// temporary file it staged and leaves every target as it was.
class OutputFiles {
 public:
  OutputFiles() = default;
  ~OutputFiles();
  OutputFiles(const OutputFiles&) = delete;
  OutputFiles& operator=(const OutputFiles&) = delete;

  // Stages the content `write` produces for `path`; `option` names it in messages.
  // @throws OutputRefused when it cannot be written; exceptions of `write` propagate (after the
  //   staged file is removed).
  void add(const std::string& option, const std::string& path, const std::function<void(std::ostream&)>& write);
  void add_text(const std::string& option, const std::string& path, std::string_view text);
  // Renames every staged file into place, in the order added. @throws OutputRefused.
  void commit();

 private:
  struct Staged {
    std::string option, target, temporary;
  };
  std::vector<Staged> staged_;
};

// One file by the output rule: OutputFiles with one file, committed.
void write_output_file(const std::string& option, const std::string& path, const std::function<void(std::ostream&)>& write);

}  // namespace autogyro::storage
