#include "core/parameters.h"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "core/units.h"

namespace autogyro::core {
namespace {

using autogyro::core::units::kDegree;
constexpr double kInf = std::numeric_limits<double>::infinity();

enum class Kind { kReal, kDegrees, kInteger, kInflow, kAtmosphere };

// One user-facing parameter. Real/degree/integer entries are bounded by [lower, upper], each end
// open or closed; degree entries store radians in the struct and bounds in degrees.
struct Entry {
  const char* name;
  const char* description;
  Kind kind;
  double AutogyroParameters::*real_member;
  int AutogyroParameters::*integer_member;
  double lower;
  bool lower_open;
  double upper;
  bool upper_open;
  // The model accepts value == lower from code (tests build a weightless model with gravity 0),
  // but users may not set it: the tether catenary needs weight, so such a flight cannot start.
  bool lower_only_from_code = false;
};

std::string format_number(double value) {
  std::ostringstream out;
  out.precision(15);
  out << value;
  return out.str();
}

std::string allowed_text(const Entry& entry) {
  switch (entry.kind) {
    case Kind::kInflow:
      return "one of: dynamic, pitt_peters";
    case Kind::kAtmosphere:
      return "one of: constant, isa";
    default:
      break;
  }
  std::string text = entry.lower_open ? "(" : "[";
  text += format_number(entry.lower) + ", ";
  text += std::isinf(entry.upper) ? "inf" : format_number(entry.upper);
  text += (entry.upper_open || std::isinf(entry.upper)) ? ")" : "]";
  if (entry.kind == Kind::kInteger) text += ", a whole number";
  return text;
}

using P = AutogyroParameters;
const Entry kEntries[] = {
    {"frame_mass_kg", "frame mass m_f", Kind::kReal, &P::frame_mass, nullptr, 0, true, kInf, true},
    {"hub_mass_kg", "hub mass m_h, one per rotor", Kind::kReal, &P::hub_mass, nullptr, 0, true, kInf, true},
    {"blade_mass_kg", "mass of one blade m_b", Kind::kReal, &P::blade_mass, nullptr, 0, true, kInf, true},
    {"hub_separation_m", "distance hub A to hub B, l", Kind::kReal, &P::hub_separation, nullptr, 0, true, kInf, true},
    {"hub_radius_m", "hub radius = flap hinge offset r_h", Kind::kReal, &P::hub_radius, nullptr, 0, true, kInf, true},
    {"mast_height_m", "hub plane above the frame axis, d", Kind::kReal, &P::mast_height, nullptr, 0, false, kInf, true},
    {"rotor_radius_m", "rotor tip radius R (> hub_radius_m)", Kind::kReal, &P::rotor_radius, nullptr, 0, true, kInf, true},
    {"elements_per_blade", "blade elements per blade N_e", Kind::kInteger, nullptr, &P::elements_per_blade, 1, false, 200, false},
    {"chord_m", "blade chord c", Kind::kReal, &P::chord, nullptr, 0, true, kInf, true},
    {"blade_pitch_deg", "blade set pitch theta_bp (nose up)", Kind::kDegrees, &P::blade_pitch, nullptr, -20, false, 30, false},
    {"lift_slope_per_rad", "2-D lift-curve slope a", Kind::kReal, &P::lift_slope, nullptr, 0, true, 2 * std::numbers::pi * 1.5, false},
    {"drag_coefficient_0", "profile drag polar d0 in d0 + d1|alpha| + d2 alpha^2", Kind::kReal, &P::drag_coefficient_0, nullptr, 0, false, 1, false},
    {"drag_coefficient_1", "profile drag polar d1 [1/rad]", Kind::kReal, &P::drag_coefficient_1, nullptr, -1, false, 1, false},
    {"drag_coefficient_2", "profile drag polar d2 [1/rad^2]", Kind::kReal, &P::drag_coefficient_2, nullptr, 0, false, 10, false},
    {"stall_angle_deg", "stall angle alpha_s", Kind::kDegrees, &P::stall_angle, nullptr, 0, true, 45, false},
    {"stall_blend_width_deg", "width of the attached/flat-plate blend", Kind::kDegrees, &P::stall_blend_width, nullptr, 0, true, 10, false},
    {"flat_plate_drag_max", "post-stall flat-plate C_Dmax", Kind::kReal, &P::flat_plate_drag_max, nullptr, 0, true, 3, false},
    {"tip_loss_factor", "tip loss B (elements beyond B R carry no lift; 1 = off)", Kind::kReal, &P::tip_loss_factor, nullptr, 0.5, false, 1, false},
    {"air_density_kg_m3", "air density rho (at the ground for atmosphere=isa)", Kind::kReal, &P::air_density, nullptr, 0, true, 10, false},
    {"atmosphere", "air density model", Kind::kAtmosphere, nullptr, nullptr, 0, false, 0, false},
    {"inflow_model", "dynamic inflow apparent mass: dynamic (8/(3 pi)) or pitt_peters (128/(75 pi))", Kind::kInflow, nullptr, nullptr, 0, false, 0, false},
    {"gravity_m_s2", "gravitational acceleration g", Kind::kReal, &P::gravity, nullptr, 0, true, 100, false, true},
    {"tether_length_m", "tether unstretched length L_t", Kind::kReal, &P::tether_length, nullptr, 0, true, kInf, true},
    {"tether_mass_per_length_kg_m", "tether mass per length mu_t", Kind::kReal, &P::tether_mass_per_length, nullptr, 0, true, kInf, true},
    {"tether_axial_stiffness_n", "tether axial stiffness EA", Kind::kReal, &P::tether_axial_stiffness, nullptr, 0, true, kInf, true},
    {"tether_diameter_m", "tether diameter d_t (the air load's reference width)", Kind::kReal, &P::tether_diameter, nullptr, 0, true, kInf, true},
    {"tether_drag_coefficient", "tether normal drag coefficient C_n (0: no air load, the seed's tether; a round cable 1.0-1.2)", Kind::kReal, &P::tether_drag_coefficient, nullptr, 0, false, 3, false},
    {"tether_tangential_drag_coefficient", "tether tangential (skin-friction) drag coefficient C_t, per wetted area pi d_t", Kind::kReal, &P::tether_tangential_drag_coefficient, nullptr, 0, false, 1, false},
};

const Entry* find_entry(std::string_view name) {
  for (const Entry& entry : kEntries) {
    if (name == entry.name) return &entry;
  }
  return nullptr;
}

std::string known_names() {
  std::string names;
  for (const Entry& entry : kEntries) {
    if (!names.empty()) names += ", ";
    names += entry.name;
  }
  return names;
}

[[noreturn]] void refuse(std::string_view name, std::string_view value, const std::string& allowed) {
  throw ParameterError("parameter '" + std::string(name) + "' = '" + std::string(value) +
                       "' is not allowed: expected " + allowed);
}

bool in_range(const Entry& entry, double value) {
  if (!std::isfinite(value)) return false;
  const bool lower_ok = entry.lower_open ? value > entry.lower : value >= entry.lower;
  const bool upper_ok = std::isinf(entry.upper) || (entry.upper_open ? value < entry.upper : value <= entry.upper);
  return lower_ok && upper_ok;
}

double user_value(const Entry& entry, const AutogyroParameters& parameters) {
  switch (entry.kind) {
    case Kind::kReal: return parameters.*entry.real_member;
    case Kind::kDegrees: return parameters.*entry.real_member / kDegree;
    case Kind::kInteger: return parameters.*entry.integer_member;
    default: return 0.0;
  }
}

const Entry& known_entry(std::string_view name) {
  const Entry* entry = find_entry(name);
  if (entry == nullptr) {
    throw ParameterError("unknown parameter '" + std::string(name) + "'; known parameters: " + known_names());
  }
  return *entry;
}

// Checks and stores a number in the user unit of a numeric entry; `text` is the value as given,
// for messages.
void set_number(AutogyroParameters& parameters, const Entry& entry, double number, std::string_view text) {
  if (!in_range(entry, number)) refuse(entry.name, text, allowed_text(entry));
  if (entry.kind == Kind::kInteger) {
    if (number != std::floor(number)) refuse(entry.name, text, allowed_text(entry));
    parameters.*entry.integer_member = static_cast<int>(number);
  } else if (entry.kind == Kind::kDegrees) {
    parameters.*entry.real_member = number * kDegree;
  } else {
    parameters.*entry.real_member = number;
  }
}

}  // namespace

void set_parameter(AutogyroParameters& parameters, std::string_view name, std::string_view value) {
  const Entry* entry = &known_entry(name);
  switch (entry->kind) {
    case Kind::kInflow:
      if (value == "dynamic") parameters.inflow = InflowModel::kDynamicCarpenterFridovich;
      else if (value == "pitt_peters") parameters.inflow = InflowModel::kDynamicPittPeters;
      else refuse(name, value, allowed_text(*entry));
      return;
    case Kind::kAtmosphere:
      if (value == "constant") parameters.atmosphere = AtmosphereModel::kConstant;
      else if (value == "isa") parameters.atmosphere = AtmosphereModel::kIsa;
      else refuse(name, value, allowed_text(*entry));
      return;
    default:
      break;
  }
  double number = 0.0;
  const char* begin = value.data();
  const char* end = value.data() + value.size();
  auto [pointer, error] = std::from_chars(begin, end, number);
  if (error != std::errc() || pointer != end || value.empty()) {
    refuse(name, value, "a number in " + allowed_text(*entry));
  }
  set_number(parameters, *entry, number, value);
}

void set_parameter(AutogyroParameters& parameters, std::string_view name, double value) {
  const Entry& entry = known_entry(name);
  // The value as the TOML reader has always shown it in messages (17 digits).
  std::ostringstream text;
  text.precision(17);
  text << value;
  if (entry.kind == Kind::kInflow || entry.kind == Kind::kAtmosphere) refuse(name, text.str(), allowed_text(entry));
  set_number(parameters, entry, value, text.str());
}

double get_parameter(const AutogyroParameters& parameters, std::string_view name) {
  const Entry& entry = known_entry(name);
  if (entry.kind == Kind::kInflow || entry.kind == Kind::kAtmosphere) {
    throw ParameterError("parameter '" + std::string(name) + "' is a name (" + allowed_text(entry) + "), not a number");
  }
  return user_value(entry, parameters);
}

void validate(const AutogyroParameters& parameters) {
  for (const Entry& entry : kEntries) {
    if (entry.kind == Kind::kInflow || entry.kind == Kind::kAtmosphere) continue;
    const double value = user_value(entry, parameters);
    if (entry.lower_only_from_code && value == entry.lower) continue;
    if (!in_range(entry, value)) refuse(entry.name, format_number(value), allowed_text(entry));
  }
  if (!(parameters.rotor_radius > parameters.hub_radius)) {
    refuse("rotor_radius_m", format_number(parameters.rotor_radius),
           "a radius greater than hub_radius_m = " + format_number(parameters.hub_radius));
  }
}

void apply_assignments(AutogyroParameters& parameters, const std::vector<std::string>& assignments) {
  for (const std::string& assignment : assignments) {
    const auto equals = assignment.find('=');
    if (equals == std::string::npos || equals == 0) {
      throw ParameterError("parameter assignment '" + assignment + "' is not of the form name=value");
    }
    set_parameter(parameters, std::string_view(assignment).substr(0, equals),
                  std::string_view(assignment).substr(equals + 1));
  }
  validate(parameters);
}

const std::vector<ParameterInfo>& parameter_catalogue() {
  static const std::vector<ParameterInfo> catalogue = [] {
    std::vector<ParameterInfo> list;
    for (const Entry& entry : kEntries) list.push_back({entry.name, entry.description, allowed_text(entry)});
    return list;
  }();
  return catalogue;
}

std::string get_parameter_text(const AutogyroParameters& parameters, std::string_view name) {
  const Entry* entry = find_entry(name);
  if (entry == nullptr) throw ParameterError("unknown parameter '" + std::string(name) + "'");
  switch (entry->kind) {
    case Kind::kInflow:
      return parameters.inflow == InflowModel::kDynamicPittPeters ? "pitt_peters" : "dynamic";
    case Kind::kAtmosphere:
      return parameters.atmosphere == AtmosphereModel::kIsa ? "isa" : "constant";
    default:
      return format_number(user_value(*entry, parameters));
  }
}

double air_density_at(const AutogyroParameters& parameters, double altitude_m) {
  if (parameters.atmosphere == AtmosphereModel::kConstant) return parameters.air_density;
  const double base = std::max(1.0 - 2.25577e-5 * altitude_m, 0.05);
  return parameters.air_density * std::pow(base, 4.2559);
}

std::string parameters_fingerprint(const AutogyroParameters& parameters) {
  std::string text;
  for (const Entry& entry : kEntries) {
    text += entry.name;
    text += '=';
    if (entry.kind == Kind::kInflow || entry.kind == Kind::kAtmosphere) {
      text += get_parameter_text(parameters, entry.name);
    } else {
      char digits[32];
      std::snprintf(digits, sizeof digits, "%.17g", user_value(entry, parameters));
      text += digits;
    }
    text += ';';
  }
  return text;
}

}  // namespace autogyro::core
