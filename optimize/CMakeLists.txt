# optimize: the tuning layer: typed tuning options, the campaign loop and its summary, the NLopt
# bridge, sample statistics. Depends on batch, core and storage.
add_library(autogyro_optimize campaign.cc nlopt_bridge.cc sample_statistics.cc tuning_options.cc)
target_include_directories(autogyro_optimize PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(autogyro_optimize PUBLIC autogyro_batch autogyro_core autogyro_storage NLopt::nlopt)
target_link_libraries(autogyro_optimize PRIVATE fmt::fmt nlohmann_json::nlohmann_json)
