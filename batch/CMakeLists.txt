# batch: sampling, seeds and the OpenMP run executor. Depends on core and storage.
add_library(autogyro_batch INTERFACE)
target_link_libraries(autogyro_batch INTERFACE autogyro_core autogyro_storage OpenMP::OpenMP_CXX)
