# Test suites, run through CTest. Two tiers, selected by label:
#   quick: unit and property tests, seconds in all      (ctest -L quick)
#   long:  physics runs over simulated minutes           (ctest -L long)
find_package(GTest 1.12 REQUIRED)
include(GoogleTest)

# autogyro_add_test(<target> <tier> SOURCES ... LIBRARIES ...)
function(autogyro_add_test target tier)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES" ${ARGN})
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_LIBRARIES} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE AUTOGYRO_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                               AUTOGYRO_BINARY_DIR="${CMAKE_BINARY_DIR}")
  gtest_discover_tests(${target} PROPERTIES LABELS ${tier} DISCOVERY_TIMEOUT 60)
endfunction()

autogyro_add_test(core_tests quick SOURCES core/parameters_test.cc LIBRARIES autogyro_core)
autogyro_add_test(storage_tests quick SOURCES storage/database_test.cc LIBRARIES autogyro_storage)
autogyro_add_test(batch_tests quick SOURCES batch/seeds_test.cc LIBRARIES autogyro_batch)
autogyro_add_test(optimize_tests quick SOURCES optimize/nlopt_bridge_test.cc LIBRARIES autogyro_optimize)
autogyro_add_test(reports_tests quick SOURCES reports/gnuplot_test.cc LIBRARIES autogyro_reports)
autogyro_add_test(jobs_tests quick SOURCES jobs/cli_test.cc LIBRARIES autogyro_jobs)
add_dependencies(jobs_tests autogyro)
