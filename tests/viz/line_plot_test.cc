// The line plot of parameter sweeps: its data-to-pixel transform, the pixels Cairo draws
// (lines, gaps, markers, reference lines), deterministic files and the rejected inputs.
// Set FLEETRHC_VIZ_DEMO_DIR to write the demo sweep of DemoSweep there.
#include "fleetrhc/viz/line_plot.h"

#include <cairo.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "viz/png_pixels.h"

namespace fleetrhc {
namespace {

using test::Channel;
using test::LoadedPng;
using test::Near;
using test::ReadBytes;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr uint32_t kWhite = 0xFFFFFF;
// The first series' colours (Tableau blue, orange).
constexpr uint32_t kBlue = 0x1F77B4, kOrange = 0xFF7F0E;

std::string TempPath(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / ("fleetrhc_line_plot_" + name)).string();
}


// A neutral grey clearly darker than the grid (0xE0E0E0).
bool DarkGrey(uint32_t rgb) {
  return Channel(rgb, 0) == Channel(rgb, 8) && Channel(rgb, 8) == Channel(rgb, 16) &&
         Channel(rgb, 0) <= 0xA0;
}

// Two series on x = 0, 2, ..., 10 and a reference line below both:
//   0 (blue):   y = 20, 22, ..., 30, a straight rising line;
//   1 (orange): y = 10, 11, NaN, 13, 14, 16, the last point only a lower bound;
//   reference:  y = 8.
// x spans 0..10 (+-0.7): unit ticks. y spans 8..30 (+-1.54): ticks every 2. So (9.5, 11) is
// between grid lines, far from both series and the reference line and its label.
LinePlot TwoSeries() {
  LinePlot p;
  p.title = "certified separation against wind speed";
  p.x_label = "wind speed [m/s]";
  p.y_label = "r* [m]";
  LineSeries a;
  a.label = "wind from 0 deg";
  LineSeries b;
  b.label = "wind from 90 deg";
  for (int k = 0; k <= 5; ++k) {
    a.x.push_back(2.0 * k);
    a.y.push_back(20.0 + 2.0 * k);
    b.x.push_back(2.0 * k);
  }
  b.y = {10.0, 11.0, kNaN, 13.0, 14.0, 16.0};
  b.lower_bound = {false, false, false, false, false, true};
  p.series = {a, b};
  p.horizontal_lines = {{"wind-free r* = 8 m", 8.0}};
  return p;
}

LinePlot OnePoint(double x, double y) {
  LinePlot p;
  p.series.push_back({"point", {x}, {y}, {}});
  return p;
}

TEST(ComputeLinePlotTransformTest, IndependentAxesWithAMarginAroundTheData) {
  const LinePlot p = TwoSeries();
  const LinePlotTransform t = ComputeLinePlotTransform(p, 800, 560);
  // 7% of each span on each side; y from the reference line (8) to the highest point (30).
  EXPECT_NEAR(t.x_min, -0.7, 1e-12);
  EXPECT_NEAR(t.x_max, 10.7, 1e-12);
  EXPECT_NEAR(t.y_min, 8.0 - 0.07 * 22.0, 1e-12);
  EXPECT_NEAR(t.y_max, 30.0 + 0.07 * 22.0, 1e-12);
  EXPECT_NEAR(t.x_scale * (t.x_max - t.x_min), t.plot_width, 1e-9);
  EXPECT_NEAR(t.y_scale * (t.y_max - t.y_min), t.plot_height, 1e-9);
  EXPECT_GT(std::abs(t.x_scale - t.y_scale), 1.0);  // not equal aspect
  // The window's corners are the plot area's, y up.
  const Eigen::Vector2d low = t.ToPixel({t.x_min, t.y_min}), high = t.ToPixel({t.x_max, t.y_max});
  EXPECT_NEAR(low.x(), t.plot_left, 1e-9);
  EXPECT_NEAR(low.y(), t.plot_top + t.plot_height, 1e-9);
  EXPECT_NEAR(high.x(), t.plot_left + t.plot_width, 1e-9);
  EXPECT_NEAR(high.y(), t.plot_top, 1e-9);
  EXPECT_GT(t.plot_left, 40.0);  // room for the y ticks and label
  EXPECT_GT(t.plot_top, 30.0);   // and the title
  EXPECT_LE(t.plot_left + t.plot_width, 800.0);
  EXPECT_LE(t.plot_top + t.plot_height, 560.0 - 40.0);  // and the x ticks and label

  // A reference line far above the data widens the y window; NaN points do not count.
  LinePlot q = p;
  q.horizontal_lines.push_back({"high", 100.0});
  q.series[1].y[2] = kNaN;
  const LinePlotTransform u = ComputeLinePlotTransform(q, 800, 560);
  EXPECT_NEAR(u.y_max, 100.0 + 0.07 * 92.0, 1e-12);
  EXPECT_NEAR(u.x_min, t.x_min, 1e-12);
}

TEST(ComputeLinePlotTransformTest, DegenerateData) {
  // A single point: centred, the spans widened to 20% of the values.
  const LinePlotTransform t = ComputeLinePlotTransform(OnePoint(5.0, 20.0));
  const Eigen::Vector2d c = t.ToPixel({5.0, 20.0});
  EXPECT_NEAR(c.x(), t.plot_left + 0.5 * t.plot_width, 1e-9);
  EXPECT_NEAR(c.y(), t.plot_top + 0.5 * t.plot_height, 1e-9);
  EXPECT_NEAR(t.x_max - t.x_min, 1.14 * 1.0, 1e-12);
  EXPECT_NEAR(t.y_max - t.y_min, 1.14 * 4.0, 1e-12);
  // At the origin: a span of 1.
  const LinePlotTransform o = ComputeLinePlotTransform(OnePoint(0.0, 0.0));
  EXPECT_NEAR(o.x_max - o.x_min, 1.14, 1e-12);
  EXPECT_NEAR(o.y_min, -0.57, 1e-12);
  // No finite data at all: [0, 1] x [0, 1].
  const LinePlotTransform e = ComputeLinePlotTransform(LinePlot{});
  EXPECT_EQ(e.x_min, 0.0);
  EXPECT_EQ(e.x_max, 1.0);
  EXPECT_EQ(e.y_min, 0.0);
  EXPECT_EQ(e.y_max, 1.0);
  EXPECT_GT(e.x_scale, 0.0);
  EXPECT_GT(e.y_scale, 0.0);
}

class LinePlotPixelsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    ASSERT_TRUE(WriteLinePlot(plot_, "", png_, &error)) << error;
    image_ = std::make_unique<LoadedPng>(png_);
    ASSERT_TRUE(image_->ok());
    ASSERT_EQ(image_->width(), kLinePlotWidth);
    ASSERT_EQ(image_->height(), kLinePlotHeight);
  }
  uint32_t At(double x, double y) const { return image_->Rgb(t_.ToPixel({x, y})); }

  const LinePlot plot_ = TwoSeries();
  const LinePlotTransform t_ = ComputeLinePlotTransform(plot_);
  const std::string png_ = TempPath("pixels.png");
  std::unique_ptr<LoadedPng> image_;
};

