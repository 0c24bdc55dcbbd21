# core: the plant, aerodynamics, tether, integrators and controllers. Depends on none of ours.
add_library(autogyro_core
  adaptive_estimator.cc
  altitude_maximum.cc
  autogyro_model.cc
  braking_controller.cc
  closed_loop.cc
  equilibrium.cc
  integrator.cc
  model_cache.cc
  node_patch.cc
  outputs.cc
  parameters.cc
  periodic_blade.cc
  pitch_supervisor.cc
  plant.cc
  reduced_order_model.cc
  rotor_load_table.cc
  run_metrics.cc
  scenario_keys.cc
  simulation.cc
  statistics.cc
  tether.cc
  tether_drag.cc
  tracking_map.cc
  tracking_supervisor.cc
  trim.cc
  turbulent_wind.cc
)
target_include_directories(autogyro_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(autogyro_core PUBLIC Eigen3::Eigen
  SUNDIALS::arkode SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)
# Boost.Math (header-only here) for the distributions of core/statistics.
target_link_libraries(autogyro_core PRIVATE Boost::headers)
