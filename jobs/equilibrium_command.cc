#include "jobs/equilibrium_command.h"

#include <fmt/format.h>
#include <fmt/ostream.h>
#include <omp.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "core/altitude_maximum.h"
#include "core/tether_drag.h"
#include "core/equilibrium.h"
#include "core/trim.h"
#include "core/units.h"
#include "jobs/cli_checks.h"
#include "storage/output_files.h"

namespace autogyro::jobs {
namespace {

using autogyro::core::units::kDegree;

double parse_number(const std::string& option, const std::string& token) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(token, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != token.size() || token.empty() || !std::isfinite(value)) {
    throw std::invalid_argument(option + ": '" + token + "' is not a finite number");
  }
  return value;
}

// One row of the map: the trim, and for timemarch the time-marched result.
struct MapRow {
  core::TrimPoint trim;
  bool time_marched = false;
  core::TimeMarchedEquilibrium marched;
};

}  // namespace

std::vector<double> parse_number_list(const std::string& option, const std::string& text) {
  std::vector<double> values;
  if (text.find(':') != std::string::npos) {
    std::vector<std::string> parts;
    std::stringstream stream(text);
    for (std::string part; std::getline(stream, part, ':');) parts.push_back(part);
    if (parts.size() != 3) throw std::invalid_argument(option + " = '" + text + "': a range is start:stop:step");
    const double start = parse_number(option, parts[0]), stop = parse_number(option, parts[1]),
                 step = parse_number(option, parts[2]);
    if (!(step > 0)) throw std::invalid_argument(option + " = '" + text + "': the step must be > 0");
    if (stop < start) throw std::invalid_argument(option + " = '" + text + "': the range is inverted (stop < start)");
    const double count = std::floor((stop - start) / step + 1e-9) + 1;
    if (count > 100000) throw std::invalid_argument(option + " = '" + text + "': more than 100000 values");
    for (int k = 0; k < static_cast<int>(count); ++k) values.push_back(start + k * step);
  } else {
    std::stringstream stream(text);
    for (std::string token; std::getline(stream, token, ',');) values.push_back(parse_number(option, token));
  }
  if (values.empty()) throw std::invalid_argument(option + ": no values given");
  return values;
}

void add_equilibrium_options(CLI::App& command, EquilibriumArguments& arguments) {
  command.add_option("--wind", arguments.wind_list, "Wind speeds [m/s], e.g. 8,10,12")->capture_default_str();
  command.add_option("--beta", arguments.beta_range, "Pitch angles [deg]: start:stop:step or a list")->capture_default_str();
  command.add_option("--method", arguments.method, "trim (quasi-static) or timemarch (full model, PI hold)")
      ->check(CLI::IsMember({"trim", "timemarch"}))
      ->capture_default_str();
  command.add_option("--set", arguments.assignments, "Model parameter name=value (repeatable), e.g. chord_m=0.3048");
  command.add_option("--csv", arguments.csv_path, "Write one row per (wind, beta) to this CSV file");
  command.add_option("--threads", arguments.threads, "timemarch: threads for the points (0: all cores)")
      ->check(thread_count_check());
}

