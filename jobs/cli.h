// The `autogyro` command line: parses arguments and dispatches to the subcommands.
//
// Exit codes: 0 success; 1 the work ran and failed (a failed check, a failed run);
// 2 the command line or an input was wrong, or the subcommand is not built yet.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace autogyro::jobs {

// Runs the CLI on `arguments` (without the program name), writing to `out` and `err`.
// Never throws: every error becomes a message on `err` and an exit code.
int run_cli(const std::vector<std::string>& arguments, std::ostream& out, std::ostream& err);

}  // namespace autogyro::jobs
