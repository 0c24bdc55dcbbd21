// Physical and numerical parameters of the tethered dual-rotor autogyro (model.md section 2.2).
//
// Units: SI inside, angles in radians. A person names and sets parameters through the registry
// below, whose names carry their unit ("chord_m", "blade_pitch_deg"); degrees are converted to
// radians at that edge and nowhere else.
//
// Thread safety: AutogyroParameters is a plain value; copies may be used from any thread. The
// registry functions are stateless and thread-safe.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace autogyro::core {

// Which dynamic-inflow apparent-mass constant to use (model.md 2.5).
enum class InflowModel {
  kDynamicCarpenterFridovich,  // M = 8/(3*pi), the default
  kDynamicPittPeters,          // M = 128/(75*pi)
};

// How air density is taken (model.md 2.2).
enum class AtmosphereModel {
  kConstant,  // rho = air_density
  kIsa,       // rho = air_density * (1 - 2.25577e-5 z)^4.2559, z the vehicle altitude
};

struct AutogyroParameters {
  // Masses [kg]
  double frame_mass = 13.6056;  // m_f: point mass at C plus slender rod A-B
  double hub_mass = 1.0;        // m_h: one per rotor, a disc of radius hub_radius
  double blade_mass = 2.5418;   // m_b: one blade, uniform slender rod
  // Geometry [m]
  double hub_separation = 8.13;  // l: distance hub A to hub B, C midway
  double hub_radius = 0.0762;    // r_h: hub radius = flap-hinge offset
  double mast_height = 0.03048;  // d: hub plane above the frame axis along z_F
  double rotor_radius = 3.048;   // R: tip radius
  int elements_per_blade = 10;   // N_e: blade elements, uniform, at midpoints
  // Blade section
  double chord = 0.06;                  // c [m]
  double blade_pitch = 0.0698131700797731648;  // theta_bp [rad] (4 deg), no twist
  double lift_slope = 5.73;             // a [1/rad]
  double drag_coefficient_0 = 0.0087;   // delta(alpha) = d0 + d1 |alpha| + d2 alpha^2
  double drag_coefficient_1 = -0.0216;
  double drag_coefficient_2 = 0.400;
  double stall_angle = 0.20943951023931953;        // alpha_s [rad] (12 deg)
  double stall_blend_width = 0.017453292519943295;  // Delta [rad] (1 deg)
  double flat_plate_drag_max = 2.0;                 // C_Dmax of the post-stall flat plate
  double tip_loss_factor = 1.0;                     // B: elements with r > B R carry no lift (1 = off)
  // Air
  double air_density = 1.225;  // rho at the ground [kg/m^3]
  AtmosphereModel atmosphere = AtmosphereModel::kConstant;
  InflowModel inflow = InflowModel::kDynamicCarpenterFridovich;
  double gravity = 9.81;  // g [m/s^2]
  // Tether
  double tether_length = 1000.0;           // L_t, unstretched [m]
  double tether_mass_per_length = 0.01;    // mu_t [kg/m]
  double tether_axial_stiffness = 4.0e5;   // EA [N]
  double tether_diameter = 0.004;          // d_t [m]: the air load's reference width
  // Air load on the tether (core/tether_drag.h): normal drag rho/2 C_n d_t |v_n| v_n and tangential
  // rho/2 C_t pi d_t |v_t| v_t per stretched metre in the mean wind. Both 0 (the default): the
  // seed's elastic catenary, bit for bit.
  double tether_drag_coefficient = 0.0;             // C_n [-], [0, 3]
  double tether_tangential_drag_coefficient = 0.0;  // C_t [-], [0, 1]
};

// Thrown for any invalid parameter; what() names the parameter, the value and what is allowed.
class ParameterError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Air density at altitude z [kg/m^3]: air_density, or ISA from it at the ground
// (AtmosphereModel). Pure.
double air_density_at(const AutogyroParameters& parameters, double altitude_m);

// Checks every parameter and the cross-conditions (R > r_h, ...).
// @throws ParameterError naming the first offending parameter.
void validate(const AutogyroParameters& parameters);

// Sets one parameter from its user-facing name and text value, e.g. ("chord_m", "0.3048") or
// ("blade_pitch_deg", "3"). Does not run the cross-checks; call validate() after all sets.
// @throws ParameterError for an unknown name, a value that does not parse, or one out of range.
void set_parameter(AutogyroParameters& parameters, std::string_view name, std::string_view value);

// The same for a number in the parameter's user unit (degrees for *_deg names), e.g.
// ("chord_m", 0.3048): set exactly, with no text in between. Named choices (inflow_model,
// atmosphere) are refused here: set them by name with the text overload.
// @throws ParameterError for an unknown name, a choice parameter, or a value out of range.
void set_parameter(AutogyroParameters& parameters, std::string_view name, double value);

// Applies "name=value" assignments in order (the CLI's repeatable --set), then validate().
// @throws ParameterError as set_parameter() and validate().
void apply_assignments(AutogyroParameters& parameters, const std::vector<std::string>& assignments);

// Description of one user-settable parameter, for --help texts, spec validation and reports.
struct ParameterInfo {
  std::string name;         // user-facing name with unit suffix
  std::string description;  // one line
  std::string allowed;      // human-readable allowed range or set
};
const std::vector<ParameterInfo>& parameter_catalogue();

// The user-facing value of a parameter as text (degrees for *_deg names).
// @throws ParameterError for an unknown name.
std::string get_parameter_text(const AutogyroParameters& parameters, std::string_view name);

// The user-facing value of a numeric parameter (degrees for *_deg names).
// @throws ParameterError for an unknown name or a choice parameter.
double get_parameter(const AutogyroParameters& parameters, std::string_view name);

// A canonical text of every parameter ("name=value;" in catalogue order, full precision): equal
// for equal parameter sets, used as a cache key and stored with results.
std::string parameters_fingerprint(const AutogyroParameters& parameters);

}  // namespace autogyro::core
