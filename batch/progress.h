// Progress of long work on stderr: a bar with rate and ETA on a terminal, plain lines (every 10 %)
// when stderr is not a terminal (CI logs).
//
// Thread safety: update() may be called from several threads (it locks); the reporter itself is
// owned by the thread that created it.
#pragma once

#include <chrono>
#include <mutex>
#include <ostream>
#include <string>

namespace autogyro::batch {

class ProgressReporter {
 public:
  // `total` units of work named `unit` ("s simulated", "runs").
  ProgressReporter(std::ostream& stream, std::string label, double total, std::string unit);
  // Done so far; `detail` is appended (e.g. "3 failed").
  void update(double done, const std::string& detail = "");
  // Final line.
  void finish(const std::string& detail = "");

 private:
  std::ostream& stream_;
  std::string label_;
  double total_;
  std::string unit_;
  bool terminal_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  int last_decile_ = -1;
  double done_ = 0;
  std::mutex mutex_;
};

// "1h02m", "3m05s", "42s"
std::string format_duration(double seconds);

}  // namespace autogyro::batch
