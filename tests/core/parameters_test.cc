#include "core/parameters.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace autogyro::core {
namespace {

std::string error_of(std::vector<std::string> assignments) {
  AutogyroParameters parameters;
  try {
    apply_assignments(parameters, assignments);
  } catch (const ParameterError& error) {
    return error.what();
  }
  return "";
}

TEST(Parameters, DefaultsMatchTheSeedTable) {
  const AutogyroParameters parameters;
  EXPECT_DOUBLE_EQ(parameters.frame_mass, 13.6056);
  EXPECT_DOUBLE_EQ(parameters.hub_mass, 1.0);
  EXPECT_DOUBLE_EQ(parameters.blade_mass, 2.5418);
  EXPECT_DOUBLE_EQ(parameters.hub_separation, 8.13);
  EXPECT_DOUBLE_EQ(parameters.hub_radius, 0.0762);
  EXPECT_DOUBLE_EQ(parameters.mast_height, 0.03048);
  EXPECT_DOUBLE_EQ(parameters.rotor_radius, 3.048);
  EXPECT_EQ(parameters.elements_per_blade, 10);
  EXPECT_DOUBLE_EQ(parameters.tether_length, 1000.0);
  EXPECT_NEAR(parameters.blade_pitch, 4.0 * std::numbers::pi / 180.0, 1e-15);
  EXPECT_NO_THROW(validate(parameters));
}

TEST(Parameters, SetConvertsDegreesAtTheEdge) {
  AutogyroParameters parameters;
  apply_assignments(parameters, {"chord_m=0.3048", "blade_pitch_deg=3", "elements_per_blade=20"});
  EXPECT_DOUBLE_EQ(parameters.chord, 0.3048);
  EXPECT_NEAR(parameters.blade_pitch, 3.0 * std::numbers::pi / 180.0, 1e-15);
  EXPECT_EQ(parameters.elements_per_blade, 20);
  EXPECT_EQ(get_parameter_text(parameters, "blade_pitch_deg"), "3");
}

TEST(Parameters, ChoicesAreSetByName) {
  AutogyroParameters parameters;
  apply_assignments(parameters, {"inflow_model=pitt_peters", "atmosphere=isa"});
  EXPECT_EQ(parameters.inflow, InflowModel::kDynamicPittPeters);
  EXPECT_EQ(parameters.atmosphere, AtmosphereModel::kIsa);
  EXPECT_NE(error_of({"inflow_model=vortex"}).find("one of: dynamic, pitt_peters"), std::string::npos);
}

TEST(Parameters, RefusalsNameTheParameterTheValueAndTheRange) {
  const std::string negative_mass = error_of({"frame_mass_kg=-1"});
  EXPECT_NE(negative_mass.find("frame_mass_kg"), std::string::npos) << negative_mass;
  EXPECT_NE(negative_mass.find("-1"), std::string::npos) << negative_mass;
  EXPECT_NE(negative_mass.find("(0, inf)"), std::string::npos) << negative_mass;

  EXPECT_NE(error_of({"elements_per_blade=0"}).find("[1, 200]"), std::string::npos);
  EXPECT_NE(error_of({"elements_per_blade=2.5"}).find("whole number"), std::string::npos);
  EXPECT_NE(error_of({"tether_axial_stiffness_n=0"}).find("tether_axial_stiffness_n"), std::string::npos);
  EXPECT_NE(error_of({"air_density_kg_m3=0"}).find("air_density_kg_m3"), std::string::npos);
  EXPECT_NE(error_of({"tether_length_m=abc"}).find("a number"), std::string::npos);
  EXPECT_NE(error_of({"chord_m=nan"}).find("chord_m"), std::string::npos);
  EXPECT_NE(error_of({"rotor_span=3"}).find("unknown parameter 'rotor_span'"), std::string::npos);
  EXPECT_NE(error_of({"chord_m"}).find("name=value"), std::string::npos);
}

TEST(Parameters, RotorRadiusMustExceedHubRadius) {
  const std::string message = error_of({"rotor_radius_m=0.05"});
  EXPECT_NE(message.find("rotor_radius_m"), std::string::npos) << message;
  EXPECT_NE(message.find("hub_radius_m"), std::string::npos) << message;
}

TEST(Parameters, CatalogueListsEveryNameOnce) {
  const auto& catalogue = parameter_catalogue();
  EXPECT_GE(catalogue.size(), 25u);
  AutogyroParameters parameters;
  for (const ParameterInfo& info : catalogue) {
    const std::string text = get_parameter_text(parameters, info.name);
    EXPECT_NO_THROW(set_parameter(parameters, info.name, text)) << info.name << "=" << text;
  }
}

}  // namespace
}  // namespace autogyro::core
