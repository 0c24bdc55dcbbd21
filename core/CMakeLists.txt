# core: the plant, aerodynamics, tether, integrators and controllers. Depends on none of ours.
# Every .cc in this folder is part of the library.
file(GLOB core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(autogyro_core ${core_sources})
target_link_libraries(autogyro_core PUBLIC Eigen3::Eigen
  SUNDIALS::arkode SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)
