# optimize: NLopt gain tuning. Depends on batch.
add_library(autogyro_optimize nlopt_bridge.cc sample_statistics.cc)
target_link_libraries(autogyro_optimize PUBLIC autogyro_batch NLopt::nlopt)
