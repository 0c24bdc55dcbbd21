#include "batch/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>

namespace autogyro::batch {
namespace {

std::atomic<bool> g_quiet{false};

double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

void set_progress_quiet(bool quiet) { g_quiet.store(quiet); }
bool progress_quiet() { return g_quiet.load(); }

bool running_in_ci() {
  const char* value = std::getenv("CI");
  return value != nullptr && (std::strcmp(value, "true") == 0 || std::strcmp(value, "1") == 0);
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long total = std::lround(seconds);
  if (total >= 3600) return fmt::format("{}h{:02}m", total / 3600, (total % 3600) / 60);
  if (total >= 60) return fmt::format("{}m{:02}s", total / 60, total % 60);
  return fmt::format("{}s", total);
}

std::string progress_numbers(double done, double total, const std::string& unit, double rate, double remaining_s) {
  const double fraction = total > 0 ? std::clamp(done / total, 0.0, 1.0) : 1.0;
  std::string text = fmt::format("{:3.0f}% {:.0f}/{:.0f} {}", 100 * fraction, done, total, unit);
  if (std::isfinite(rate)) text += fmt::format(", {:.3g} {}/s", rate, unit);
  text += ", ETA " + format_duration(remaining_s);
  return text;
}

std::string flight_stage(double simulated_s, double duration_s) {
  // The simulation reports about every 1 % of its duration; its last report is within the last 1.5 %.
  return duration_s > 0 && simulated_s >= 0.985 * duration_s ? "then computing the true maxima of the wind levels ..." : "";
}

ProgressReporter::ProgressReporter(std::ostream& stream, std::string label, double total, std::string unit,
                                   ProgressOptions options)
    : stream_(stream),
      label_(std::move(label)),
      total_(total),
      unit_(std::move(unit)),
      options_(std::move(options)),
      quiet_(progress_quiet()) {
  terminal_ = options_.terminal ? *options_.terminal
                                : &stream == &std::cerr && isatty(STDERR_FILENO) != 0 && !running_in_ci();
  start_ = now();
  std::lock_guard<std::mutex> lock(mutex_);
  draw(0, options_.setup, true);
}

double ProgressReporter::now() const { return options_.clock ? options_.clock() : steady_seconds(); }

void ProgressReporter::update(double done, const std::string& detail) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_ = done;
  bool first = false;
  if (!setup_end_) {
    setup_end_ = now();
    done_at_setup_end_ = done;
    first = true;
  }
  std::string text = detail;
  if (first && !terminal_ && !options_.setup.empty()) {
    const std::string setup = fmt::format("set-up {}", format_duration(*setup_end_ - start_));
    text = text.empty() ? setup : setup + ", " + text;
  }
  draw(done, text, first);
}

// The numbers after the set-up: rate over the work since the first update, ETA from it. No rate
// until max(1 s, 5 % of the set-up) has passed since: runs that started together finish together
// right after the set-up, and their rate over a few milliseconds says nothing of the rest.
void ProgressReporter::draw(double done, const std::string& detail, bool force) {
  if (quiet_) return;
  const double time = now();
  const double fraction = total_ > 0 ? std::min(done / total_, 1.0) : 1.0;
  double rate = NAN, remaining = NAN;
  if (setup_end_ && time - *setup_end_ >= std::max(1.0, 0.05 * (*setup_end_ - start_)) && done > done_at_setup_end_) {
    rate = (done - done_at_setup_end_) / (time - *setup_end_);
    remaining = std::max(total_ - done, 0.0) / rate;
  }
  if (fraction >= 1.0) remaining = 0;
  const std::string numbers = progress_numbers(done, total_, unit_, rate, remaining);
  const std::string tail = detail.empty() ? "" : ", " + detail;
  if (terminal_) {
    if (!force && time - last_draw_ < 0.1 && fraction < 1.0) return;
    last_draw_ = time;
    const int width = 30;
    const int filled = static_cast<int>(std::max(fraction, 0.0) * width);
    stream_ << "\r" << label_ << " [" << std::string(filled, '#') << std::string(width - filled, '.') << "] " << numbers << tail
            << "\x1b[K" << std::flush;
  } else {
    const int decile = static_cast<int>(std::max(fraction, 0.0) * 10);
    if (!force && decile == last_decile_) return;
    last_decile_ = decile;
    stream_ << label_ << ": " << numbers << tail << "\n" << std::flush;
  }
}

void ProgressReporter::finish(const std::string& detail) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (quiet_) return;
  const double time = now();
  std::string setup;
  if (setup_end_ && !options_.setup.empty()) setup = fmt::format(" (set-up {})", format_duration(*setup_end_ - start_));
  if (terminal_) stream_ << "\r\x1b[K";
  stream_ << label_ << ": done, " << done_ << " " << unit_ << " in " << format_duration(time - start_) << setup
          << (detail.empty() ? "" : ", " + detail) << "\n"
          << std::flush;
}

}  // namespace autogyro::batch
