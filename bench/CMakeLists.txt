# Benchmarks (Google Benchmark). Run: build/bench/autogyro_bench
find_package(benchmark REQUIRED)
add_executable(autogyro_bench parameters_bench.cc)
target_link_libraries(autogyro_bench PRIVATE autogyro_core benchmark::benchmark benchmark::benchmark_main)
