# batch: the job runner: seeds, run execution, the OpenMP run executor, the worker loop (claim ->
# execute -> store), the MPI worker and its wire format, and the campaign flight runners (threads
# and MPI ranks). Depends on core and storage, never on jobs.
add_library(autogyro_batch
  batch_executor.cc
  progress.cc
  run_execution.cc
  worker.cc
  worker_support.cc
  mpi_session.cc
  mpi_worker.cc
  wire_format.cc
  flight_runner.cc
  maximum_archive.cc
  mpi_flight_runner.cc
)
target_include_directories(autogyro_batch PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(autogyro_batch PUBLIC autogyro_core autogyro_storage OpenMP::OpenMP_CXX MPI::MPI_CXX
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json)
