// Helpers of the worker and service tests: a tiny job spec, the CLI in-process and as a child
// process, and a comparison of two results files through ResultsReader.
#pragma once

#include <fcntl.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "jobs/cli.h"
#include "storage/results_store.h"

namespace autogyro::jobs::testing_support {

inline const std::string kAutogyro = AUTOGYRO_BINARY_DIR "/jobs/autogyro";

// 6 runs of 30 s simulated at 10 m/s, low turbulence; two varied parameters that leave the model
// and the mean wind alone (so a process computes the true altitude maxima once).
inline std::string tiny_spec(int runs = 6, double duration_s = 30.0) {
  return fmt::format(
      "[job]\nname = \"tiny\"\nruns = {}\nseed = 11\nsampling = \"latin_hypercube\"\n"
      "[[vary]]\nkey = \"controller.adaptive.k1\"\ndistribution = \"uniform\"\nlow = -0.0004\nhigh = -0.0002\n"
      "[[vary]]\nkey = \"wind.turbulence.intensity\"\ndistribution = \"uniform\"\nlow = 0.01\nhigh = 0.04\n"
      "[record]\nseries_period_s = 5.0\n"
      "[scenario]\nname = \"tiny\"\nduration_s = {:.1f}\n"
      "[scenario.wind]\nspeeds_m_s = [10.0]\nchange_times_s = []\n"
      "[scenario.wind.turbulence]\nintensity = 0.02\n"
      "[scenario.controller]\nhold_pitch_deg = 10.0\nhold_until_s = 10.0\n",
      runs, duration_s);
}

// A fresh directory for one test.
inline std::string fresh_directory(const std::string& name) {
  const std::filesystem::path directory = std::filesystem::path(::testing::TempDir()) / ("autogyro-" + name);
  std::filesystem::remove_all(directory);
  std::filesystem::create_directories(directory);
  return directory.string();
}

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream file(path, std::ios::binary);
  file << text;
}

inline std::string read_text(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

struct CliOutcome {
  int exit_code;
  std::string out;
  std::string err;
};

inline CliOutcome cli(const std::vector<std::string>& arguments) {
  std::ostringstream out, err;
  const int code = run_cli(arguments, out, err);
  return {code, out.str(), err.str()};
}

// Starts `arguments` (argv[0] a path) as a child process with stdout and stderr to files and
// `environment` ("NAME=value") added to this process's environment. Everything the child needs is
// built before fork(), which then runs only async-signal-safe calls.
inline pid_t spawn(const std::vector<std::string>& arguments, const std::string& out_path, const std::string& err_path,
                   const std::vector<std::string>& environment = {}) {
  std::vector<char*> argv;
  for (const std::string& argument : arguments) argv.push_back(const_cast<char*>(argument.c_str()));
  argv.push_back(nullptr);
  std::vector<char*> envp;
  for (char** variable = environ; *variable != nullptr; ++variable) envp.push_back(*variable);
  for (const std::string& assignment : environment) envp.push_back(const_cast<char*>(assignment.c_str()));
  envp.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int out = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out >= 0) dup2(out, STDOUT_FILENO);
    if (err >= 0) dup2(err, STDERR_FILENO);
    execve(argv[0], argv.data(), envp.data());
    _exit(127);
  }
  return pid;
}

// Waits for the child; returns its wait status.
inline int wait_for(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return status;
}

// Polls the results file (read-only) until `condition(summary of job)` holds or the child exits.
// Returns false if the child exited first or the timeout passed.
template <typename Condition>
bool wait_until(const std::string& database_path, std::int64_t job_id, pid_t child, Condition condition,
                std::chrono::seconds timeout = std::chrono::seconds(180)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(child, &status, WNOHANG) == child) return false;
    try {
      storage::ResultsReader reader(database_path);
      if (const auto summary = reader.job_summary(job_id); summary && condition(*summary)) return true;
    } catch (const std::exception&) {
      // The writer may hold the file briefly (schema creation); try again.
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Two results files hold the same results for their job: runs (seed, parameters, status, failure
// reason), every metric and every series sample, bit for bit. Attempts, leases, times, worker ids
// and solver timings may differ.
inline void expect_same_results(const std::string& path_a, const std::string& path_b, std::int64_t job_a = 1,
                                std::int64_t job_b = 1) {
  storage::ResultsReader a(path_a), b(path_b);
  const std::vector<storage::RunRecord> runs_a = a.runs(job_a), runs_b = b.runs(job_b);
  ASSERT_EQ(runs_a.size(), runs_b.size());
  for (std::size_t k = 0; k < runs_a.size(); ++k) {
    SCOPED_TRACE(::testing::Message() << "run " << runs_a[k].run_index);
    EXPECT_EQ(runs_a[k].run_index, runs_b[k].run_index);
    EXPECT_EQ(runs_a[k].seed, runs_b[k].seed);
    EXPECT_EQ(runs_a[k].parameters_json, runs_b[k].parameters_json);
    EXPECT_EQ(runs_a[k].status, runs_b[k].status);
    EXPECT_EQ(runs_a[k].failure_reason, runs_b[k].failure_reason);
    const std::vector<std::string> channels = a.series_channels(job_a, runs_a[k].run_index);
    EXPECT_EQ(channels, b.series_channels(job_b, runs_b[k].run_index));
    for (const std::string& channel : channels) {
      const auto series_a = a.series(job_a, runs_a[k].run_index, channel);
      const auto series_b = b.series(job_b, runs_b[k].run_index, channel);
      ASSERT_TRUE(series_a && series_b) << channel;
      EXPECT_EQ(series_a->unit, series_b->unit);
      EXPECT_TRUE(same_bits(series_a->t0_s, series_b->t0_s));
      EXPECT_TRUE(same_bits(series_a->dt_s, series_b->dt_s));
      ASSERT_EQ(series_a->samples.size(), series_b->samples.size()) << channel;
      for (std::size_t s = 0; s < series_a->samples.size(); ++s) {
        EXPECT_TRUE(same_bits(series_a->samples[s], series_b->samples[s])) << channel << "[" << s << "]";
      }
    }
  }
  const storage::MetricTable metrics_a = a.metrics(job_a), metrics_b = b.metrics(job_b);
  ASSERT_EQ(metrics_a.size(), metrics_b.size());
  ASSERT_FALSE(metrics_a.empty());
  for (const auto& [run_index, values] : metrics_a) {
    const auto other = metrics_b.find(run_index);
    ASSERT_NE(other, metrics_b.end()) << run_index;
    ASSERT_EQ(values.size(), other->second.size()) << run_index;
    for (const auto& [name, value] : values) {
      const auto other_value = other->second.find(name);
      ASSERT_NE(other_value, other->second.end()) << name;
      ASSERT_EQ(value.has_value(), other_value->second.has_value()) << name;
      if (value) {
        EXPECT_TRUE(same_bits(*value, *other_value->second)) << "run " << run_index << " " << name;
      }
    }
  }
}

// mpirun from PATH, or "" if it is not installed.
inline std::string find_mpirun() {
  const char* path = std::getenv("PATH");
  std::istringstream directories(path != nullptr ? path : "/usr/bin:/bin");
  for (std::string directory; std::getline(directories, directory, ':');) {
    const std::string candidate = directory + "/mpirun";
    if (!directory.empty() && access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return "";
}

// OpenMPI refuses to run as root (CI) without these.
inline const std::vector<std::string> kMpiEnvironment = {"OMPI_ALLOW_RUN_AS_ROOT=1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1"};

}  // namespace autogyro::jobs::testing_support
