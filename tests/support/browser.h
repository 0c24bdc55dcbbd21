// Headless Debian chromium for the browser tests (long tier) of the report pages: open a page
// offline with a fresh profile and no network services, and get back the dumped DOM or a
// screenshot, with chromium's log (console messages and failed loads show there).
//
// Thread safety: each call runs its own chromium process in its own files under `work`; calls
// with different `work` directories may run at once.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "tests/support/text.h"

namespace autogyro::test_support {

inline constexpr const char* kChromium = "/usr/bin/chromium";

// `word` as one POSIX shell word.
inline std::string shell_quote(const std::string& word) {
  std::string quoted = "'";
  for (char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

enum class BrowserMode { kDom, kScreenshot };

struct BrowserRun {
  int exit_status = -1;  // chromium's (-1: it did not exit normally)
  std::string output;    // the dumped DOM (kDom), else chromium's standard output
  std::string log;       // chromium's standard error
};

// Opens `page` in chromium --headless (at most 180 s). kScreenshot writes <work>/<page stem>.png
// (1400 x 2400). The profile, output and log files are kept under `work`.
inline BrowserRun open_in_chromium(const std::filesystem::path& page, const std::filesystem::path& work,
                                   BrowserMode mode) {
  namespace fs = std::filesystem;
  const std::string name = mode == BrowserMode::kDom ? "dom" : "screenshot";
  const fs::path profile = work / ("profile-" + name);
  fs::remove_all(profile);
  fs::create_directories(profile);
  const fs::path output = work / (page.stem().string() + "-" + name + ".out");
  const fs::path log = work / (page.stem().string() + "-" + name + ".log");
  std::string command = std::string("timeout 180 ") + kChromium +
                        " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking"
                        " --disable-component-update --disable-sync --disable-dev-shm-usage --user-data-dir=" +
                        shell_quote(profile.string()) + " --enable-logging=stderr --v=0 ";
  if (mode == BrowserMode::kDom) {
    command += "--dump-dom ";
  } else {
    command += "--hide-scrollbars --window-size=1400,2400 --screenshot=" +
               shell_quote((work / (page.stem().string() + ".png")).string()) + " ";
  }
  command += shell_quote("file://" + fs::absolute(page).string()) + " >" + shell_quote(output.string()) + " 2>" +
             shell_quote(log.string());
  BrowserRun run;
  const int status = std::system(command.c_str());
  run.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.output = file_text(output);
  run.log = file_text(log);
  return run;
}

}  // namespace autogyro::test_support