TEST_F(LinePlotPixelsTest, PointsAndSegmentsHaveTheirSeriesColour) {
  const uint32_t colours[] = {kBlue, kOrange};
  for (size_t i = 0; i < 2; ++i) {
    const LineSeries& s = plot_.series[i];
    for (size_t k = 0; k < s.x.size(); ++k) {
      if (std::isnan(s.y[k]) || (k < s.lower_bound.size() && s.lower_bound[k])) continue;
      // The filled dot's centre: exactly the colour.
      EXPECT_TRUE(Near(At(s.x[k], s.y[k]), colours[i], 2))
          << "series " << i << " point " << k << ": " << std::hex << At(s.x[k], s.y[k]);
    }
  }
  // Midway between markers on segments (the 2 px line, anti-aliased at its edges).
  EXPECT_TRUE(Near(At(3.0, 23.0), kBlue, 48)) << std::hex << At(3.0, 23.0);
  EXPECT_TRUE(Near(At(7.0, 27.0), kBlue, 48)) << std::hex << At(7.0, 27.0);
  EXPECT_TRUE(Near(At(1.0, 10.5), kOrange, 48)) << std::hex << At(1.0, 10.5);
  EXPECT_TRUE(Near(At(7.0, 13.5), kOrange, 48)) << std::hex << At(7.0, 13.5);
  // Far from every line, between grid lines: background.
  EXPECT_EQ(At(9.5, 11.0), kWhite) << std::hex << At(9.5, 11.0);
  EXPECT_EQ(At(6.5, 17.0), kWhite) << std::hex << At(6.5, 17.0);
}

