# reports: statistics, gnuplot SVG figures and self-contained HTML. Depends on storage.
add_library(autogyro_reports gnuplot.cc statistics.cc html_report.cc report_page.cc regression_report.cc comparison.cc)
target_link_libraries(autogyro_reports PUBLIC autogyro_storage PRIVATE fmt::fmt nlohmann_json::nlohmann_json)
