// `autogyro serve --db FILE [--listen 127.0.0.1:8080] [--workers N] [--allow-submit --token-file F]`:
// the results file in a browser and over a JSON API (jobs/results_service.h; docs/service.md and
// docs/api.md). With --workers N a worker with N threads runs inside the server
// (batch/worker.h), so that one command gives a machine that accepts specs and works them.
//
// Runs until SIGINT or SIGTERM: the server stops taking requests, the worker stops claiming and
// stores the runs in flight, and the command exits 0.
//
// With --allow-submit a missing results file is created (the specs to come are stored in it);
// without, the file must exist.
//
// Exit codes: 0 stopped by a signal; 2 for bad options (a non-loopback address without a token, an
// unreadable token file, a missing database, an address that cannot be bound).
//
// Thread safety: run_serve() is called once per process (it blocks SIGINT and SIGTERM in its
// threads and waits for them).
#pragma once

#include <iosfwd>
#include <string>

namespace CLI {
class App;
}

namespace autogyro::jobs {

struct ServeArguments {
  std::string database_path = "autogyro.db";
  std::string listen = "127.0.0.1:8080";  // HOST:PORT (port 0: any free port, printed)
  int workers = 0;                        // threads of the worker inside the server (0: none)
  bool allow_submit = false;
  std::string token_file;                 // the bearer token, one line
};

void add_serve_options(CLI::App& command, ServeArguments& arguments);
int run_serve(const ServeArguments& arguments, std::ostream& out, std::ostream& err);

}  // namespace autogyro::jobs
