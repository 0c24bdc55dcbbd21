#include "reports/report_page.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

#include "storage/results_store.h"

namespace autogyro::reports::page {
namespace {

namespace fs = std::filesystem;

constexpr const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};

const char* const kStyle = R"css(
:root { color-scheme: light; }
* { box-sizing: border-box; }
body { margin: 0; background: #f4f5f7; color: #1d232b; line-height: 1.45;
  font-family: "DejaVu Sans", "Liberation Sans", Arial, Helvetica, sans-serif; font-size: 15px; }
header { background: #1f3b57; color: #fff; padding: 1.2rem 2rem; }
header h1 { margin: 0 0 0.25rem; font-size: 1.5rem; font-weight: 600; }
header p { margin: 0; opacity: 0.9; }
nav { background: #fff; border-bottom: 1px solid #d5d9df; padding: 0.5rem 2rem; font-size: 0.9rem;
  display: flex; flex-wrap: wrap; gap: 0.25rem 1.1rem; }
nav a { color: #1f5f99; text-decoration: none; white-space: nowrap; }
main { max-width: 1400px; margin: 0 auto; padding: 0.5rem 2rem 3rem; }
section { background: #fff; border: 1px solid #d5d9df; border-radius: 8px; padding: 0.8rem 1.4rem 1.1rem; margin: 1.1rem 0; }
h2 { font-size: 1.25rem; margin: 0.3rem 0 0.8rem; color: #1f3b57; border-bottom: 2px solid #e4e8ee; padding-bottom: 0.3rem; }
h3 { font-size: 1.05rem; margin: 1.2rem 0 0.5rem; color: #2b3e52; }
.table-wrap { overflow-x: auto; }
table { border-collapse: collapse; font-size: 0.86rem; font-variant-numeric: tabular-nums; margin: 0.3rem 0; }
caption { caption-side: top; text-align: left; font-size: 0.85rem; color: #4a5562; padding: 0.2rem 0 0.4rem; }
th, td { padding: 0.28rem 0.6rem; border-bottom: 1px solid #e6e9ed; text-align: right; vertical-align: top; }
th { background: #eef1f5; font-weight: 600; white-space: nowrap; }
tbody tr:nth-child(even) { background: #fafbfc; }
td:not(.text) { white-space: nowrap; }
.text { text-align: left; }
td.params { font-size: 0.74rem; color: #3d4853; }
td.params .kv { white-space: nowrap; }
td .name { display: block; font-weight: 600; }
.ci { display: block; color: #5d6773; font-size: 0.76rem; white-space: nowrap; }
.rho { padding: 0.05rem 0.35rem; border-radius: 3px; }
code { font-family: "DejaVu Sans Mono", "Liberation Mono", monospace; font-size: 0.8rem; }
code.small { font-size: 0.72rem; color: #3d4853; word-break: break-all; }
code.command { font-size: 0.74rem; word-break: break-all; }
td.command { min-width: 22rem; }
pre.spec { background: #f3f4f6; border: 1px solid #e1e4e8; border-radius: 5px; padding: 0.7rem; max-height: 30rem;
  overflow: auto; font-size: 0.78rem; }
.figures { display: grid; grid-template-columns: repeat(auto-fill, minmax(520px, 1fr)); gap: 1rem; margin: 0.6rem 0; }
.figures.small { grid-template-columns: repeat(auto-fill, minmax(380px, 1fr)); }
figure { margin: 0; border: 1px solid #e3e6ea; border-radius: 6px; padding: 0.4rem 0.5rem 0.5rem; background: #fff; }
figure svg { display: block; width: 100%; height: auto; }
figcaption { font-size: 0.83rem; color: #39434e; margin-top: 0.25rem; }
.note { color: #5d6773; font-size: 0.86rem; }
.csv { font-size: 0.8rem; margin: 0.2rem 0 0.8rem; }
.csv a { color: #1f5f99; }
.warning { background: #fff5e6; border-left: 4px solid #e89a1c; padding: 0.5rem 0.8rem; }
.plot-error { background: #fdecec; border-left: 4px solid #c62828; padding: 0.8rem; font-size: 0.85rem; }
footer { color: #6b7480; font-size: 0.8rem; text-align: center; padding: 1rem; }
@media print { body { background: #fff; } section { break-inside: avoid; border: none; } nav { display: none; } }
.verdict { font-weight: 700; } .big { font-size: 1.6rem; }
.pass { color: #1b7a35; } .diff { color: #b35c00; } .fail { color: #b3261e; }
section.verdict-block { border-left: 6px solid #777; padding: 0.4rem 1rem; background: #f6f7f9; }
section.verdict-block.pass { border-color: #1b7a35; } section.verdict-block.warn { border-color: #b35c00; }
section.verdict-block.fail { border-color: #b3261e; } section.verdict-block > * { color: #1a1a1a; }
section.verdict-block .headline { font-size: 1.25rem; font-weight: 700; margin: 0.3rem 0; }
section.verdict-block.pass .headline { color: #1b7a35; } section.verdict-block.warn .headline { color: #b35c00; }
section.verdict-block.fail .headline { color: #b3261e; }
section.verdict-block ul { margin: 0.3rem 0 0.5rem 1.2rem; padding: 0; }
)css";


void flatten(const nlohmann::json& value, const std::string& prefix, std::vector<std::pair<std::string, std::string>>& out) {
  if (value.is_object()) {
    for (const auto& [key, item] : value.items()) flatten(item, prefix.empty() ? key : prefix + "." + key, out);
  } else if (value.is_string()) {
    out.emplace_back(prefix, value.get<std::string>());
  } else {
    out.emplace_back(prefix, value.dump());
  }
}

}  // namespace

std::string display(double value) {
  if (std::isnan(value)) return "\u2013";
  if (std::isinf(value)) return value > 0 ? "\u221e" : "\u2212\u221e";
  if (value == 0.0) return "0";
  const double magnitude = std::fabs(value);
  if (magnitude >= 1e-3 && magnitude < 1e7) {
    const int digits = std::max(0, 3 - static_cast<int>(std::floor(std::log10(magnitude))));
    return fmt::format("{:.{}f}", value, digits);
  }
  return fmt::format("{:.3e}", value);
}

std::string gnuplot_quote(std::string_view text) {
  std::string quoted = "'";
  for (char c : text) {
    if (c == '\'') quoted += "''";
    else if (c == '\n' || c == '\r') quoted += ' ';
    else quoted += c;
  }
  return quoted + "'";
}

std::string utc_time(double seconds_since_epoch) {
  if (!std::isfinite(seconds_since_epoch)) return "";
  const auto seconds = static_cast<std::time_t>(std::floor(seconds_since_epoch));
  std::tm parts{};
  gmtime_r(&seconds, &parts);
  char text[64];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S UTC", &parts);
  return text;
}

std::vector<std::pair<std::string, std::string>> flatten_json_fields(const std::string& json_text) {
  std::vector<std::pair<std::string, std::string>> fields;
  if (json_text.empty()) return fields;
  const nlohmann::json parsed = nlohmann::json::parse(json_text, nullptr, false);
  if (parsed.is_discarded()) {
    fields.emplace_back("(unparsed)", json_text);
  } else if (parsed.is_object()) {
    flatten(parsed, "", fields);
  } else {
    fields.emplace_back("(value)", parsed.dump());
  }
  return fields;
}

const std::string& plot_preamble() {
  static const std::string preamble =
      "set termoption noenhanced\n"
      "set border 3 lc rgb '#444444'\n"
      "set tics nomirror\n"
      "set grid lc rgb '#e3e3e3' lt 1\n"
      "set key outside top center horizontal nobox samplen 2.5 spacing 1.1\n"
      "set style line 101 lc rgb '#444444'\n";
  return preamble;
}

const char* colour(std::size_t index) { return kColours[index % std::size(kColours)]; }

const std::string& style_sheet() {
  static const std::string style = kStyle;
  return style;
}

ReportPage::ReportPage(std::string out_html, int plot_threads) : out_html_(std::move(out_html)), plot_threads_(plot_threads) {
  if (out_html_.empty()) throw std::invalid_argument("no output file given for the report page");
}

void ReportPage::begin_section(const std::string& id, const std::string& title) {
  navigation_.emplace_back(id, title);
  body_ += "<section id=\"" + html_escape(id) + "\">\n<h2>" + html_escape(title) + "</h2>\n";
}

void ReportPage::end_section() { body_ += "</section>\n"; }
void ReportPage::note(const std::string& text) { body_ += "<p class=\"note\">" + html_escape(text) + "</p>\n"; }
void ReportPage::warning(const std::string& text) { body_ += "<p class=\"warning\">" + html_escape(text) + "</p>\n"; }
void ReportPage::raw_html(const std::string& html) { body_ += html; }
void ReportPage::begin_figures(bool small) { body_ += small ? "<div class=\"figures small\">\n" : "<div class=\"figures\">\n"; }
void ReportPage::end_figures() { body_ += "</div>\n"; }

const char* to_string(Verdict::State state) {
  switch (state) {
    case Verdict::State::kPass: return "pass";
    case Verdict::State::kWarn: return "warn";
    case Verdict::State::kFail: return "fail";
    case Verdict::State::kInfo: break;
  }
  return "info";
}

void ReportPage::verdict(const Verdict& verdict) {
  verdict_html_ = fmt::format("<p class=\"headline\">{}</p>\n", html_escape(verdict.headline));
  verdict_html_state_ = to_string(verdict.state);
  if (!verdict.points.empty()) {
    verdict_html_ += "<ul>\n";
    for (const std::string& point : verdict.points) verdict_html_ += "<li>" + point + "</li>\n";
    verdict_html_ += "</ul>\n";
  }
}

void ReportPage::verdict_table(const Table& table, const std::vector<std::vector<std::string>>& html_rows,
                               const std::vector<std::string>& html_header, const std::vector<std::string>& column_classes,
                               const std::string& caption) {
  verdict_tables_ += table_html(table, html_rows, html_header, column_classes, caption);
}

void ReportPage::table(const Table& table, const std::vector<std::vector<std::string>>& html_rows,
                       const std::vector<std::string>& html_header, const std::vector<std::string>& column_classes,
                       const std::string& caption) {
  body_ += table_html(table, html_rows, html_header, column_classes, caption);
}

std::string ReportPage::table_html(const Table& table, const std::vector<std::vector<std::string>>& html_rows,
                                   const std::vector<std::string>& html_header, const std::vector<std::string>& column_classes,
                                   const std::string& caption) {
  std::string html;
  std::string csv = csv_row(table.columns);
  for (const auto& row : table.rows) csv += csv_row(row);
  const std::string path = csv_path_for(out_html_, table.name);
  outputs_.add_text("the page's table", path, csv);
  files_.csv_paths.push_back(path);

  ++table_number_;
  html += fmt::format("<div class=\"table-wrap\"><table data-table=\"{}\">\n<caption>Table {}. {}</caption>\n<thead><tr>",
                       html_escape(table.name), table_number_, html_escape(caption));
  auto class_attribute = [&](std::size_t column) {
    return column < column_classes.size() && !column_classes[column].empty() ? fmt::format(" class=\"{}\"", column_classes[column])
                                                                               : std::string();
  };
  for (std::size_t k = 0; k < html_header.size(); ++k) html += fmt::format("<th{}>{}</th>", class_attribute(k), html_header[k]);
  html += "</tr></thead>\n<tbody>\n";
  for (const auto& row : html_rows) {
    html += "<tr>";
    for (std::size_t k = 0; k < row.size(); ++k) html += fmt::format("<td{}>{}</td>", class_attribute(k), row[k]);
    html += "</tr>\n";
  }
  html += "</tbody></table></div>\n";
  const std::string file = fs::path(path).filename().string();
  html += fmt::format("<p class=\"csv\">Table as CSV: <a href=\"{0}\">{0}</a></p>\n", html_escape(file));
  return html;
}

void ReportPage::figure(Plot plot, const std::string& caption) {
  ++figure_number_;
  const std::string id = plot.id.empty() ? std::string() : fmt::format(" id=\"figure-{}\"", html_escape(plot.id));
  body_ += fmt::format("<figure{}>\n<!--autogyro-figure-{}-->\n<figcaption><b>Figure {}.</b> {}</figcaption>\n</figure>\n",
                       id, plots_.size(), figure_number_, html_escape(caption));
  plots_.emplace_back(std::move(plot), caption);
}

ReportFiles ReportPage::write(const std::string& title, const std::string& subtitle, const std::string& footer) {
  std::vector<std::string> svgs(plots_.size()), errors(plots_.size());
  unsigned threads = plot_threads_ > 0 ? static_cast<unsigned>(plot_threads_) : std::clamp(std::thread::hardware_concurrency(), 1u, 8u);
  threads = std::min<unsigned>(threads, static_cast<unsigned>(std::max<std::size_t>(plots_.size(), 1)));
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t k = next++; k < plots_.size(); k = next++) {
      try {
        const auto& [plot, caption] = plots_[k];
        std::string svg = prefix_svg_ids(render_svg(plot.data, plot.commands, plot.width_px, plot.height_px), fmt::format("f{}", k));
        const std::string gnuplot_title = "<title>Gnuplot</title>";
        if (const auto at = svg.find(gnuplot_title); at != std::string::npos) {
          svg.replace(at, gnuplot_title.size(), fmt::format("<title>{}</title>", html_escape(caption)));
        }
        svg.insert(4, fmt::format(" role=\"img\" aria-label=\"{}\"", html_escape(caption)));
        svgs[k] = std::move(svg);
      } catch (const std::exception& error) {
        errors[k] = error.what();
      }
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& thread : pool) thread.join();
  for (std::size_t k = 0; k < plots_.size(); ++k) {
    if (errors[k].empty()) {
      ++files_.figure_count;
    } else {
      files_.warnings.push_back(fmt::format("figure \"{}\" not drawn: {}", plots_[k].second, errors[k]));
      svgs[k] = fmt::format("<div class=\"plot-error\">This figure could not be drawn: {}</div>", html_escape(errors[k]));
    }
  }

  std::string html = fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      "<meta name=\"generator\" content=\"autogyro report\">\n<title>{}</title>\n<style>{}</style>\n</head>\n<body>\n"
      "<header>\n<h1>{}</h1>\n<p>{}</p>\n</header>\n<nav>",
      html_escape(title + " - autogyro report"), style_sheet(), html_escape(title), html_escape(subtitle));
  if (!verdict_html_.empty()) html += "<a href=\"#verdict\">Verdict</a>";
  for (const auto& [id, name] : navigation_) html += fmt::format("<a href=\"#{}\">{}</a>", html_escape(id), html_escape(name));
  html += "</nav>\n<main>\n";
  if (!verdict_html_.empty()) {
    html += fmt::format("<section id=\"verdict\" class=\"verdict-block {}\">\n<h2>Verdict</h2>\n{}{}</section>\n",
                        verdict_html_state_, verdict_html_, verdict_tables_);
  }
  // Every text in the body is escaped, so a figure marker cannot occur in it otherwise.
  const std::string marker = "<!--autogyro-figure-";
  std::size_t position = 0;
  while (true) {
    const std::size_t at = body_.find(marker, position);
    if (at == std::string::npos) {
      html.append(body_, position, std::string::npos);
      break;
    }
    html.append(body_, position, at - position);
    const std::size_t end = body_.find("-->", at);
    html += svgs.at(std::stoul(body_.substr(at + marker.size(), end - at - marker.size())));
    position = end + 3;
  }
  html += fmt::format("</main>\n<footer>{}</footer>\n</body>\n</html>\n", html_escape(footer));
  outputs_.add_text("the page", out_html_, html);
  outputs_.commit();  // the tables and the page together
  files_.html_path = out_html_;
  return files_;
}

}  // namespace autogyro::reports::page
