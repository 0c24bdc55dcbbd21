#include "batch/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>

namespace autogyro::batch {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long total = std::lround(seconds);
  char text[32];
  if (total >= 3600) std::snprintf(text, sizeof text, "%ldh%02ldm", total / 3600, (total % 3600) / 60);
  else if (total >= 60) std::snprintf(text, sizeof text, "%ldm%02lds", total / 60, total % 60);
  else std::snprintf(text, sizeof text, "%lds", total);
  return text;
}

ProgressReporter::ProgressReporter(std::ostream& stream, std::string label, double total, std::string unit)
    : stream_(stream),
      label_(std::move(label)),
      total_(total),
      unit_(std::move(unit)),
      terminal_(&stream == &std::cerr && isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

void ProgressReporter::update(double done, const std::string& detail) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_ = done;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double fraction = total_ > 0 ? std::min(done / total_, 1.0) : 1.0;
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  const double remaining = rate > 0 ? (total_ - done) / rate : NAN;
  char numbers[160];
  std::snprintf(numbers, sizeof numbers, "%3.0f%% %.0f/%.0f %s, %.3g %s/s, ETA %s", 100 * fraction, done, total_,
                unit_.c_str(), rate, unit_.c_str(), format_duration(remaining).c_str());
  if (terminal_) {
    if (std::chrono::duration<double>(now - last_draw_).count() < 0.1 && fraction < 1.0) return;
    last_draw_ = now;
    const int width = 30;
    const int filled = static_cast<int>(fraction * width);
    stream_ << "\r" << label_ << " [" << std::string(filled, '#') << std::string(width - filled, '.') << "] " << numbers
            << (detail.empty() ? "" : ", " + detail) << "\x1b[K" << std::flush;
  } else {
    const int decile = static_cast<int>(fraction * 10);
    if (decile == last_decile_) return;
    last_decile_ = decile;
    stream_ << label_ << ": " << numbers << (detail.empty() ? "" : ", " + detail) << "\n" << std::flush;
  }
}

void ProgressReporter::finish(const std::string& detail) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::lock_guard<std::mutex> lock(mutex_);
  if (terminal_) stream_ << "\r\x1b[K";
  stream_ << label_ << ": done, " << done_ << " " << unit_ << " in " << format_duration(elapsed)
          << (detail.empty() ? "" : ", " + detail) << "\n" << std::flush;
}

}  // namespace autogyro::batch
