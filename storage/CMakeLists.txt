# storage: the SQLite results store. Depends on SQLite only.
add_library(autogyro_storage database.cc results_store.cc regression_store.cc)
target_include_directories(autogyro_storage PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(autogyro_storage PUBLIC SQLite::SQLite3)
