#include "reports/gnuplot.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace autogyro::reports
