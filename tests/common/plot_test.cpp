// common/plot: the styles the run report uses (impulses on a log count axis, vertical lines, gaps).
#include "common/plot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace hddservo {
namespace {

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

TEST(Plot, ImpulsesDrawOneBarPerPointAboveTheAxisFloor) {
  PlotSpec p{"h",   "x",  "y",
             false, true, {{"bars", {1, 2, 3, 4}, {10, 0, 1000, 0.2}, SeriesStyle::impulses}}};
  p.y_min = 0.5;  // counts of 0 and 0.2 lie below the floor: no bar
  const std::string svg = svg_panels("", {p});
  EXPECT_EQ(count(svg, "V"), 2u) << svg;
  // The bar of 1000 on a log axis 0.5 .. 1000 reaches the top of the plot (y = kTop = 30).
  EXPECT_NE(svg.find("V30"), std::string::npos) << svg;
}

TEST(Plot, VerticalLinesSpanThePlotAndDoNotScaleY) {
  PlotSpec p{
      "t",
      "x",
      "y",
      false,
      false,
      {{"trace", {0, 1, 2}, {5, 6, 7}}, {"events", {0.5, 1.5, 9.0}, {}, SeriesStyle::vlines}}};
  p.x_min = 0.0;
  p.x_max = 2.0;  // the event at 9 is outside the axis
  const std::string svg = svg_panels("", {p});
  EXPECT_EQ(count(svg, "M"), 2u);
  EXPECT_EQ(count(svg, "<path"), 1u);
}

TEST(Plot, NonFiniteValuesSplitALine) {
  const double nan = std::nan("");
  PlotSpec p{"g", "x", "y", false, false, {{"pes", {0, 1, 2, 3, 4, 5}, {1, 2, nan, nan, 3, 4}}}};
  EXPECT_EQ(count(svg_panels("", {p}), "<polyline"), 2u);
  p.series[0].y = {1, 2, 3, 4, 5, 6};
  EXPECT_EQ(count(svg_panels("", {p}), "<polyline"), 1u);
}

TEST(Plot, SizeAndViewBoxFollowThePlotSize) {
  const std::string svg = svg_panels("", {PlotSpec{}, PlotSpec{}}, {600.0, 250.0, 100.0});
  EXPECT_NE(svg.find("width='600' height='500' viewBox='0 0 600 500'"), std::string::npos)
      << svg.substr(0, 200);
}

}  // namespace
}  // namespace hddservo
