# reports: statistics, gnuplot SVG figures and self-contained HTML. Depends on storage.
add_library(autogyro_reports gnuplot.cc)
target_link_libraries(autogyro_reports PUBLIC autogyro_storage)
