// Progress of long work on stderr: a bar with rate and ETA on a terminal, plain lines when stderr
// is not a terminal or the environment says CI (CI=true or CI=1: CI logs).
//
// Every reporter starts with a 0 % line, which names the set-up when there is one ("computing
// reference equilibria ..."). Set-up is the time before the first update() (the first run or
// step completed): the rate and the ETA count only the work after it, so a long set-up does not
// inflate the ETA. Plain lines: the 0 % line, the first update (with the set-up's time), then one
// line per 10 %, and the final line.
//
// set_progress_quiet(true) (the global --quiet) silences every reporter created afterwards; what
// the commands print besides progress (results, errors) is not affected.
//
// Thread safety: update() and finish() may be called from several threads (they lock); the
// reporter itself is owned by the thread that created it. set_progress_quiet() is atomic.
#pragma once

#include <functional>
#include <mutex>
#include <optional>
#include <ostream>
#include <string>

namespace autogyro::batch {

struct ProgressOptions {
  // Said on the 0 % line and until the first update(); "" for none.
  std::string setup;
  // Seconds on a monotone clock; default the steady clock (tests inject their own).
  std::function<double()> clock;
  // A bar redrawn in place (true) or plain lines (false); default: the stream is std::cerr,
  // stderr is a terminal and CI is not "true" or "1".
  std::optional<bool> terminal;
};

class ProgressReporter {
 public:
  // `total` units of work named `unit` ("s simulated", "runs"). Writes the 0 % line.
  ProgressReporter(std::ostream& stream, std::string label, double total, std::string unit, ProgressOptions options = {});
  // Done so far; `detail` is appended (e.g. "3 failed"). The first call ends the set-up.
  void update(double done, const std::string& detail = "");
  // Final line.
  void finish(const std::string& detail = "");

 private:
  double now() const;
  void draw(double done, const std::string& detail, bool force);  // mutex_ held

  std::ostream& stream_;
  std::string label_;
  double total_;
  std::string unit_;
  ProgressOptions options_;
  bool terminal_ = false;
  bool quiet_ = false;
  double start_ = 0;
  double last_draw_ = -1e300;
  std::optional<double> setup_end_;  // clock time of the first update
  double done_at_setup_end_ = 0;
  int last_decile_ = -1;
  double done_ = 0;
  std::mutex mutex_;
};

// "1h02m", "3m05s", "42s"
std::string format_duration(double seconds);

// The numbers of a progress line: "40% 4/10 runs, 2.00 runs/s, ETA 3s". `rate` and `remaining_s`
// may be NaN (not known yet: "ETA ?").
std::string progress_numbers(double done, double total, const std::string& unit, double rate, double remaining_s);

// The set-up of a flight (core::run_closed_loop: the trims, tracking map and true maxima it needs
// before its first step), as a reporter announces it on its 0 % line.
inline constexpr const char* kReferenceSetup = "computing reference equilibria (trims, true maxima) ...";
// The detail of a flight's progress line at `simulated_s` of `duration_s`: "" during the flight,
// a note near its end (the true maxima of the wind levels are computed after the last step).
std::string flight_stage(double simulated_s, double duration_s);

// Whether progress is silenced (the global --quiet). Reporters read it when created.
void set_progress_quiet(bool quiet);
bool progress_quiet();

// True when CI is "true" or "1" in the environment (progress then prints plain lines).
bool running_in_ci();

}  // namespace autogyro::batch
