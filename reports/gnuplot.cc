#include "reports/gnuplot.h"

#include <unistd.h>

#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace autogyro::reports {
namespace {

struct TemporaryFile {
  std::filesystem::path path;
  explicit TemporaryFile(const std::string& suffix) {
    std::string pattern = (std::filesystem::temp_directory_path() / ("autogyro-plot-XXXXXX" + suffix)).string();
    const int descriptor = mkstemps(pattern.data(), static_cast<int>(suffix.size()));
    if (descriptor < 0) throw PlotError("cannot create a temporary file for gnuplot in " + pattern);
    close(descriptor);
    path = pattern;
  }
  ~TemporaryFile() {
    std::error_code ignored;
    std::filesystem::remove(path, ignored);
  }
};

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string run_capturing(const std::string& command, int& exit_status) {
  std::string output;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) throw PlotError("cannot start: " + command);
  std::array<char, 8192> buffer{};
  std::size_t count = 0;
  while ((count = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) output.append(buffer.data(), count);
  exit_status = pclose(pipe);
  return output;
}

}  // namespace

std::string render_svg(const std::vector<Datablock>& data, const std::string& commands, int width_px, int height_px) {
  TemporaryFile script(".gp");
  TemporaryFile errors(".err");
  {
    std::ofstream out(script.path);
    out.precision(10);
    out << "set terminal svg size " << width_px << "," << height_px << " dynamic enhanced font 'sans,11'\n";
    out << "set output\n";
    for (const Datablock& block : data) {
      out << "$" << block.name << " << EOD\n";
      for (const auto& row : block.rows) {
        for (std::size_t k = 0; k < row.size(); ++k) {
          out << (k ? " " : "");
          if (std::isfinite(row[k])) out << row[k];
          else out << "NaN";
        }
        out << "\n";
      }
      out << "EOD\n";
    }
    out << commands << "\n";
  }
  int status = 0;
  const std::string svg =
      run_capturing("gnuplot '" + script.path.string() + "' 2>'" + errors.path.string() + "'", status);
  const auto start = svg.find("<svg");
  if (status != 0 || start == std::string::npos) {
    throw PlotError("gnuplot failed (exit status " + std::to_string(status) + "): " + read_file(errors.path));
  }
  return svg.substr(start);
}

std::string prefix_svg_ids(const std::string& svg, const std::string& prefix) {
  // Patterns after which an id name follows; the name runs to the closing quote or parenthesis.
  struct Pattern {
    const char* text;
    bool is_id;  // "id=" must start an attribute (not end "grid='"): preceded by white space
  };
  static const Pattern kPatterns[] = {{"id='", true}, {"id=\"", true}, {"href='#", false}, {"href=\"#", false}, {"url(#", false}};
  std::string result;
  result.reserve(svg.size() + svg.size() / 50);
  std::size_t position = 0;
  while (position < svg.size()) {
    std::size_t best = std::string::npos;
    const Pattern* matched = nullptr;
    for (const Pattern& pattern : kPatterns) {
      const std::size_t found = svg.find(pattern.text, position);
      if (found < best) {
        best = found;
        matched = &pattern;
      }
    }
    if (matched == nullptr) {
      result.append(svg, position, std::string::npos);
      break;
    }
    const std::size_t end = best + std::char_traits<char>::length(matched->text);
    const bool prefix_it = !matched->is_id || best == 0 || std::isspace(static_cast<unsigned char>(svg[best - 1]));
    result.append(svg, position, end - position);
    if (prefix_it) result += prefix + "-";
    position = end;
  }
  return result;
}

std::string gnuplot_version() {
  int status = 0;
  std::string version = run_capturing("gnuplot --version 2>/dev/null", status);
  while (!version.empty() && (version.back() == '\n' || version.back() == '\r')) version.pop_back();
  return status == 0 ? version : "gnuplot not found";
}

}  // namespace autogyro::reports
