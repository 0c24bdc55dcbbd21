# jobs: job specs, the CLI, provenance and the service. Depends on everything it drives.
add_library(autogyro_jobs
  cli.cc
  cli_checks.cc
  job_spec.cc
  toml_reader.cc
  scenario_file.cc
  simulate_command.cc
  replay_command.cc
  regress_suite.cc
  regress_compare.cc
  regress_command.cc
  report_command.cc
  compare_command.cc
  equilibrium_command.cc
  provenance.cc
  service_commands.cc
  job_status.cc
  export_command.cc
  campaign_spec.cc
  tune_campaign.cc
  tune_command.cc
  results_service.cc
  serve_command.cc
  ${AUTOGYRO_GENERATED_DIR}/build_info.cc
)
target_include_directories(autogyro_jobs PUBLIC ${PROJECT_SOURCE_DIR})
add_dependencies(autogyro_jobs autogyro_build_info)
set_source_files_properties(${AUTOGYRO_GENERATED_DIR}/build_info.cc PROPERTIES GENERATED TRUE)
target_link_libraries(autogyro_jobs PUBLIC
  autogyro_core autogyro_storage autogyro_batch autogyro_optimize autogyro_reports
  tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt MPI::MPI_CXX OpenMP::OpenMP_CXX OpenSSL::Crypto
  PkgConfig::HTTPLIB)

add_executable(autogyro main.cc)
target_link_libraries(autogyro PRIVATE autogyro_jobs)
