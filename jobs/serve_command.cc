#include "jobs/serve_command.h"

#include <fmt/format.h>
#include <pthread.h>
#include <signal.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "batch/batch_executor.h"
#include "batch/worker.h"
#include "jobs/build_info.h"
#include "jobs/cli_checks.h"
#include "jobs/job_spec.h"
#include "jobs/results_service.h"
#include "storage/results_store.h"

namespace autogyro::jobs {
namespace {

// HOST:PORT, [V6]:PORT, or PORT alone (loopback). @throws std::invalid_argument naming --listen.
std::pair<std::string, int> parse_listen(const std::string& text) {
  const auto refuse = [&](const std::string& why) {
    return std::invalid_argument(fmt::format("--listen '{}': {}; expected HOST:PORT, e.g. 127.0.0.1:8080 (port 0: any free port)",
                                             text.substr(0, 80), why));
  };
  std::string host = "127.0.0.1", port = text;
  if (const std::size_t colon = text.rfind(':'); colon != std::string::npos) {
    host = text.substr(0, colon);
    port = text.substr(colon + 1);
    if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  }
  if (host.empty()) throw refuse("no host");
  const std::string problem = whole_number_problem(port, "a port", 0, 65535);
  if (!problem.empty()) throw refuse(problem);
  return {host, std::stoi(port)};
}

std::string read_token(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(fmt::format("--token-file '{}': cannot read it", path));
  std::string token;
  std::getline(in, token);
  while (!token.empty() && (token.back() == '\r' || token.back() == ' ' || token.back() == '\t')) token.pop_back();
  if (token.size() < 16) {
    throw std::invalid_argument(fmt::format("--token-file '{}': the token (its first line) has {} characters: expected at least 16",
                                            path, token.size()));
  }
  for (const unsigned char c : token) {
    if (c < 0x21 || c > 0x7e) throw std::invalid_argument(fmt::format("--token-file '{}': the token must be printable ASCII without spaces", path));
  }
  return token;
}

}  // namespace

void add_serve_options(CLI::App& command, ServeArguments& arguments) {
  command.add_option("--db", arguments.database_path, "Results database (SQLite) to serve")->capture_default_str();
  command.add_option("--listen", arguments.listen, "HOST:PORT to listen on (loopback unless a token is given; port 0: any free port)")
      ->capture_default_str();
  command.add_option("--workers", arguments.workers, "Threads of a worker run inside the server (0: none)")->check(thread_count_check());
  command.add_flag("--allow-submit", arguments.allow_submit, "Accept POST /api/jobs (a TOML spec), cancel and resume, with the token");
  command.add_option("--token-file", arguments.token_file, "File whose first line is the bearer token (>= 16 printable characters)");
}

int run_serve(const ServeArguments& arguments, std::ostream& out, std::ostream& err) {
  ServiceOptions options;
  options.database_path = arguments.database_path;
  std::tie(options.host, options.port) = parse_listen(arguments.listen);
  options.allow_submit = arguments.allow_submit;
  if (!arguments.token_file.empty()) options.token = read_token(arguments.token_file);

  // SIGINT and SIGTERM are waited for by this thread alone: block them before any thread starts.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  if (options.allow_submit && !std::filesystem::exists(options.database_path)) {
    storage::ResultsStore create(options.database_path);  // a new results file for the specs to come
  }
  ResultsService service(options);
  int port = 0;
  try {
    port = service.bind();
  } catch (const std::runtime_error& error) {
    throw std::invalid_argument(std::string("--listen: ") + error.what());
  }
  const std::string shown_host = options.host.find(':') != std::string::npos ? "[" + options.host + "]" : options.host;
  out << fmt::format("serving {} at http://{}:{}/ (API: /api/jobs; Ctrl-C stops){}{}\n", arguments.database_path, shown_host, port,
                     options.allow_submit ? "; accepting specs (POST /api/jobs)" : "",
                     arguments.workers > 0 ? fmt::format("; a worker with {} threads", arguments.workers) : "")
      << std::flush;

  std::atomic<bool> stop_worker{false};
  std::thread server_thread([&] { service.run(); });
  std::optional<std::thread> worker_thread;
  if (arguments.workers > 0) {
    worker_thread.emplace([&] {
      try {
        batch::WorkerOptions worker;
        worker.database_path = arguments.database_path;
        worker.threads = batch::resolve_thread_count(arguments.workers);
        worker.once = false;
        worker.handle_signals = false;
        worker.stop = &stop_worker;
        worker.model_revision = build_git_commit();
        worker.progress_label = "serve worker";
        batch::run_worker(worker, job_spec_preparer(), out, err);
      } catch (const std::exception& error) {
        err << "autogyro serve: the worker stopped: " << error.what() << "\n";
      }
    });
  }
  int received = 0;
  sigwait(&signals, &received);
  err << fmt::format("autogyro serve: {} received: stopping (runs in flight are finished and stored)\n",
                     received == SIGINT ? "SIGINT" : "SIGTERM");
  service.stop();
  server_thread.join();
  stop_worker = true;
  if (worker_thread) worker_thread->join();
  pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);
  return 0;
}

}  // namespace autogyro::jobs