TEST_F(LinePlotPixelsTest, MissingPointLeavesAGap) {
  // Series 1 has no point at x = 4: no orange between its neighbours at x = 2 and x = 6 away
  // from their markers, in particular not at the midpoint (4, 12) of the line that would join
  // them.
  EXPECT_FALSE(Near(At(4.0, 12.0), kOrange, 80)) << std::hex << At(4.0, 12.0);
  const Eigen::Vector2d a = t_.ToPixel({2.0, 11.0}), b = t_.ToPixel({6.0, 13.0});
  int orange = 0;
  for (int x = static_cast<int>(a.x()) + 8; x < static_cast<int>(b.x()) - 8; ++x) {
    for (int y = static_cast<int>(b.y()) - 10; y <= static_cast<int>(a.y()) + 10; ++y) {
      if (Near(image_->Rgb(x, y), kOrange, 80)) ++orange;
    }
  }
  EXPECT_EQ(orange, 0);
  // Whereas the segments on either side are drawn.
  EXPECT_TRUE(Near(At(1.0, 10.5), kOrange, 48));
  EXPECT_TRUE(Near(At(7.0, 13.5), kOrange, 48));
}

TEST_F(LinePlotPixelsTest, LowerBoundMarkerIsHollow) {
  const Eigen::Vector2d c = t_.ToPixel({10.0, 16.0});
  // Inside the open triangle: background, although the line from (8, 14) ends there.
  EXPECT_EQ(image_->Rgb(c), kWhite) << std::hex << image_->Rgb(c);
  // Its outline is orange: the base 4 px below the centre, the tip 8 px above.
  const auto orange_in_column = [&](int from, int to) {
    for (int dy = from; dy <= to; ++dy) {
      if (Near(image_->Rgb(c + Eigen::Vector2d(0.0, dy)), kOrange, 40)) return true;
    }
    return false;
  };
  EXPECT_TRUE(orange_in_column(3, 5));
  EXPECT_TRUE(orange_in_column(-9, -7));
  // White between the centre and the outline, so no filled dot.
  EXPECT_EQ(image_->Rgb(c + Eigen::Vector2d(0.0, 1.5)), kWhite);
  EXPECT_EQ(image_->Rgb(c + Eigen::Vector2d(0.0, -3.0)), kWhite);
}

TEST_F(LinePlotPixelsTest, ReferenceLineIsDashedGrey) {
  const int row = static_cast<int>(std::floor(t_.ToPixel({0.0, 8.0}).y()));
  const int left = static_cast<int>(t_.plot_left) + 3;
  const int right = static_cast<int>(t_.plot_left + t_.plot_width) - 3;
  int grey = 0, coloured = 0;
  for (int x = left; x < right; ++x) {
    const uint32_t p = image_->Rgb(x, row);
    if (DarkGrey(p)) ++grey;
    if (Channel(p, 0) != Channel(p, 8) || Channel(p, 8) != Channel(p, 16)) ++coloured;
  }
  const double fraction = static_cast<double>(grey) / (right - left);
  EXPECT_GT(fraction, 0.45);  // 6 px on, 4 px off
  EXPECT_LT(fraction, 0.75);
  EXPECT_EQ(coloured, 0);
  // Its label is above the line's right end, in grey.
  int label = 0;
  for (int x = right - 60; x < right; ++x) {
    for (int y = row - 18; y < row - 3; ++y) label += DarkGrey(image_->Rgb(x, y)) ? 1 : 0;
  }
  EXPECT_GT(label, 20);
}

