cmake_minimum_required(VERSION 3.25)
project(autogyro VERSION 0.1.0 DESCRIPTION "Batch Monte Carlo and optimisation for tethered multirotor autogyros" LANGUAGES CXX)

# ---- Options -------------------------------------------------------------------------------------
option(AUTOGYRO_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(AUTOGYRO_BUILD_TESTS "Build the GoogleTest suites" ON)
option(AUTOGYRO_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
if(DEFINED ENV{CI} AND "$ENV{CI}" STREQUAL "true")
  set(AUTOGYRO_WERROR ON CACHE BOOL "" FORCE)
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Release: optimised, asserts off.  Test: same optimisation, asserts kept on (the test build).
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -march=x86-64-v2 -DNDEBUG")
set(CMAKE_CXX_FLAGS_TEST "-O3 -march=x86-64-v2 -g")
set(CMAKE_EXE_LINKER_FLAGS_TEST "")
set(CMAKE_SHARED_LINKER_FLAGS_TEST "")

add_compile_options(-Wall -Wextra -Wpedantic)
if(AUTOGYRO_WERROR)
  add_compile_options(-Werror)
endif()

# ---- Dependencies (all Debian 12 packages; see scripts/install-deps) -----------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED COMPONENTS arkode cvode nvecserial sunmatrixdense sunlinsoldense)
find_package(NLopt 2.7 CONFIG REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(MPI REQUIRED COMPONENTS CXX)
find_package(OpenSSL REQUIRED)  # SHA-256 of job specs
find_package(Boost 1.74 REQUIRED)  # Boost.Math distributions (core/statistics), header-only
find_program(GNUPLOT_EXECUTABLE gnuplot REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # autogyro serve (Debian libcpp-httplib-dev)

# ---- Build provenance (git commit), regenerated on every build, rewritten only when it changes ---
set(AUTOGYRO_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
add_custom_target(autogyro_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${AUTOGYRO_GENERATED_DIR}/build_info.cc
          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/write_build_info.cmake
  BYPRODUCTS ${AUTOGYRO_GENERATED_DIR}/build_info.cc
  COMMENT "Recording git commit")

# ---- Libraries: one per folder; dependency direction is explicit here ----------------------------
#   core      -> (Eigen, SUNDIALS, Boost.Math) none of ours
#   storage   -> (SQLite)                   none of ours
#   batch     -> core, storage (OpenMP, MPI)
#   optimize  -> batch, core, storage (NLopt)
#   reports   -> storage, core, optimize (gnuplot at run time)
#   jobs      -> core, storage, batch, optimize, reports (toml++, CLI11, json, fmt, MPI, cpp-httplib)
#   autogyro  -> jobs
# Each library puts the repository root on its PUBLIC include path (headers are included as
# "<folder>/<file>.h"); the arrows above are the target_link_libraries of each folder and the
# dependency table of docs/architecture.md, which a quick-tier test checks every include against.
add_subdirectory(core)
add_subdirectory(storage)
add_subdirectory(batch)
add_subdirectory(optimize)
add_subdirectory(reports)
add_subdirectory(jobs)

if(AUTOGYRO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(AUTOGYRO_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
