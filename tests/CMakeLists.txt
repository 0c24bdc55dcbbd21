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

# One executable per module and tier: tests/<module>/*_test.cc (quick) and *_long_test.cc (long).
function(autogyro_add_module_tests module)
  file(GLOB all_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cc)
  file(GLOB long_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_long_test.cc)
  set(quick_tests ${all_tests})
  if(long_tests)
    list(REMOVE_ITEM quick_tests ${long_tests})
    autogyro_add_test(${module}_long_tests long SOURCES ${long_tests} LIBRARIES ${ARGN})
  endif()
  if(quick_tests)
    autogyro_add_test(${module}_tests quick SOURCES ${quick_tests} LIBRARIES ${ARGN})
  endif()
endfunction()

# The include arrows: every #include "<folder>/..." of the library folders against the dependency
# table of docs/architecture.md (cmake/check_includes.cmake reads the table from the document).
add_test(NAME IncludeArrows.FollowTheDependencyTable
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_includes.cmake)
# ... and the check itself: a fixture tree whose core/bad.h includes a jobs header against its table.
add_test(NAME IncludeArrows.AnArrowAgainstTheTableIsNamed
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/support/include_rules
                 -P ${PROJECT_SOURCE_DIR}/cmake/check_includes.cmake)
set_tests_properties(IncludeArrows.FollowTheDependencyTable IncludeArrows.AnArrowAgainstTheTableIsNamed PROPERTIES LABELS quick)
set_tests_properties(IncludeArrows.AnArrowAgainstTheTableIsNamed PROPERTIES
  PASS_REGULAR_EXPRESSION "core/bad\\.h: #include \"jobs/cli\\.h\": the arrow core -> jobs is not in the dependency table")

autogyro_add_module_tests(core autogyro_core)
autogyro_add_module_tests(storage autogyro_storage)
# The worker, MPI and wire tests drive the runner end to end through the autogyro CLI (jobs) and
# mpirun of the binary, so batch's test executables also link jobs and need the binary.
autogyro_add_module_tests(batch autogyro_batch autogyro_jobs)
autogyro_add_module_tests(optimize autogyro_optimize)
autogyro_add_module_tests(reports autogyro_reports)
autogyro_add_module_tests(jobs autogyro_jobs)
add_dependencies(jobs_tests autogyro)
add_dependencies(batch_long_tests autogyro)

# examples/read_results.py (Python's standard library only) against `autogyro export` on a small
# database the real binary builds: two 20 s flights, a few seconds.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME ReadResults.MatchesExport
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/examples/read_results_test.py
                   $<TARGET_FILE:autogyro> ${PROJECT_SOURCE_DIR}/examples/read_results.py
                   ${CMAKE_CURRENT_BINARY_DIR}/read-results-test)
  set_tests_properties(ReadResults.MatchesExport PROPERTIES LABELS quick)
endif()

# autogyro serve in a real browser (Debian's Chromium through Selenium and ChromeDriver): the
# dashboard's progress advancing without a reload while a worker inside the server flies a job, a
# job page, a campaign's live page, a comparison, no console errors. /usr/bin/python3 is the
# interpreter that sees Debian's python3-selenium; without it (or the browser) the test says why and
# is skipped (exit 77).
add_test(NAME Service.DashboardInARealBrowser
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/service/dashboard_browser_test.py
                 $<TARGET_FILE:autogyro> ${CMAKE_CURRENT_BINARY_DIR}/dashboard-browser-test)
set_tests_properties(Service.DashboardInARealBrowser PROPERTIES LABELS long SKIP_RETURN_CODE 77 TIMEOUT 600)