TEST(WriteLinePlotTest, WritesDeterministicSvgAndPng) {
  const LinePlot p = TwoSeries();
  const std::string svg = TempPath("a.svg"), png = TempPath("a.png");
  const std::string svg2 = TempPath("b.svg"), png2 = TempPath("b.png");
  std::string error;
  ASSERT_TRUE(WriteLinePlot(p, svg, png, &error)) << error;
  ASSERT_TRUE(WriteLinePlot(p, svg2, png2, &error)) << error;
  const std::string text = ReadBytes(svg);
  EXPECT_EQ(text.rfind("<?xml", 0), 0u) << text.substr(0, 80);
  EXPECT_NE(text.find("width=\"800pt\""), std::string::npos);
  EXPECT_NE(text.find("height=\"560pt\""), std::string::npos);
  EXPECT_NE(text.find("</svg>"), std::string::npos);
  EXPECT_EQ(ReadBytes(svg2), text);
  const std::string bytes = ReadBytes(png);
  ASSERT_GT(bytes.size(), 8u);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(ReadBytes(png2), bytes);

  // Other sizes; one format only; none.
  const std::string small = TempPath("small.png");
  ASSERT_TRUE(WriteLinePlot(p, "", small, &error, 320, 200)) << error;
  const LoadedPng image(small);
  ASSERT_TRUE(image.ok());
  EXPECT_EQ(image.width(), 320);
  EXPECT_EQ(image.height(), 200);
  EXPECT_TRUE(WriteLinePlot(p, "", "", &error)) << error;
}

TEST(WriteLinePlotTest, BadInputsFailNamingTheProblem) {
  const auto fails = [](const LinePlot& p, const std::string& needle, int width = kLinePlotWidth,
                        int height = kLinePlotHeight) {
    const std::string png = TempPath("bad.png");
    std::filesystem::remove(png);
    std::string error;
    const bool ok = WriteLinePlot(p, "", png, &error, width, height);
    EXPECT_FALSE(ok) << needle;
    EXPECT_NE(error.find(needle), std::string::npos) << "wanted \"" << needle << "\" in: " << error;
    EXPECT_FALSE(std::filesystem::exists(png)) << needle;
    EXPECT_FALSE(WriteLinePlot(p, "", "", nullptr, width, height)) << needle;
  };
  fails(LinePlot{}, "empty");

  LinePlot p = TwoSeries();
  p.series[1].y.pop_back();
  fails(p, "size mismatch");
  fails(p, "series[1] (\"wind from 90 deg\")");

  p = TwoSeries();
  p.series[0].lower_bound = {true};
  fails(p, "lower_bound has 1 values but x has 6");

  p = TwoSeries();
  p.series[0].x[3] = kNaN;
  fails(p, "x[3] = nan is not finite");
  p.series[0].x[3] = std::numeric_limits<double>::infinity();
  fails(p, "x[3] = inf is not finite");

  p = TwoSeries();
  p.series[1].y.assign(6, kNaN);
  fails(p, "no finite y");
  p.series[1] = LineSeries{"nothing", {}, {}, {}};
  fails(p, "series[1] (\"nothing\"): no finite y");

  p = TwoSeries();
  p.series[0].y[2] = -std::numeric_limits<double>::infinity();
  fails(p, "y[2] = -inf is not finite");

  p = TwoSeries();
  p.horizontal_lines.push_back({"bad", kNaN});
  fails(p, "horizontal_lines[1] (\"bad\") = nan");

  fails(TwoSeries(), "width = 8", 8, 560);
  fails(TwoSeries(), "height = 5000", 800, 5000);

  // Finite values whose span overflows.
  p = OnePoint(-1e308, 0.0);
  p.series[0].x.push_back(1e308);
  p.series[0].y.push_back(1.0);
  fails(p, "too wide");
}

