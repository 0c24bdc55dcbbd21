# storage: the SQLite results file, one concern per file: database (connection, statements,
# transactions), schema (the SQL of each version), file_checks, results_store (jobs, the run queue,
# results), equilibrium_cache, campaign_store, results_reader, series_codec, series_names (legacy channel names), regression_store, digest
# (SHA-256 of spec texts and cache keys), and output_files: the one writer of every other file the program writes. Depends on SQLite and OpenSSL's digest only.
add_library(autogyro_storage campaign_store.cc database.cc digest.cc equilibrium_cache.cc file_checks.cc output_files.cc regression_store.cc results_reader.cc
  results_store.cc schema.cc series_codec.cc series_names.cc)
target_include_directories(autogyro_storage PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(autogyro_storage PUBLIC SQLite::SQLite3 PRIVATE OpenSSL::Crypto)
