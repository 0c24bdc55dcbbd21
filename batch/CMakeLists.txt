# batch: sampling, seeds and the OpenMP run executor. Depends on core and storage, never on jobs.
add_library(autogyro_batch
  batch_executor.cc
)
target_link_libraries(autogyro_batch PUBLIC autogyro_core autogyro_storage OpenMP::OpenMP_CXX)