TEST(WriteLinePlotTest, UnwritablePathFailsNamingIt) {
  const LinePlot p = TwoSeries();
  std::string error;
  EXPECT_FALSE(WriteLinePlot(p, "", "/nonexistent-dir/x.png", &error));
  EXPECT_NE(error.find("/nonexistent-dir/x.png"), std::string::npos) << error;
  EXPECT_FALSE(WriteLinePlot(p, "/nonexistent-dir/x.svg", "", &error));
  EXPECT_NE(error.find("/nonexistent-dir/x.svg"), std::string::npos) << error;
}

TEST(WriteLinePlotTest, AwkwardButValidDataDoNotCrash) {
  std::string error;
  // Ticks finer than the doubles near 1e16 can tell apart; a tiny span; one point; labels
  // and series without labels; more series than palette colours; long labels.
  LinePlot coarse = OnePoint(1e16, 1e16);
  coarse.series[0].x.push_back(1e16 + 2.0);
  coarse.series[0].y.push_back(1e16 + 4.0);
  EXPECT_TRUE(WriteLinePlot(coarse, TempPath("coarse.svg"), TempPath("coarse.png"), &error))
      << error;
  LinePlot tiny = OnePoint(1e-300, 1e-300);
  tiny.series[0].x.push_back(2e-300);
  tiny.series[0].y.push_back(3e-300);
  EXPECT_TRUE(WriteLinePlot(tiny, "", TempPath("tiny.png"), &error)) << error;
  EXPECT_TRUE(WriteLinePlot(OnePoint(3.0, -2.0), "", TempPath("one.png"), &error, 16, 16)) << error;
  LinePlot many;
  for (int i = 0; i < 12; ++i) {
    LineSeries s;
    s.label = i % 2 == 0 ? "" : std::string(200, 'w');
    s.x = {0.0, 1.0, 2.0};
    s.y = {static_cast<double>(i), kNaN, i + 0.5};
    s.lower_bound = {true, true, false};
    many.series.push_back(s);
  }
  EXPECT_TRUE(WriteLinePlot(many, TempPath("many.svg"), TempPath("many.png"), &error)) << error;
}

// The sweep of the brief: r* against wind speed, one line per wind direction, the wind-free
// value as a reference; at high wind some directions are not certified within r_max = 60 m
// (a lower bound), and one run is missing. Written only when FLEETRHC_VIZ_DEMO_DIR is set.
TEST(WriteLinePlotTest, DemoSweep) {
  const char* dir = std::getenv("FLEETRHC_VIZ_DEMO_DIR");
  if (dir == nullptr || *dir == '\0') GTEST_SKIP() << "FLEETRHC_VIZ_DEMO_DIR is not set";
  std::filesystem::create_directories(dir);
  constexpr double kWindFree = 25.5, kRMax = 60.0;
  LinePlot p;
  p.title = "certified separation r* against wind speed";
  p.x_label = "wind speed [m/s]";
  p.y_label = "certified separation r* [m]";
  p.horizontal_lines = {{"wind-free r* = 25.5 m", kWindFree}, {"r_max = 60 m", kRMax}};
  const double gains[] = {1.0, 2.2, 3.2, 1.6, 1.2};  // m per (m/s)^1.5, by direction
  for (int d = 0; d < 5; ++d) {
    LineSeries s;
    s.label = "wind from " + std::to_string(45 * d) + " deg";
    for (int w = 0; w <= 12; ++w) {
      double r = kWindFree + gains[d] * std::pow(w, 1.5) / 3.0;
      const bool bound = r > kRMax;
      if (bound) r = kRMax;
      s.x.push_back(w);
      s.y.push_back(d == 3 && w == 7 ? kNaN : r);
      s.lower_bound.push_back(bound);
    }
    p.series.push_back(s);
  }
  const std::string png = std::string(dir) + "/sweep.png", svg = std::string(dir) + "/sweep.svg";
  std::string error;
  ASSERT_TRUE(WriteLinePlot(p, svg, png, &error)) << error;
  const LoadedPng image(png);
  EXPECT_TRUE(image.ok());
}

}  // namespace
}  // namespace fleetrhc
