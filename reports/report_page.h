// The building blocks of a self-contained report page, for pages other than the job report of
// reports/html_report.h (e.g. the tuning-campaign page, reports/campaign_report.h): sections, tables
// that are also written as CSV beside the page, and gnuplot figures inlined as SVG. The page looks
// like the job report (the same style sheet) and, like it, has no script and no external resource.
//
// Files: tables are staged for csv_path_for(out_html, table.name) when added; write() draws the
// figures (parallel gnuplot processes), stages the page and puts the page and its tables in place
// together (storage/output_files.h: until then, and if anything fails, every earlier file stays
// whole). The caller plans the page (storage::OutputPlan::page) before building it. A figure gnuplot cannot draw becomes a message
// in its place and a warning in ReportFiles, not an error.
//
// Errors: storage::OutputRefused when a file cannot be written.
//
// Thread safety: one ReportPage per thread; different pages may be built concurrently.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "reports/csv.h"
#include "reports/gnuplot.h"
#include "reports/html_report.h"
#include "storage/output_files.h"

namespace autogyro::reports::page {

// Numbers for people (4 significant digits; NaN as an en dash, infinities as the sign).
std::string display(double value);
// A gnuplot string literal in single quotes (line breaks become spaces).
std::string gnuplot_quote(std::string_view text);
// "2026-12-13 23:10:11 UTC" for seconds since the UNIX epoch ("" if not finite).
std::string utc_time(double seconds_since_epoch);
// A JSON object's fields flattened to (dotted key, text) pairs; text that is not JSON gives
// ("(unparsed)", text).
std::vector<std::pair<std::string, std::string>> flatten_json_fields(const std::string& json_text);
// The settings every figure starts with (no enhanced text, light grid, key above the plot).
const std::string& plot_preamble();
// The page colours, by series index (cycling).
const char* colour(std::size_t index);
// The style sheet shared by every report page.
const std::string& style_sheet();

struct Table {
  std::string name;                           // the CSV file's table name: <stem>-<name>.csv
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows; // CSV cells (csv_number for numbers)
};

// The answer a page opens with: a one-line headline judged pass / warn / fail, then the numbers
// behind it (each an HTML fragment, already escaped), e.g. per-level deficits with intervals or
// the limits met or not. Rendered as <section id="verdict" class="verdict-block STATE"> ahead of
// every other section, whatever the order of the calls.
struct Verdict {
  enum class State { kPass, kWarn, kFail, kInfo };
  State state = State::kInfo;
  std::string headline;             // plain text (escaped when written)
  std::vector<std::string> points;  // HTML fragments, one list item each
};
const char* to_string(Verdict::State state);  // "pass", "warn", "fail", "info"

struct Plot {
  std::vector<Datablock> data;
  std::string commands;  // start with plot_preamble()
  int width_px = 640;
  int height_px = 380;
  std::string id;  // optional: the <figure>'s id is "figure-<id>"
};

class ReportPage {
 public:
  // @throws std::invalid_argument for an empty out_html.
  ReportPage(std::string out_html, int plot_threads = 0);

  // Sets the page's verdict block (the first thing on the page); a second call replaces it.
  // A verdict's points may be followed by a table: verdict_table() appends one to the block.
  void verdict(const Verdict& verdict);
  void verdict_table(const Table& table, const std::vector<std::vector<std::string>>& html_rows,
                     const std::vector<std::string>& html_header, const std::vector<std::string>& column_classes,
                     const std::string& caption);
  bool has_verdict() const { return !verdict_html_.empty(); }

  void begin_section(const std::string& id, const std::string& title);
  void end_section();
  void note(const std::string& text);           // escaped
  void warning(const std::string& text);        // escaped
  void raw_html(const std::string& html);       // as given: the caller escapes
  void begin_figures(bool small = false);  // small: the denser grid of many small figures
  void end_figures();
  // Stages the CSV; the HTML table shows html_rows (cells as HTML, already escaped) under
  // html_header; column_classes ("text" for left-aligned text columns) per column.
  void table(const Table& table, const std::vector<std::vector<std::string>>& html_rows,
             const std::vector<std::string>& html_header, const std::vector<std::string>& column_classes,
             const std::string& caption);
  void figure(Plot plot, const std::string& caption);

  // Draws the figures and writes the page. Call once.
  ReportFiles write(const std::string& title, const std::string& subtitle, const std::string& footer);

 private:
  std::string out_html_;
  int plot_threads_ = 0;
  std::string body_;
  std::string table_html(const Table& table, const std::vector<std::vector<std::string>>& html_rows,
                         const std::vector<std::string>& html_header, const std::vector<std::string>& column_classes,
                         const std::string& caption);

  std::string verdict_html_;        // the verdict block's head (headline and points)
  std::string verdict_html_state_;  // its State as text
  std::string verdict_tables_;      // tables appended to the verdict block
  std::vector<std::pair<std::string, std::string>> navigation_;
  std::vector<std::pair<Plot, std::string>> plots_;  // (plot, caption)
  ReportFiles files_;
  storage::OutputFiles outputs_;  // the tables and the page, put in place by write()
  int figure_number_ = 0;
  int table_number_ = 0;
};

}  // namespace autogyro::reports::page
