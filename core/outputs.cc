#include "core/outputs.h"

#include <charconv>

namespace autogyro::core {
namespace {

constexpr auto kLower = Better::kLower;
constexpr auto kHigher = Better::kHigher;
constexpr auto kNeither = Better::kNeither;

OutputInfo entry(OutputKind kind, std::string name, std::string unit, std::string label, std::string description, Better better,
                 bool flag = false) {
  return {std::move(name), kind, std::move(unit), std::move(label), std::move(description), better, flag, true};
}
OutputInfo run(std::string name, std::string unit, std::string label, std::string description, Better better,
               bool flag = false) {
  return entry(OutputKind::kRunMetric, std::move(name), std::move(unit), std::move(label), std::move(description), better, flag);
}
OutputInfo level(std::string name, std::string unit, std::string label, std::string description, Better better) {
  return entry(OutputKind::kLevelMetric, std::move(name), std::move(unit), std::move(label), std::move(description), better);
}
OutputInfo series(std::string name, std::string unit, std::string label, std::string description) {
  return entry(OutputKind::kSeries, std::move(name), std::move(unit), std::move(label), std::move(description), kNeither);
}
OutputInfo solver(std::string name, std::string unit, std::string label, std::string description, Better better) {
  return entry(OutputKind::kSolver, std::move(name), std::move(unit), std::move(label), std::move(description), better);
}

}  // namespace

const char* to_string(Better better) {
  switch (better) {
    case Better::kLower: return "lower";
    case Better::kHigher: return "higher";
    case Better::kNeither: break;
  }
  return "neither";
}

const char* to_string(OutputKind kind) {
  switch (kind) {
    case OutputKind::kRunMetric: return "run";
    case OutputKind::kLevelMetric: return "level";
    case OutputKind::kSeries: return "series";
    case OutputKind::kSolver: break;
  }
  return "solver";
}

const std::vector<OutputInfo>& metric_catalogue() {
  static const std::vector<OutputInfo> catalogue = {
      // What a controller is judged on first (docs/controllers.md).
      run("settled_deficit_mean_m", "m", "settled deficit below the true maximum, mean over levels",
          "mean over levels of the altitude deficit z_max - z in each level's settled window", kLower),
      run("settled_constrained_deficit_mean_m", "m", "settled deficit below the constrained maximum, mean over levels",
          "mean over levels of z_c - z in each level's settled window (z_c: the highest equilibrium within mu and tension)",
          kLower),
      run("settled_time_above_tension_limit_s", "s", "settled time above the tension limit",
          "seconds in the levels' settled windows with the tether tension above [metrics] tension_limit_n", kLower),
      run("e_zmax_rms_m", "m", "e_zmax RMS after loop closure",
          "RMS of the estimator's vertex error z_max - (c + b^2/4a) after the hold", kLower),
      run("altitude_deficit_mean_m", "m", "mean altitude deficit z_max - z", "mean of z_max - z after the hold", kLower),
      run("pitch_tracking_rms_deg", "deg", "pitch tracking RMS beta - beta_ref", "RMS of beta - beta_ref after the hold", kLower),
      run("tension_max_n", "N", "maximum tether tension", "largest tether tension at the vehicle", kLower),
      run("tension_p99_n", "N", "P99 tether tension", "99th percentile of the tether tension", kLower),
      run("time_above_tension_limit_s", "s", "time above the tension limit",
          "seconds with the tether tension above [metrics] tension_limit_n", kLower),
      run("brake_saturation_fraction", "1", "brake saturation fraction",
          "fraction of the flight with a brake torque on its bound", kLower),
      run("mu_min", "1", "minimum advance ratio mu", "smallest rotor advance ratio after the hold (a bound, not a goal)", kNeither),
      run("mu_max", "1", "maximum advance ratio mu", "largest rotor advance ratio after the hold (a bound, not a goal)", kNeither),
      run("mu_longest_excursion_s", "s", "longest advance-ratio excursion",
          "longest stretch with mu outside [mu_min, mu_max] of [metrics]", kLower),
      run("energy_harvested_j", "J", "energy harvested by braking", "regenerated energy of both rotors", kHigher),
      run("energy_harvested_rotor_1_j", "J", "energy harvested by rotor 1", "regenerated energy of rotor 1", kHigher),
      run("energy_harvested_rotor_2_j", "J", "energy harvested by rotor 2", "regenerated energy of rotor 2", kHigher),
      run("altitude_final_m", "m", "final altitude", "altitude z at the end of the flight", kHigher),
      run("pitch_lost_longest_s", "s", "longest loss of pitch control",
          "longest stretch with the pitch outside the safe range", kLower),
      run("estimator_non_concave_samples", "1", "non-concave estimator samples",
          "estimator updates whose quadratic had a >= 0 (no maximum)", kLower),
      run("solver_rhs_evaluations", "1", "solver RHS evaluations", "right-hand side evaluations of the integrator", kLower),
      run("solver_steps", "1", "solver steps", "integrator steps", kLower),
      [] {
        OutputInfo excursions = run("reduced_model_table_excursions", "1", "load-table excursions",
                                    "reduced model only: lookups outside the rotor load table (clamped)", kLower);
        excursions.every_flight = false;
        return excursions;
      }(),
      run("failed", "1", "failed", "1 when any [metrics] check failed or the flight did not complete", kLower, true),
      run("failed_solver", "1", "failed: solver", "1 when the integrator failed", kLower, true),
      run("failed_non_finite", "1", "failed: non-finite state", "1 when a state or derivative was not finite", kLower, true),
      run("failed_ground_strike", "1", "failed: ground strike", "1 when the vehicle touched the ground", kLower, true),
      run("failed_mu_out_of_range", "1", "failed: mu out of range",
          "1 when mu stayed outside [mu_min, mu_max] longer than allowed", kLower, true),
      run("failed_pitch_control_lost", "1", "failed: pitch control lost",
          "1 when the pitch left the safe range longer than allowed", kLower, true),
      // Per level.
      level("mean_wind_m_s", "m/s", "mean wind", "the level's realised mean wind", kNeither),
      level("e_zmax_end_m", "m", "e_zmax at the end", "the estimator's vertex error at the level's end", kLower),
      level("pitch_at_max_estimate_end_deg", "deg", "estimated beta|zmax at the end",
            "the estimator's pitch of maximum altitude at the level's end", kNeither),
      level("altitude_deficit_mean_m", "m", "settled deficit below the true maximum",
            "mean of z_max - z in the level's settled window", kLower),
      level("altitude_mean_m", "m", "settled mean altitude", "mean altitude z in the level's settled window", kHigher),
      level("pitch_mean_deg", "deg", "settled mean pitch", "mean pitch beta in the level's settled window", kNeither),
      level("pitch_error_mean_deg", "deg", "settled pitch error", "mean of beta - beta|zmax in the settled window", kNeither),
      level("settled_time_above_tension_limit_s", "s", "settled time above the tension limit",
            "seconds in the settled window above the tension limit", kLower),
      level("beta_max_deg", "deg", "true beta|zmax", "pitch of the true altitude maximum at the level's mean wind", kNeither),
      level("z_max_m", "m", "true maximum altitude", "the true altitude maximum at the level's mean wind", kHigher),
      level("beta_constrained_deg", "deg", "constrained beta",
            "pitch of the highest equilibrium within the mu and tension limits", kNeither),
      level("z_constrained_m", "m", "constrained maximum altitude",
            "the highest equilibrium altitude within the mu and tension limits", kHigher),
      level("constrained_deficit_mean_m", "m", "settled deficit below the constrained maximum",
            "mean of z_c - z in the level's settled window", kLower),
      level("constrained_pitch_error_mean_deg", "deg", "settled pitch error from the constrained beta",
            "mean of beta - beta_c in the settled window", kNeither),
  };
  return catalogue;
}

const std::vector<OutputInfo>& series_catalogue() {
  static const std::vector<OutputInfo> catalogue = {
      series("z_m", "m", "altitude z", "vehicle altitude"),
      series("x_m", "m", "downwind distance x", "vehicle downwind position"),
      series("beta_deg", "deg", "pitch beta", "frame pitch"),
      series("beta_ref_deg", "deg", "pitch reference beta_ref", "the supervisor's pitch reference"),
      series("tension_n", "N", "tether tension", "tether tension at the vehicle"),
      series("u_1_n_m", "N m", "brake torque u1", "regenerative brake torque of rotor 1"),
      series("u_2_n_m", "N m", "brake torque u2", "regenerative brake torque of rotor 2"),
      series("wind_m_s", "m/s", "wind", "wind speed at the vehicle"),
      series("mean_wind_m_s", "m/s", "mean wind", "the scheduled mean wind"),
      series("rotor_speed_1_rad_s", "rad/s", "rotor speed 1", "rotor 1 angular speed"),
      series("rotor_speed_2_rad_s", "rad/s", "rotor speed 2", "rotor 2 angular speed"),
      series("mu_1", "1", "advance ratio mu", "rotor 1 advance ratio"),
      series("thrust_1_n", "N", "thrust 1", "rotor 1 thrust"),
      series("thrust_2_n", "N", "thrust 2", "rotor 2 thrust"),
      series("a_hat", "m/rad^2", "estimate a", "the adaptive estimator's curvature a of z(beta)"),
      series("b_hat", "m/rad", "estimate b", "the adaptive estimator's slope b of z(beta)"),
      series("c_hat", "m", "estimate c", "the adaptive estimator's offset c of z(beta)"),
      series("beta_zmax_deg", "deg", "estimated beta|zmax", "the estimator's pitch of maximum altitude"),
      series("e_zmax_m", "m", "e_zmax", "the true maximum minus the estimate's vertex"),
      series("z_max_true_m", "m", "true maximum altitude", "the true altitude maximum at the current mean wind"),
  };
  return catalogue;
}

const std::vector<OutputInfo>& solver_catalogue() {
  static const std::vector<OutputInfo> catalogue = {
      solver("steps", "1", "steps", "integrator steps", kLower),
      solver("rhs_evaluations", "1", "RHS evaluations", "right-hand side evaluations", kLower),
      solver("error_test_failures", "1", "error test failures", "steps rejected by the error test", kLower),
      solver("jacobian_evaluations", "1", "Jacobian evaluations", "Jacobian evaluations (implicit methods)", kLower),
      solver("simulated_s", "s", "simulated time", "seconds simulated", kNeither),
      solver("flight_wall_time_s", "s", "flight wall time", "wall-clock seconds of the flight", kLower),
  };
  return catalogue;
}

std::optional<OutputInfo> find_metric(std::string_view name, int* level_out) {
  for (const OutputInfo& info : metric_catalogue()) {
    if (info.kind == OutputKind::kRunMetric && info.name == name) return info;
  }
  constexpr std::string_view kLevel = "level_";
  if (!name.starts_with(kLevel)) return std::nullopt;
  const std::string_view rest = name.substr(kLevel.size());
  const std::size_t underscore = rest.find('_');
  if (underscore == std::string_view::npos || underscore == 0 || underscore > 4) return std::nullopt;
  int level = 0;
  const auto [end, error] = std::from_chars(rest.data(), rest.data() + underscore, level);
  if (error != std::errc() || end != rest.data() + underscore || level < 1 || rest.front() == '0') return std::nullopt;
  const std::string_view suffix = rest.substr(underscore + 1);
  for (const OutputInfo& info : metric_catalogue()) {
    if (info.kind == OutputKind::kLevelMetric && info.name == suffix) {
      if (level_out != nullptr) *level_out = level;
      return info;
    }
  }
  return std::nullopt;
}

std::optional<OutputInfo> find_series(std::string_view name) {
  for (const OutputInfo& info : series_catalogue()) {
    if (info.name == name) return info;
  }
  return std::nullopt;
}

std::string metric_unit(std::string_view name) {
  const std::optional<OutputInfo> info = find_metric(name);
  return info ? info->unit : std::string();
}

}  // namespace autogyro::core
