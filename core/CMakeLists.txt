# core: the plant, aerodynamics, tether, integrators and controllers. Depends on none of ours.
add_library(autogyro_core
  parameters.cc
)
target_link_libraries(autogyro_core PUBLIC Eigen3::Eigen
  SUNDIALS::arkode SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)
