# Benchmarks (Google Benchmark): every .cc here goes into one program.
# Run: build-test/bench/autogyro_bench  (or build/bench/... for a release build); bench/README.md.
find_package(benchmark REQUIRED)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(autogyro_bench ${bench_sources})
target_compile_definitions(autogyro_bench PRIVATE AUTOGYRO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(autogyro_bench PRIVATE autogyro_core autogyro_jobs benchmark::benchmark benchmark::benchmark_main)
