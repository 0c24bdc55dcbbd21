// Runs gnuplot (Debian gnuplot-nox) as a subprocess to turn a plot script into inline SVG.
//
// Data go into the script as datablocks ($name << EOD ... EOD), so no temporary data files are
// needed; the script itself is written to a private temporary file and removed afterwards.
//
// Thread safety: render_svg() may be called from several threads; each call has its own files.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace autogyro::reports {

class PlotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A datablock: a name (without '$') and rows of numbers. Non-finite numbers are written as NaN,
// which gnuplot treats as undefined (a gap in a line). An empty row writes an empty line, which
// separates line segments within one datablock.
struct Datablock {
  std::string name;
  std::vector<std::vector<double>> rows;
};

// Renders `commands` (plot commands that may refer to the datablocks) to an SVG document of the
// given size in pixels. Returns the SVG text, starting at "<svg".
// @throws PlotError if gnuplot is missing, fails, or produces no SVG; the message carries
//         gnuplot's own error output.
std::string render_svg(const std::vector<Datablock>& data, const std::string& commands, int width_px = 720,
                       int height_px = 420);

// Returns `svg` with every id it defines and every local reference to one (id='x', href='#x',
// url(#x)) prefixed with `prefix` + "-", so that several gnuplot SVGs inlined in one HTML page do
// not define the same ids (gnuplot names its markers gpPt0, gpDot, gnuplot_canvas, ... in each).
std::string prefix_svg_ids(const std::string& svg, const std::string& prefix);

// The gnuplot version string, e.g. "gnuplot 5.4 patchlevel 4".
std::string gnuplot_version();

}  // namespace autogyro::reports
