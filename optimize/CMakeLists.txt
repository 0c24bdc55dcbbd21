# optimize: NLopt gain tuning. Depends on batch, core and storage.
add_library(autogyro_optimize nlopt_bridge.cc sample_statistics.cc tuning_options.cc)
target_include_directories(autogyro_optimize PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(autogyro_optimize PUBLIC autogyro_batch autogyro_core autogyro_storage NLopt::nlopt)
