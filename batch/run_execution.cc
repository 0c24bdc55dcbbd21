#include "batch/run_execution.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <numbers>

#include "core/outputs.h"
#include "core/units.h"

namespace autogyro::batch {
namespace {

using autogyro::core::units::kDegree;

using Reader = double (*)(const core::TimeSample&, const core::AltitudeMaximum&);

// The channels' names, in the order of the registry of outputs (core/outputs.h: series_catalogue(),
// which gives their units; a test checks the two lists agree), and how each is read.
struct Channel {
  const char* name;
  Reader read;
};

double vertex_error(const core::TimeSample& s, const core::AltitudeMaximum& top) {
  if (!top.found || !std::isfinite(s.a_hat) || !(s.a_hat > 0)) return NAN;
  return top.altitude_m - (s.c_hat + s.b_hat * s.b_hat / (4 * s.a_hat));
}

const Channel kChannels[] = {
    {"z_m", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.z_m; }},
    {"x_m", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.x_m; }},
    {"beta_deg", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.pitch_rad / kDegree; }},
    {"beta_ref_deg", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.pitch_reference_rad / kDegree; }},
    {"tension_n", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.tension_n; }},
    {"u_1_n_m", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.brake_torque_nm[0]; }},
    {"u_2_n_m", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.brake_torque_nm[1]; }},
    {"wind_m_s", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.wind_m_s; }},
    {"mean_wind_m_s", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.mean_wind_m_s; }},
    {"rotor_speed_1_rad_s", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.rotor_speed_rad_s[0]; }},
    {"rotor_speed_2_rad_s", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.rotor_speed_rad_s[1]; }},
    {"mu_1", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.advance_ratio[0]; }},
    {"thrust_1_n", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.thrust_n[0]; }},
    {"thrust_2_n", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.thrust_n[1]; }},
    {"a_hat", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.a_hat; }},
    {"b_hat", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.b_hat; }},
    {"c_hat", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.c_hat; }},
    {"beta_zmax_deg", [](const core::TimeSample& s, const core::AltitudeMaximum&) { return s.pitch_at_max_rad / kDegree; }},
    {"e_zmax_m", vertex_error},
    {"z_max_true_m", [](const core::TimeSample&, const core::AltitudeMaximum& top) { return top.found ? top.altitude_m : NAN; }},
};

// The unit of a channel from the registry; a channel missing from it is a programming error.
const std::string& channel_unit(const char* name) {
  for (const core::OutputInfo& info : core::series_catalogue()) {
    if (info.name == name) return info.unit;
  }
  std::abort();
}

}  // namespace

const std::vector<std::pair<std::string, std::string>>& series_channels() {
  static const std::vector<std::pair<std::string, std::string>> channels = [] {
    std::vector<std::pair<std::string, std::string>> list;
    for (const Channel& channel : kChannels) list.emplace_back(channel.name, channel_unit(channel.name));
    return list;
  }();
  return channels;
}

core::ClosedLoopRun execute_flight(const PreparedJob& job, std::uint64_t seed, const std::string& parameters_json,
                                   core::ModelCache& cache, const std::function<void(double)>& progress) {
  return core::run_closed_loop(job.scenario_for_run(seed, parameters_json), cache, progress);
}

storage::RunResultRecord flight_record(const PreparedJob& job, const core::ClosedLoopScenario& scenario,
                                       const core::ClosedLoopRun& run) {
  storage::RunResultRecord record;
  for (const auto& [name, value] : run.metrics.values) record.metrics.push_back({name, value});
  record.failed = run.metrics.failed();
  for (const std::string& reason : run.metrics.failure_reasons) {
    record.failure_reason += (record.failure_reason.empty() ? "" : "; ") + reason;
  }
  // Decimated series: every n-th recorded sample (finer for a failed run).
  const double recorded = scenario.record_period_s;
  const double wanted = record.failed && job.flagged_series_period_s > 0 ? job.flagged_series_period_s : job.series_period_s;
  if (wanted > 0 && recorded > 0 && !run.simulation.samples.empty()) {
    const std::size_t every = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(wanted / recorded)));
    for (const Channel& channel : kChannels) {
      storage::SeriesRecord series;
      series.channel = channel.name;
      series.unit = channel_unit(channel.name);
      series.t0_s = run.simulation.samples.front().time_s;
      series.dt_s = recorded * static_cast<double>(every);
      for (std::size_t k = 0; k < run.simulation.samples.size(); k += every) {
        series.samples.push_back(channel.read(run.simulation.samples[k], run.maxima[k]));
      }
      record.series.push_back(std::move(series));
    }
  }
  const core::IntegratorStatistics& stats = run.simulation.statistics;
  nlohmann::json solver = {{"method", core::to_string(scenario.integrator.method)},
                           {"steps", stats.steps},
                           {"rhs_evaluations", stats.rhs_evaluations},
                           {"error_test_failures", stats.error_test_failures},
                           {"jacobian_evaluations", stats.jacobian_evaluations},
                           {"simulated_s", run.simulation.end_time_s},
                           {"flight_wall_time_s", run.simulation.wall_time_s},
                           {"status", core::to_string(run.simulation.status)},
                           {"wind_seed", scenario.wind.turbulence.seed}};
  record.solver_json = solver.dump();
  return record;
}

storage::RunResultRecord execute_run(const PreparedJob& job, std::int64_t run_index, std::uint64_t seed,
                                     const std::string& parameters_json, core::ModelCache& cache,
                                     const std::function<void(double)>& progress) noexcept {
  storage::RunResultRecord record;
  record.run_index = run_index;
  const auto start = std::chrono::steady_clock::now();
  try {
    const core::ClosedLoopScenario scenario = job.scenario_for_run(seed, parameters_json);
    const core::ClosedLoopRun run = core::run_closed_loop(scenario, cache, progress);
    storage::RunResultRecord flown = flight_record(job, scenario, run);
    flown.run_index = run_index;
    record = std::move(flown);
  } catch (const std::exception& error) {
    record.failed = true;
    record.failure_reason = std::string("could not run: ") + error.what();
    record.metrics.clear();
    record.series.clear();
  } catch (...) {
    record.failed = true;
    record.failure_reason = "could not run: unknown error";
  }
  if (record.failed && record.failure_reason.empty()) record.failure_reason = "failed";
  record.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return record;
}

}  // namespace autogyro::batch
