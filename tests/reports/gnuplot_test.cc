#include "reports/gnuplot.h"

#include <gtest/gtest.h>

#include <cmath>

namespace autogyro::reports {
namespace {

TEST(Gnuplot, RendersADatablockAsSvg) {
  Datablock line{"line", {{0, 0}, {1, 2}, {2, 4}}};
  const std::string svg = render_svg({line}, "set xlabel 'beta [deg]'\nplot $line using 1:2 with lines title 'z'");
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("beta [deg]"), std::string::npos);
}

TEST(Gnuplot, AScriptErrorIsReportedWithGnuplotsMessage) {
  try {
    render_svg({}, "plot $missing using 1:2");
    FAIL() << "no error";
  } catch (const PlotError& error) {
    EXPECT_NE(std::string(error.what()).find("gnuplot failed"), std::string::npos) << error.what();
  }
  EXPECT_NE(gnuplot_version().find("gnuplot 5"), std::string::npos);
}

TEST(ReportGnuplot, PrefixesEveryIdAndLocalReference) {
  const std::string svg = "<svg><defs><path id='gpPt0'/><use xlink:href='#gpPt0' id=\"gpPt1\"/></defs>"
                          "<g id='gnuplot_canvas' grid='x'><rect fill='url(#grad)'/><use href=\"#gpPt1\"/></g></svg>";
  EXPECT_EQ(prefix_svg_ids(svg, "f3"),
            "<svg><defs><path id='f3-gpPt0'/><use xlink:href='#f3-gpPt0' id=\"f3-gpPt1\"/></defs>"
            "<g id='f3-gnuplot_canvas' grid='x'><rect fill='url(#f3-grad)'/><use href=\"#f3-gpPt1\"/></g></svg>");
}

TEST(ReportGnuplot, NonFiniteValuesBreakTheLineInsteadOfFailing) {
  Datablock line{"line", {{0, 1}, {1, NAN}, {2, INFINITY}, {3, 4}, {}, {4, 5}, {5, 6}}};
  const std::string svg = render_svg({line}, "plot $line using 1:2 with lines title 'z'");
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
}

}  // namespace
}  // namespace autogyro::reports