int run_equilibrium(const EquilibriumArguments& arguments, std::ostream& out, std::ostream& err) {
  core::AutogyroParameters parameters;
  core::apply_assignments(parameters, arguments.assignments);
  const core::AutogyroModel model(parameters);
  const std::vector<double> winds = parse_number_list("--wind", arguments.wind_list);
  for (double wind : winds) {
    if (!(wind > 0 && wind <= 60)) throw std::invalid_argument(fmt::format("--wind: {} m/s is not allowed: expected (0, 60]", wind));
  }
  const std::vector<double> betas_deg = parse_number_list("--beta", arguments.beta_range);
  for (double beta : betas_deg) {
    if (!(beta > 0 && beta < 60)) throw std::invalid_argument(fmt::format("--beta: {} deg is not allowed: expected (0, 60)", beta));
  }
  std::vector<double> betas;
  for (double beta : betas_deg) betas.push_back(beta * kDegree);
  const bool time_march = arguments.method == "timemarch";

  // Plan the outputs first, so a bad path fails before any work (storage/output_files.h); the
  // tables are written together at the end.
  std::string dry_csv_path;  // the same map without the tether's air load, beside --csv
  if (!arguments.csv_path.empty() && core::has_air_load(parameters)) {
    std::filesystem::path dry_path(arguments.csv_path);
    dry_path.replace_filename(dry_path.stem().string() + "-without-air-load" + dry_path.extension().string());
    dry_csv_path = dry_path.string();
  }
  storage::OutputPlan plan;
  if (!arguments.csv_path.empty()) plan.file("--csv", arguments.csv_path);
  if (!dry_csv_path.empty()) plan.file("--csv (the map without the tether's air load)", dry_csv_path);
  plan.check();
  storage::OutputFiles tables;

  const auto wall_start = std::chrono::steady_clock::now();
  std::vector<std::vector<MapRow>> map(winds.size());
  std::vector<std::string> trim_errors(winds.size());
  // Each wind's sweep continues from point to point; winds are independent, so they run in parallel.
#pragma omp parallel for schedule(dynamic)
  for (long w = 0; w < static_cast<long>(winds.size()); ++w) {
    try {
      for (const core::TrimPoint& trim : core::solve_trim_sweep(model, winds[w], betas)) map[w].push_back({trim, false, {}});
    } catch (const std::exception& error) {
      trim_errors[w] = error.what();
    }
  }
  for (const std::string& error : trim_errors) {
    if (!error.empty()) throw std::runtime_error("trim failed: " + error);
  }
  int unsettled = 0;
  double simulated_total = 0, marching_wall = 0;
  if (time_march) {
    std::vector<MapRow*> rows;
    for (auto& wind_rows : map)
      for (MapRow& row : wind_rows)
        if (row.trim.feasible) rows.push_back(&row);
    const int threads = arguments.threads > 0 ? arguments.threads : omp_get_max_threads();
    const auto march_start = std::chrono::steady_clock::now();
    long done = 0;
#pragma omp parallel for schedule(dynamic) num_threads(threads)
    for (long k = 0; k < static_cast<long>(rows.size()); ++k) {
      MapRow& row = *rows[k];
      try {
        row.marched = core::time_march_equilibrium(model, row.trim.wind_speed_m_s, row.trim.pitch_rad);
      } catch (const std::exception& error) {
        row.marched.reason = error.what();
      }
      row.time_marched = true;
#pragma omp critical(equilibrium_progress)
      {
        ++done;
        err << fmt::format("timemarch {}/{}: wind {:.1f} m/s beta {:.2f} deg {} ({:.0f} s simulated)\n", done,
                           rows.size(), row.trim.wind_speed_m_s, row.trim.pitch_rad / kDegree,
                           row.marched.settled ? "settled" : "NOT settled: " + row.marched.reason,
                           row.marched.simulated_s);
      }
    }
    marching_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - march_start).count();
    for (MapRow* row : rows) {
      simulated_total += row->marched.simulated_s;
      if (!row->marched.settled) ++unsettled;
    }
  }

  // One row per (wind, beta); the time-march columns when `marched_columns`.
  auto write_csv = [&](std::ostream& file, const std::vector<std::vector<MapRow>>& rows_by_wind, bool marched_columns) {
    file << "wind_m_s,beta_deg,feasible,mu,rotor_speed_rad_s,inflow_m_s,thrust_n,h_force_n,tension_n,anchor_tension_n,"
            "x_m,z_m,coning_deg,a1_deg,b1_deg";
    if (marched_columns) file << ",method,settled,trim_mu,trim_z_m,trim_x_m,trim_tension_n,brake_torque_1_n_m,brake_torque_2_n_m,simulated_s";
    file << ",reason\n";
    for (const auto& wind_rows : rows_by_wind) {
      for (const MapRow& row : wind_rows) {
        const core::TrimPoint& t = row.trim;
        const bool marched = row.time_marched;
        const core::TimeMarchedEquilibrium& m = row.marched;
        file << fmt::format("{:.6g},{:.6g},{},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.8g},{:.6g},{:.6g},{:.6g}",
                            t.wind_speed_m_s, t.pitch_rad / kDegree, t.feasible ? 1 : 0,
                            marched ? m.advance_ratio : t.advance_ratio,
                            marched ? m.rotor_speed_rad_s : t.rotor_speed_rad_s, t.inflow_m_s, t.thrust_n, t.h_force_n,
                            marched ? m.tension_n : t.tension_n, t.anchor_tension_n, marched ? m.x_m : t.x_m,
                            marched ? m.z_m : t.z_m, t.coning_rad / kDegree, t.longitudinal_flap_rad / kDegree,
                            t.lateral_flap_rad / kDegree);
        if (marched_columns) {
          file << fmt::format(",{},{},{:.8g},{:.8g},{:.8g},{:.8g},{:.6g},{:.6g},{:.1f}", marched ? "timemarch" : "trim",
                              marched && m.settled ? 1 : 0, t.advance_ratio, t.z_m, t.x_m, t.tension_n,
                              m.brake_torque_nm[0], m.brake_torque_nm[1], m.simulated_s);
        }
        const std::string reason = !t.feasible ? t.reason : (marched && !m.settled ? m.reason : "");
        file << ",\"" << reason << "\"\n";
      }
    }
  };
  if (!arguments.csv_path.empty()) tables.add("--csv", arguments.csv_path, [&](std::ostream& file) { write_csv(file, map, time_march); });

  // The seed's Fig. 3(c) as a table: per wind, the pitch of maximum altitude.
  out << fmt::format("Equilibrium map ({}), tether {:.0f} m, chord {:.4g} m, blade pitch {:.3g} deg\n",
                     time_march ? "time-marched full model, PI hold" : "quasi-static trim", parameters.tether_length,
                     parameters.chord, parameters.blade_pitch / kDegree);
  out << fmt::format("{:>9} {:>14} {:>11} {:>10} {:>11} {:>8} {:>10}\n", "wind_m_s", "beta_zmax_deg", "z_max_m",
                     "x_m", "tension_n", "mu", "feasible");
  for (std::size_t w = 0; w < winds.size(); ++w) {
    const MapRow* best = nullptr;
    int feasible = 0;
    for (const MapRow& row : map[w]) {
      if (!row.trim.feasible) continue;
      ++feasible;
      const double z = row.time_marched ? row.marched.z_m : row.trim.z_m;
      if (best == nullptr || z > (best->time_marched ? best->marched.z_m : best->trim.z_m)) best = &row;
    }
    if (best == nullptr) {
      out << fmt::format("{:>9.3g} {:>14} {:>11} {:>10} {:>11} {:>8} {:>10}\n", winds[w], "-", "-", "-", "-", "-",
                         fmt::format("0/{}", map[w].size()));
      continue;
    }
    const bool marched = best->time_marched;
    out << fmt::format("{:>9.3g} {:>14.2f} {:>11.2f} {:>10.2f} {:>11.1f} {:>8.4f} {:>10}\n", winds[w],
                       best->trim.pitch_rad / kDegree, marched ? best->marched.z_m : best->trim.z_m,
                       marched ? best->marched.x_m : best->trim.x_m,
                       marched ? best->marched.tension_n : best->trim.tension_n,
                       marched ? best->marched.advance_ratio : best->trim.advance_ratio,
                       fmt::format("{}/{}", feasible, map[w].size()));
  }
  if (core::has_air_load(parameters)) {
    // What the tether's air load does: the true maxima (core/altitude_maximum.h) of the flown
    // tether beside the same tether without its air load (the seed's catenary).
    const core::AutogyroModel seed_model(core::without_air_load(parameters));
    std::vector<core::AltitudeMaximum> with(winds.size()), without(winds.size());
#pragma omp parallel for schedule(dynamic)
    for (long k = 0; k < 2 * static_cast<long>(winds.size()); ++k) {
      const std::size_t w = static_cast<std::size_t>(k / 2);
      try {
        if (k % 2 == 0) with[w] = core::find_altitude_maximum(model, winds[w]);
        else without[w] = core::find_altitude_maximum(seed_model, winds[w]);
      } catch (const std::exception&) {
        // left as not found
      }
    }
    if (!dry_csv_path.empty()) {
      // The same map without the air load (trims), beside the flown one's file.
      std::vector<std::vector<MapRow>> dry_map(winds.size());
#pragma omp parallel for schedule(dynamic)
      for (long w = 0; w < static_cast<long>(winds.size()); ++w) {
        try {
          for (const core::TrimPoint& trim : core::solve_trim_sweep(seed_model, winds[w], betas)) dry_map[w].push_back({trim, false, {}});
        } catch (const std::exception&) {
          // this wind's rows are left out
        }
      }
      tables.add("--csv", dry_csv_path, [&](std::ostream& file) { write_csv(file, dry_map, false); });
    }
    out << fmt::format("True maxima with the tether's air load (C_n {:.3g}, C_t {:.3g}, d {:.3g} mm) and without it\n",
                       parameters.tether_drag_coefficient, parameters.tether_tangential_drag_coefficient,
                       parameters.tether_diameter * 1e3);
    out << fmt::format("{:>9} {:>14} {:>14} {:>11} {:>10} {:>11} {:>8}\n", "wind_m_s", "tether", "beta_zmax_deg", "z_max_m",
                       "x_m", "tension_n", "mu");
    for (std::size_t w = 0; w < winds.size(); ++w) {
      for (const auto& [label, top] : {std::pair<const char*, const core::AltitudeMaximum&>{"with drag", with[w]},
                                       std::pair<const char*, const core::AltitudeMaximum&>{"without drag", without[w]}}) {
        if (!top.found) {
          out << fmt::format("{:>9.3g} {:>14} {:>14} {:>11} {:>10} {:>11} {:>8}\n", winds[w], label, "-", "-", "-", "-", "-");
          continue;
        }
        out << fmt::format("{:>9.3g} {:>14} {:>14.2f} {:>11.2f} {:>10.2f} {:>11.1f} {:>8.4f}\n", winds[w], label,
                           top.pitch_rad / kDegree, top.altitude_m, top.drift_m, top.tension_n, top.advance_ratio);
      }
    }
  }
  tables.commit();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  out << fmt::format("{} points in {:.2f} s", winds.size() * betas.size(), wall);
  if (time_march && marching_wall > 0) {
    out << fmt::format("; time-marching: {:.0f} simulated s in {:.1f} wall s = {:.0f} simulated s per wall s", simulated_total,
                       marching_wall, simulated_total / marching_wall);
  }
  out << "\n";
  if (!arguments.csv_path.empty()) out << "wrote " << arguments.csv_path << "\n";
  if (!dry_csv_path.empty()) out << "wrote " << dry_csv_path << " (the same map without the tether's air load)\n";
  if (unsettled > 0) {
    err << unsettled << " time-marched point(s) did not settle; see the reason column\n";
    return 1;
  }
  return 0;
}

}  // namespace autogyro::jobs
