// Output files of the commands (export --csv, report --out, regress --out): never the results
// database, and written through symbolic links and special files.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>

namespace autogyro::jobs {

// @throws std::invalid_argument naming `option` when `output_path` is the database at
// `database_path` or one of its -wal, -shm or -journal files: by file identity (device and inode,
// so a hard link, a symbolic link or another spelling of the path is caught) for files that
// exist, by canonical path for those that do not (yet).
void refuse_database_output(const std::string& option, const std::string& output_path, const std::string& database_path);

// As refuse_database_output() for a report page and the tables written beside it as
// <stem>-<table>.csv: refuses `out_html` and any database file named like such a table.
void refuse_database_report(const std::string& option, const std::string& out_html, const std::string& database_path);

// Writes a file through `write`:
//   - absent or a regular file (also behind a symbolic link, which is kept and written through):
//     into a temporary file in the target's directory, renamed over the target when complete, so
//     a failed write leaves the old file (or none);
//   - an existing special file (FIFO, character device such as /dev/stdout): opened and written
//     directly, never replaced;
//   - a directory: refused.
// @throws std::invalid_argument naming `option` and the path when it cannot be written.
void write_output_file(const std::string& option, const std::string& path, const std::function<void(std::ostream&)>& write);

}  // namespace autogyro::jobs
