# Benchmarks (Google Benchmark): every .cc here goes into one program.
# Run: build-test/bench/autogyro_bench  (or build/bench/... for a release build)
find_package(benchmark REQUIRED)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(autogyro_bench ${bench_sources})
target_link_libraries(autogyro_bench PRIVATE autogyro_core benchmark::benchmark benchmark::benchmark_main)
