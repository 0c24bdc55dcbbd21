// The HTTP service of `autogyro serve` (cpp-httplib): a live dashboard, pages built on demand from
// the results file, and a JSON API over it (docs/api.md lists every endpoint; docs/service.md the
// security model).
//
//   /                      the dashboard (reports/dashboard_page.h), polling /api/dashboard
//   /jobs/ID               the job's page (what `autogyro report` writes), cached until the job changes
//   /jobs/ID/runs/K        one flight's page (report --run K)
//   /compare?a=ID&b=ID     the comparison page of `autogyro compare`
//   /campaigns/ID          a campaign's live page; /campaigns/ID/report its full page
//   /regression            the verdict of every stored regression run, newest first
//   /api/...               JSON: dashboard, jobs, runs (paged, or finished after a cursor), one
//                          run, its series by channel, campaign evaluations, regressions, the
//                          registry of outputs; POST jobs (a TOML spec), cancel, resume
//
// Safety: it binds loopback unless given a token (the constructor refuses any other address
// without one; with one, every request must carry it). Writes need allow_submit and the token
// ("Authorization: Bearer TOKEN"). Every GET reads through SQLite read-only connections; requests
// are bounded (body size, read and write time, no keep-alive, a fixed pool of threads); lists
// are paged (no endpoint returns unbounded rows, no page preloads series); every text from the
// database is JSON-encoded or HTML-escaped; no request names a path on the server's disk (the
// results file is fixed at start, tables are served by generated names from a private cache).
//
// Errors: the constructor and bind() throw std::invalid_argument (options) and std::runtime_error
// (the address cannot be bound). Request errors are JSON {"error": "..."} with 400, 401, 403,
// 404, 405, 409 or 500; no exception leaves a handler.
//
// Thread safety: handlers run on the server's pool; each request opens its own read-only
// connection; page builds are serialised per page. stop() may be called from any thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace autogyro::jobs {

struct ServiceOptions {
  std::string database_path;
  std::string host = "127.0.0.1";
  int port = 8080;                            // 0: any free port (tests)
  bool allow_submit = false;                  // POST /api/jobs, cancel, resume
  std::string token;                          // "": none (then loopback only, no writes)
  int request_threads = 8;                    // the server's pool
  int plot_threads = 2;                       // gnuplot processes per page build
  std::size_t max_body_bytes = 1 << 20;       // a submitted spec
  int request_timeout_s = 10;                 // read and write timeout per request
};

// Whether `host` is a loopback address (127.0.0.0/8, ::1, localhost).
bool is_loopback_host(const std::string& host);

class ResultsService {
 public:
  // @throws std::invalid_argument for a non-loopback host without a token, allow_submit without a
  //   token, or a database file that does not exist.
  explicit ResultsService(ServiceOptions options);
  ~ResultsService();
  ResultsService(const ResultsService&) = delete;
  ResultsService& operator=(const ResultsService&) = delete;

  // Binds the address; returns the port (the chosen one for port 0). @throws std::runtime_error.
  int bind();
  // Serves until stop(); call after bind().
  void run();
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace autogyro::jobs
