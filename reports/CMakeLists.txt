# reports: statistics, gnuplot SVG figures and self-contained HTML. Depends on storage, core and
# optimize.
# The job page: html_report.cc assembles the sections of job_page_*.cc (job_page.h: what they share).
add_library(autogyro_reports campaign_report.cc dashboard_page.cc csv.cc gnuplot.cc statistics.cc html_report.cc job_page_laws.cc
  job_page_provenance.cc job_page_run.cc job_page_runs.cc job_page_sensitivity.cc job_page_side_by_side.cc
  job_page_statistics.cc job_page_verdict.cc report_page.cc regression_report.cc comparison.cc job_comparison.cc law_notes.cc failure_reasons.cc)
target_include_directories(autogyro_reports PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(autogyro_reports PUBLIC autogyro_storage autogyro_core autogyro_optimize
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus)
