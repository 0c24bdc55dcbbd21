// `autogyro replay JOB RUN [--db FILE] --out DIR`: reruns one stored run from its job's stored spec,
// seed and sampled parameters, writes the files of `autogyro simulate` (timeseries.csv,
// metrics.json) and compares every stored metric and stored series sample with the rerun, bit for
// bit. Exit 0 when everything is reproduced exactly, 1 when anything differs (the differences are
// listed), 2 for bad input (unknown job or run, a run with no stored result: pending, running or
// cancelled; unreadable database). A run whose flight cannot start (no equilibrium at its mean
// wind) writes no files: its stored failure reason is compared with the rerun's.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

namespace CLI {
class App;
}

namespace autogyro::jobs {

struct ReplayArguments {
  std::int64_t job_id = 0;
  std::int64_t run_index = 0;
  std::string database_path = "autogyro.db";
  std::string out_dir;
};

void add_replay_options(CLI::App& command, ReplayArguments& arguments);
int run_replay(const ReplayArguments& arguments, std::ostream& out, std::ostream& err);

}  // namespace autogyro::jobs
