// Snapshots and animations of closed-loop runs: pixels where the transform and the
// interpolation say, the styles of roles, plans and circles, deterministic bytes, argument
// checks, GIFs read back with giflib and MP4 through ffmpeg (a fake one checks the pipe).
//
// Set FLEETRHC_VIZ_DEMO_DIR to keep the demo figures of DemoFigures there.
#include "fleetrhc/viz/fleet_snapshot.h"

#include <cairo.h>
#include <gif_lib.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <numbers>
#include <string>
#include <vector>

#include "viz/png_pixels.h"

namespace fleetrhc {
namespace {

using test::Channel;
using test::LoadedPng;
using test::Near;
using test::ReadBytes;

constexpr double kPi = std::numbers::pi;
constexpr uint32_t kWhite = 0xFFFFFF;
constexpr uint32_t kGridGrey = 0xE0E0E0;  // 0.88
// The first vehicles' colours (Tableau blue, orange, green, purple).
constexpr uint32_t kColours[] = {0x1F77B4, 0xFF7F0E, 0x2CA02C, 0x9467BD};

std::string TempPath(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / ("fleetrhc_snapshot_" + name)).string();
}


// Anything drawn: neither the background nor a bare grid line.
bool Inked(uint32_t rgb) { return rgb != kWhite && !Near(rgb, kGridGrey, 1); }
// Strongly coloured: some channel well below white.
bool Dark(uint32_t rgb) {
  return std::min({Channel(rgb, 0), Channel(rgb, 8), Channel(rgb, 16)}) <= 200;
}

// A GIF read back with DGifSlurp.
class LoadedGif {
 public:
  explicit LoadedGif(const std::string& path) {
    int code = 0;
    gif_ = DGifOpenFileName(path.c_str(), &code);
    ok_ = gif_ != nullptr && DGifSlurp(gif_) == GIF_OK;
  }
  ~LoadedGif() {
    if (gif_ != nullptr) DGifCloseFile(gif_, nullptr);
  }
  LoadedGif(const LoadedGif&) = delete;
  LoadedGif& operator=(const LoadedGif&) = delete;
  bool ok() const { return ok_; }
  const GifFileType& file() const { return *gif_; }
  int frames() const { return gif_->ImageCount; }
  int DelayCs(int frame) const {
    GraphicsControlBlock gcb;
    if (DGifSavedExtensionToGCB(gif_, frame, &gcb) != GIF_OK) return -1;
    return gcb.DelayTime;
  }
  // Frames are full-canvas images coloured by the global map.
  uint32_t Rgb(int frame, const Eigen::Vector2d& pixel) const {
    const SavedImage& image = gif_->SavedImages[frame];
    const int x = static_cast<int>(pixel.x()), y = static_cast<int>(pixel.y());
    const GifColorType& c =
        gif_->SColorMap->Colors[image.RasterBits[y * image.ImageDesc.Width + x]];
    return static_cast<uint32_t>(c.Red) << 16 | static_cast<uint32_t>(c.Green) << 8 | c.Blue;
  }

 private:
  GifFileType* gif_ = nullptr;
  bool ok_ = false;
};

// A holding pattern like Sect. 5's: vehicles 0-2 counter-clockwise on the 100 m circle at
// 16 m/s, 120 degrees apart; vehicle 3 spirals in from 250 m as an outsider and joins the
// fleet at 12 s. Sampled every 0.1 s over 20 s; a plan every 2 s (the true path over 5 s).
constexpr double kOmega = 0.16;  // rad/s: 16 m/s on 100 m
constexpr double kJoin = 12.0;   // s

double Radius(int i, double t) {
  return i < 3 || t >= kJoin ? 100.0 : 100.0 + 150.0 * (1 - t / kJoin);
}
double Angle(int i, double t) { return (i < 3 ? 2.0 * kPi * i / 3.0 : kPi / 3.0) + kOmega * t; }
Eigen::Vector2d TruePosition(int i, double t) {
  return Radius(i, t) * Eigen::Vector2d(std::cos(Angle(i, t)), std::sin(Angle(i, t)));
}
double TrueHeading(int i, double t) {
  const double a = Angle(i, t), r = Radius(i, t);
  const double dr = i < 3 || t >= kJoin ? 0.0 : -150.0 / kJoin;
  const Eigen::Vector2d v = dr * Eigen::Vector2d(std::cos(a), std::sin(a)) +
                            r * kOmega * Eigen::Vector2d(-std::sin(a), std::cos(a));
  return std::atan2(v.y(), v.x());
}

// `manual`: vehicle 1 is under manual control from 6 s to 9 s.
RunTrace HoldingPattern(bool manual = false) {
  RunTrace tr;
  tr.title = "holding pattern";
  tr.names = {"D1", "D2", "D3", "D4"};
  for (int s = 0; s <= 200; ++s) tr.times.push_back(0.1 * s);
  tr.positions.resize(4);
  tr.headings.resize(4);
  tr.roles.resize(4);
  for (int i = 0; i < 4; ++i) {
    for (double t : tr.times) {
      tr.positions[i].push_back(TruePosition(i, t));
      tr.headings[i].push_back(TrueHeading(i, t));
      VehicleRole role = VehicleRole::kMember;
      if (i == 3 && t < kJoin) role = VehicleRole::kOutsider;
      if (manual && i == 1 && t >= 6.0 && t < 9.0) role = VehicleRole::kManual;
      tr.roles[i].push_back(role);
    }
  }
  for (int k = 0; k <= 10; ++k) {
    const double t0 = 2.0 * k;
    tr.plan_times.push_back(t0);
    tr.plans.emplace_back(4);
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j <= 10; ++j) tr.plans.back()[i].push_back(TruePosition(i, t0 + 0.5 * j));
    }
  }
  tr.circle_center = Eigen::Vector2d::Zero();
  tr.circle_radius = 100.0;
  tr.terminal_set_center = Eigen::Vector2d::Zero();
  tr.terminal_set_radius = 120.0;
  tr.rho_min = 23.0;
  return tr;
}

// Vehicles standing still at `positions` (heading north) over samples 0..10 s.
RunTrace Standing(const std::vector<Eigen::Vector2d>& positions) {
  RunTrace tr;
  for (int s = 0; s <= 10; ++s) tr.times.push_back(s);
  for (size_t i = 0; i < positions.size(); ++i) {
    tr.names.push_back(std::string(1, static_cast<char>('A' + i)));
    tr.positions.emplace_back(tr.times.size(), positions[i]);
    tr.headings.emplace_back(tr.times.size(), kPi / 2);
    tr.roles.emplace_back(tr.times.size(), VehicleRole::kMember);
  }
  return tr;
}

TEST(ComputeSnapshotTransformTest, FitsTheWholeRunAndBothCircles) {
  const RunTrace tr = HoldingPattern();
  const SnapshotOptions o;
  const FigureTransform t = ComputeSnapshotTransform(tr, o);
  const Eigen::Vector2d origin = t.ToPixel({0.0, 0.0});
  EXPECT_NEAR((t.ToPixel({1.0, 0.0}) - origin).x(), t.scale, 1e-12);
  EXPECT_NEAR((t.ToPixel({0.0, 1.0}) - origin).y(), -t.scale, 1e-12);  // y up, equal aspect
  EXPECT_GT(t.plot_top, 20.0);                                         // room for the header
  EXPECT_LE(t.plot_left + t.plot_width, o.width);
  EXPECT_LE(t.plot_top + t.plot_height, o.height);
  const auto inside = [&](const Eigen::Vector2d& p) {
    const Eigen::Vector2d q = t.ToPixel(p);
    return q.x() > t.plot_left + 10 && q.x() < t.plot_left + t.plot_width - 10 &&
           q.y() > t.plot_top + 10 && q.y() < t.plot_top + t.plot_height - 10;
  };
  // Every sample of the run, also the outsider's far start, so every snapshot shares axes.
  for (const auto& path : tr.positions) {
    for (const Eigen::Vector2d& p : path) EXPECT_TRUE(inside(p)) << p.transpose();
  }
  EXPECT_TRUE(inside(TruePosition(3, 0.0)));
  for (const Eigen::Vector2d& p :
       {Eigen::Vector2d(-120, 0), Eigen::Vector2d(0, -120), Eigen::Vector2d(0, 120)}) {
    EXPECT_TRUE(inside(p)) << p.transpose();
  }
  // The wider extent (x: -120 .. 250 + rho/2) fills most of the plot.
  EXPECT_GT((t.ToPixel({261.5, 0}) - t.ToPixel({-120, 0})).x(), 0.8 * t.plot_width);
}

TEST(ComputeSnapshotTransformTest, ViewOverridesTheFit) {
  SnapshotOptions o;
  o.view = Eigen::Vector4d(-50, 50, -20, 20);
  const FigureTransform t = ComputeSnapshotTransform(HoldingPattern(), o);
  // The whole view is visible and its wider side spans the plot exactly.
  EXPECT_NEAR(t.scale, t.plot_width / 100.0, 1e-9);
  EXPECT_NEAR(t.ToPixel({-50, 0}).x(), t.plot_left, 1e-9);
  EXPECT_NEAR(t.ToPixel({50, 0}).x(), t.plot_left + t.plot_width, 1e-9);
  EXPECT_NEAR(t.ToPixel({0, 0}).y(), t.plot_top + 0.5 * t.plot_height, 1e-9);
  EXPECT_LE(t.y_min, -20.0);
  EXPECT_GE(t.y_max, 20.0);
}

TEST(WriteSnapshotTest, VehiclesAreWhereTheyAreAtTimeT) {
  const RunTrace tr = HoldingPattern();
  const SnapshotOptions o;
  const std::string png = TempPath("at14.png");
  std::string error;
  ASSERT_TRUE(WriteSnapshot(tr, 14.0, o, "", png, &error)) << error;
  const LoadedPng image(png);
  ASSERT_TRUE(image.ok());
  ASSERT_EQ(image.width(), 800);
  ASSERT_EQ(image.height(), 800);
  const FigureTransform t = ComputeSnapshotTransform(tr, o);
  for (int i = 0; i < 4; ++i) {
    const uint32_t at = image.Rgb(t.ToPixel(TruePosition(i, 14.0)));
    EXPECT_TRUE(Near(at, kColours[i], 2)) << "vehicle " << i << ": " << std::hex << at;
    // Not where it was 5 s earlier (its trail is there, thinner and fainter than the arrow's
    // opaque fill).
    const uint32_t before = image.Rgb(t.ToPixel(TruePosition(i, 9.0)));
    EXPECT_FALSE(Near(before, kColours[i], 2)) << "vehicle " << i << ": " << std::hex << before;
  }
  // Inside the circle, away from everything and off the grid: background.
  EXPECT_EQ(image.Rgb(t.ToPixel({-37, -37})), kWhite);
  // The grid line through x = 0 (every tick step divides 0).
  const int grid_x = static_cast<int>(std::round(t.ToPixel({0, 0}).x()));
  const int row = static_cast<int>(t.ToPixel({0, -37}).y());
  EXPECT_TRUE(Near(image.Rgb(grid_x, row), kGridGrey, 1)) << std::hex << image.Rgb(grid_x, row);
  EXPECT_EQ(image.Rgb(grid_x + 3, row), kWhite);
  // Outside the plot, right of the frame: margin.
  EXPECT_EQ(image.Rgb(o.width - 5, o.height / 2), kWhite);
}

// One vehicle sampled every second, flying west: headings 170, -170 and 180 degrees.
RunTrace Coarse() {
  RunTrace tr;
  tr.names = {"V"};
  tr.times = {0.0, 1.0, 2.0};
  tr.positions = {{{3, 7}, {-57, 7}, {-117, 7}}};
  tr.headings = {{170 * kPi / 180, -170 * kPi / 180, kPi}};
  tr.roles = {std::vector<VehicleRole>(3, VehicleRole::kMember)};
  return tr;
}

TEST(WriteSnapshotTest, InterpolatesPositionAndHeadingBetweenSamples) {
  const RunTrace tr = Coarse();
  SnapshotOptions o;
  const std::string png = TempPath("between.png");
  std::string error;
  ASSERT_TRUE(WriteSnapshot(tr, 0.5, o, "", png, &error)) << error;
  const LoadedPng image(png);
  ASSERT_TRUE(image.ok());
  const FigureTransform t = ComputeSnapshotTransform(tr, o);
  const Eigen::Vector2d c = t.ToPixel({-27, 7});  // halfway between samples 0 and 1
  EXPECT_TRUE(Near(image.Rgb(c), kColours[0], 2)) << std::hex << image.Rgb(c);
  // The arrow points west (180 degrees, the shorter way from 170 to -170; naively averaged
  // it would point east): wide at the base east of c, narrow at the tip west of it.
  // (The 18 px triangle: tip 12 px ahead of c, 15 px wide base 6 px behind.)
  const Eigen::Vector2d west(-1, 0), north(0, -1);  // pixels
  for (double side : {-4.0, 4.0}) {
    EXPECT_TRUE(Near(image.Rgb(c - 3 * west + side * north), kColours[0], 2)) << side;
  }
  for (double side : {-5.0, 5.0}) EXPECT_EQ(image.Rgb(c + 6 * west + side * north), kWhite) << side;
  // Not yet at sample 1; the trail behind it is drawn in its colour.
  EXPECT_EQ(image.Rgb(t.ToPixel({-57, 7})), kWhite);
  const uint32_t trail = image.Rgb(t.ToPixel({-12, 7}));
  EXPECT_TRUE(Dark(trail) && Channel(trail, 0) > Channel(trail, 16) + 60) << std::hex << trail;

  // trail_s = 0.2 s: only the last 12 m.
  o.trail_s = 0.2;
  ASSERT_TRUE(WriteSnapshot(tr, 0.5, o, "", png, &error)) << error;
  const LoadedPng short_trail(png);
  EXPECT_EQ(short_trail.Rgb(t.ToPixel({-12, 7})), kWhite);
  const uint32_t recent = short_trail.Rgb(t.ToPixel({-23, 7}));
  EXPECT_TRUE(Dark(recent) && Channel(recent, 0) > Channel(recent, 16) + 60) << std::hex << recent;
}

TEST(WriteSnapshotTest, ClampsTimeToTheRun) {
  const RunTrace tr = HoldingPattern();
  const SnapshotOptions o;
  std::string error;
  const std::string a = TempPath("clamp_a.png"), b = TempPath("clamp_b.png");
  ASSERT_TRUE(WriteSnapshot(tr, -5.0, o, "", a, &error)) << error;
  ASSERT_TRUE(WriteSnapshot(tr, 0.0, o, "", b, &error)) << error;
  EXPECT_EQ(ReadBytes(a), ReadBytes(b));
  ASSERT_TRUE(WriteSnapshot(tr, 1e9, o, "", a, &error)) << error;
  ASSERT_TRUE(WriteSnapshot(tr, tr.times.back(), o, "", b, &error)) << error;
  EXPECT_EQ(ReadBytes(a), ReadBytes(b));
  ASSERT_TRUE(WriteSnapshot(tr, 10.0, o, "", b, &error)) << error;
  EXPECT_NE(ReadBytes(a), ReadBytes(b));
}

// Fractions of `radius` circle points (one a degree, away from the vehicles at t = 0) that
// are inked.
double InkedFraction(const LoadedPng& image, const FigureTransform& t, double radius) {
  int inked = 0, total = 0;
  for (int degree = 0; degree < 360; ++degree) {
    // Vehicles at 0, 120, 240 (on the circle) and 60 degrees (outside) at t = 0.
    if (std::min(degree % 60, 60 - degree % 60) < 25) continue;
    const double a = degree * kPi / 180;
    ++total;
    if (Inked(image.Rgb(t.ToPixel(radius * Eigen::Vector2d(std::cos(a), std::sin(a)))))) ++inked;
  }
  return static_cast<double>(inked) / total;
}

TEST(WriteSnapshotTest, HoldingCircleDashedAndTerminalSetSolid) {
  const RunTrace tr = HoldingPattern();
  SnapshotOptions o;
  o.show_plan = false;  // the plans follow the holding circle
  const std::string png = TempPath("circles.png");
  std::string error;
  ASSERT_TRUE(WriteSnapshot(tr, 0.0, o, "", png, &error)) << error;
  const LoadedPng image(png);
  ASSERT_TRUE(image.ok());
  const FigureTransform t = ComputeSnapshotTransform(tr, o);
  const double holding = InkedFraction(image, t, 100.0);
  EXPECT_GT(holding, 0.35);  // dashed: neither absent nor solid
  EXPECT_LT(holding, 0.85);
  EXPECT_GT(InkedFraction(image, t, 120.0), 0.97);  // S, solid
  EXPECT_EQ(InkedFraction(image, t, 110.0), 0.0);   // between them: nothing
  EXPECT_EQ(InkedFraction(image, t, 90.0), 0.0);

  RunTrace bare = tr;
  bare.circle_radius = bare.terminal_set_radius = 0.0;
  ASSERT_TRUE(WriteSnapshot(bare, 0.0, o, "", png, &error)) << error;
  const LoadedPng none(png);
  const FigureTransform tb = ComputeSnapshotTransform(bare, o);
  EXPECT_EQ(InkedFraction(none, tb, 100.0), 0.0);
  EXPECT_EQ(InkedFraction(none, tb, 120.0), 0.0);
}

TEST(WriteSnapshotTest, DiscsOfHalfRhoMinTouchAtRhoMin) {
  RunTrace tr = Standing({{5, 5}, {25, 5}});  // exactly rho_min apart
  tr.rho_min = 20.0;
  SnapshotOptions o;
  o.view = Eigen::Vector4d(-50, 50, -50, 50);
  const std::string png = TempPath("discs.png");
  std::string error;
  ASSERT_TRUE(WriteSnapshot(tr, 3.0, o, "", png, &error)) << error;
  const LoadedPng image(png);
  ASSERT_TRUE(image.ok());
  const FigureTransform t = ComputeSnapshotTransform(tr, o);
  EXPECT_TRUE(Inked(image.Rgb(t.ToPixel({-3, 5}))));  // inside A's disc: tinted
  const uint32_t tint = image.Rgb(t.ToPixel({-3, 5}));
  EXPECT_GT(Channel(tint, 0), Channel(tint, 16)) << std::hex << tint;  // bluish
  EXPECT_FALSE(Dark(tint)) << std::hex << tint;                        // faint
  EXPECT_FALSE(Inked(image.Rgb(t.ToPixel({-7, 5}))));                  // 12 m from A: outside
  EXPECT_TRUE(Inked(image.Rgb(t.ToPixel({15, 5}))));                   // where the discs touch
  EXPECT_FALSE(Inked(image.Rgb(t.ToPixel({15, 8}))));                  // 10.44 m from both
}

TEST(WriteSnapshotTest, DrawsThePlanInForce) {
  RunTrace tr = Standing({{3, 3}});
  tr.plan_times = {0.0, 5.0};
  tr.plans.resize(2, std::vector<std::vector<Eigen::Vector2d>>(1));
  for (int k = 0; k <= 10; ++k) {
    tr.plans[0][0].emplace_back(3 + 5 * k, 3);  // east
    tr.plans[1][0].emplace_back(3 - 5 * k, 3);  // west
  }
  SnapshotOptions o;
  o.view = Eigen::Vector4d(-60, 60, -60, 60);
  const FigureTransform t = ComputeSnapshotTransform(tr, o);
  const auto inked = [&](const LoadedPng& image, double sign) {
    int count = 0, total = 0;
    for (double d = 12.0; d <= 50.0; d += 0.25, ++total) {  // past the arrow and the label
      if (Inked(image.Rgb(t.ToPixel({3 + sign * d, 3})))) ++count;
    }
    return static_cast<double>(count) / total;
  };
  const std::string png = TempPath("plan.png");
  std::string error;
  ASSERT_TRUE(WriteSnapshot(tr, 3.0, o, "", png, &error)) << error;
  {
    const LoadedPng image(png);
    EXPECT_GT(inked(image, 1.0), 0.3);  // dashed
    EXPECT_LT(inked(image, 1.0), 0.9);
    EXPECT_EQ(inked(image, -1.0), 0.0);
  }
  ASSERT_TRUE(WriteSnapshot(tr, 7.0, o, "", png, &error)) << error;
  {
    const LoadedPng image(png);
    EXPECT_EQ(inked(image, 1.0), 0.0);
    EXPECT_GT(inked(image, -1.0), 0.3);
  }
  o.show_plan = false;
  ASSERT_TRUE(WriteSnapshot(tr, 7.0, o, "", png, &error)) << error;
  {
    const LoadedPng image(png);
    EXPECT_EQ(inked(image, 1.0), 0.0);
    EXPECT_EQ(inked(image, -1.0), 0.0);
  }
}

struct RowStats {
  double fraction;  // of pixels strongly coloured
  int longest_run, runs;
};

TEST(WriteSnapshotTest, TrailStyleFollowsTheRole) {
  // Three vehicles flying east, one role each over the whole run.
  RunTrace tr;
  tr.names = {"member", "outsider", "manual"};
  for (int s = 0; s <= 10; ++s) tr.times.push_back(s);
  const double rows[] = {13, 33, 53};
  const VehicleRole roles[] = {VehicleRole::kMember, VehicleRole::kOutsider, VehicleRole::kManual};
  for (int i = 0; i < 3; ++i) {
    tr.positions.emplace_back();
    for (double t : tr.times) tr.positions.back().emplace_back(10 * t, rows[i]);
    tr.headings.emplace_back(tr.times.size(), 0.0);
    tr.roles.emplace_back(tr.times.size(), roles[i]);
  }
  const SnapshotOptions o;
  const std::string png = TempPath("roles.png");
  std::string error;
  ASSERT_TRUE(WriteSnapshot(tr, 10.0, o, "", png, &error)) << error;
  const LoadedPng image(png);
  ASSERT_TRUE(image.ok());
  const FigureTransform t = ComputeSnapshotTransform(tr, o);
  const auto stats = [&](int i) {
    const int y = static_cast<int>(t.ToPixel({0, rows[i]}).y());
    const int x0 = static_cast<int>(t.ToPixel({15, 0}).x()),
              x1 = static_cast<int>(t.ToPixel({80, 0}).x());
    RowStats s{0.0, 0, 0};
    int dark = 0, run = 0;
    for (int x = x0; x < x1; ++x) {
      if (Dark(image.Rgb(x, y))) {
        ++dark;
        if (run++ == 0) ++s.runs;
        s.longest_run = std::max(s.longest_run, run);
      } else {
        run = 0;
      }
    }
    s.fraction = static_cast<double>(dark) / (x1 - x0);
    return s;
  };
  const RowStats member = stats(0), outsider = stats(1), manual = stats(2);
  EXPECT_GT(member.fraction, 0.98);  // solid
  EXPECT_EQ(member.runs, 1);
  EXPECT_LT(outsider.fraction, 0.75);  // dotted
  EXPECT_GT(outsider.fraction, 0.15);
  EXPECT_LE(outsider.longest_run, 5);
  EXPECT_GE(manual.longest_run, 8);  // dash-dot: long dashes and gaps
  EXPECT_GT(manual.runs, (static_cast<int>(t.ToPixel({80, 0}).x() - t.ToPixel({15, 0}).x())) / 20);
  EXPECT_LT(manual.fraction, 0.97);
}

TEST(WriteSnapshotTest, DeterministicSvgAndPng) {
  const RunTrace tr = HoldingPattern(true);
  SnapshotOptions o;
  o.width = 640;
  o.height = 480;
  const std::string svg = TempPath("same.svg"), png = TempPath("same.png");
  const std::string svg2 = TempPath("same2.svg"), png2 = TempPath("same2.png");
  std::string error;
  ASSERT_TRUE(WriteSnapshot(tr, 7.3, o, svg, png, &error)) << error;
  ASSERT_TRUE(WriteSnapshot(tr, 7.3, o, svg2, png2, &error)) << error;
  const std::string text = ReadBytes(svg);
  EXPECT_EQ(text.rfind("<?xml", 0), 0u) << text.substr(0, 80);
  EXPECT_NE(text.find("width=\"640pt\""), std::string::npos);
  EXPECT_NE(text.find("height=\"480pt\""), std::string::npos);
  EXPECT_NE(text.find("</svg>"), std::string::npos);
  EXPECT_EQ(ReadBytes(svg2), text);
  EXPECT_EQ(ReadBytes(png2), ReadBytes(png));
  const LoadedPng image(png);
  ASSERT_TRUE(image.ok());
  EXPECT_EQ(image.width(), 640);
  EXPECT_EQ(image.height(), 480);
  // Only the PNG when the SVG path is empty.
  const std::string only = TempPath("only.png");
  std::filesystem::remove(only);
  ASSERT_TRUE(WriteSnapshot(tr, 7.3, o, "", only, &error)) << error;
  EXPECT_EQ(ReadBytes(only), ReadBytes(png));
}

// Checks that `mutate` makes WriteSnapshot and WriteAnimation fail naming `expected`.
void ExpectRejected(const std::function<void(RunTrace*)>& mutate, const std::string& expected) {
  RunTrace tr = HoldingPattern();
  mutate(&tr);
  std::string error;
  EXPECT_FALSE(WriteSnapshot(tr, 1.0, SnapshotOptions(), "", TempPath("bad.png"), &error));
  EXPECT_NE(error.find(expected), std::string::npos) << "want '" << expected << "' in: " << error;
  error.clear();
  EXPECT_FALSE(WriteAnimation(tr, AnimationOptions(), TempPath("bad.gif"), &error));
  EXPECT_NE(error.find(expected), std::string::npos) << "want '" << expected << "' in: " << error;
}

TEST(WriteSnapshotTest, RejectsInconsistentTraces) {
  ExpectRejected([](RunTrace* t) { *t = RunTrace(); }, "trace.names is empty");
  ExpectRejected([](RunTrace* t) { t->times.clear(); }, "trace.times is empty");
  ExpectRejected([](RunTrace* t) { t->times[5] = t->times[4]; }, "strictly ascending");
  ExpectRejected([](RunTrace* t) { t->times[5] = NAN; }, "trace.times[5]");
  ExpectRejected([](RunTrace* t) { t->positions.pop_back(); }, "trace.positions has 3 vehicles");
  ExpectRejected([](RunTrace* t) { t->positions[2].pop_back(); }, "trace.positions[2] has 200");
  ExpectRejected([](RunTrace* t) { t->headings[1].push_back(0.0); }, "trace.headings[1]");
  ExpectRejected([](RunTrace* t) { t->roles.clear(); }, "trace.roles has 0 vehicles");
  ExpectRejected([](RunTrace* t) { t->roles[0][3] = static_cast<VehicleRole>(7); },
                 "trace.roles[0][3]");
  ExpectRejected([](RunTrace* t) { t->plan_times.pop_back(); }, "trace.plans has 11");
  ExpectRejected([](RunTrace* t) { t->plans[4].pop_back(); }, "trace.plans[4] has 3 vehicles");
  ExpectRejected([](RunTrace* t) { std::swap(t->plan_times[1], t->plan_times[2]); },
                 "trace.plan_times");
  ExpectRejected([](RunTrace* t) { t->circle_center.reset(); }, "trace.circle_center");
  ExpectRejected([](RunTrace* t) { t->terminal_set_radius = -1.0; }, "trace.terminal_set_radius");
  ExpectRejected([](RunTrace* t) { t->rho_min = NAN; }, "trace.rho_min");
}

TEST(WriteSnapshotTest, RejectsBadOptionsAndPaths) {
  const RunTrace tr = HoldingPattern();
  std::string error;
  SnapshotOptions o;
  o.width = 8;
  EXPECT_FALSE(WriteSnapshot(tr, 1.0, o, "", TempPath("x.png"), &error));
  EXPECT_NE(error.find("options.width = 8"), std::string::npos) << error;
  o = SnapshotOptions();
  o.height = 5000;
  EXPECT_FALSE(WriteSnapshot(tr, 1.0, o, "", TempPath("x.png"), &error));
  EXPECT_NE(error.find("options.height = 5000"), std::string::npos) << error;
  o = SnapshotOptions();
  o.view = Eigen::Vector4d(1, 1, 0, 2);
  EXPECT_FALSE(WriteSnapshot(tr, 1.0, o, "", TempPath("x.png"), &error));
  EXPECT_NE(error.find("options.view"), std::string::npos) << error;
  o = SnapshotOptions();
  o.trail_s = NAN;
  EXPECT_FALSE(WriteSnapshot(tr, 1.0, o, "", TempPath("x.png"), &error));
  EXPECT_NE(error.find("options.trail_s"), std::string::npos) << error;
  EXPECT_FALSE(WriteSnapshot(tr, NAN, SnapshotOptions(), "", TempPath("x.png"), &error));
  EXPECT_NE(error.find("t = nan"), std::string::npos) << error;
  EXPECT_FALSE(WriteSnapshot(tr, 1.0, SnapshotOptions(), "", "/nonexistent-dir/x.png", &error));
  EXPECT_NE(error.find("/nonexistent-dir/x.png"), std::string::npos) << error;
  EXPECT_FALSE(WriteSnapshot(tr, 1.0, SnapshotOptions(), "/nonexistent-dir/x.svg", "", &error));
  EXPECT_NE(error.find("/nonexistent-dir/x.svg"), std::string::npos) << error;
  EXPECT_FALSE(WriteSnapshot(RunTrace(), 1.0, SnapshotOptions(), "", "", nullptr));
  // Nothing to write is fine; so are gaps (non-finite samples) in a trace.
  EXPECT_TRUE(WriteSnapshot(tr, 1.0, SnapshotOptions(), "", "", &error)) << error;
  RunTrace gaps = tr;
  gaps.positions[0][10] = Eigen::Vector2d(NAN, 0);
  gaps.headings[1][10] = NAN;
  gaps.plans[0][2][3] = Eigen::Vector2d(INFINITY, 0);
  EXPECT_TRUE(WriteSnapshot(gaps, 1.0, SnapshotOptions(), TempPath("gaps.svg"),
                            TempPath("gaps.png"), &error))
      << error;
}

// Expected frames: floor(duration * fps / speedup) + 1.
int ExpectedFrames(double duration, double fps, double speedup) {
  return static_cast<int>(std::floor(duration * fps / speedup + 1e-9)) + 1;
}

TEST(WriteAnimationTest, GifFramesSizeDelayAndMotion) {
  const RunTrace tr = HoldingPattern();
  AnimationOptions o;
  o.fps = 5.0;
  o.speedup = 10.0;  // frame k at t = 2k s
  o.width = 400;
  o.height = 360;
  const std::string path = TempPath("run.gif");
  std::string error;
  ASSERT_TRUE(WriteAnimation(tr, o, path, &error)) << error;
  const LoadedGif gif(path);
  ASSERT_TRUE(gif.ok());
  ASSERT_EQ(gif.frames(), ExpectedFrames(20.0, 5.0, 10.0));
  ASSERT_EQ(gif.frames(), 11);
  EXPECT_EQ(gif.file().SWidth, 400);
  EXPECT_EQ(gif.file().SHeight, 360);
  ASSERT_NE(gif.file().SColorMap, nullptr);
  EXPECT_EQ(gif.file().SColorMap->ColorCount, 256);
  for (int k = 0; k < gif.frames(); ++k) {
    EXPECT_EQ(gif.DelayCs(k), 20) << k;  // 100 / fps
    EXPECT_EQ(gif.file().SavedImages[k].ImageDesc.Width, 400);
    EXPECT_EQ(gif.file().SavedImages[k].ImageDesc.Height, 360);
  }
  // Loops forever: NETSCAPE2.0 with loop count 0.
  const SavedImage& first = gif.file().SavedImages[0];
  bool loops = false;
  for (int b = 0; b + 1 < first.ExtensionBlockCount; ++b) {
    const ExtensionBlock& e = first.ExtensionBlocks[b];
    const ExtensionBlock& next = first.ExtensionBlocks[b + 1];
    if (e.Function == APPLICATION_EXT_FUNC_CODE && e.ByteCount == 11 &&
        std::memcmp(e.Bytes, "NETSCAPE2.0", 11) == 0 && next.ByteCount == 3) {
      loops = next.Bytes[0] == 1 && next.Bytes[1] == 0 && next.Bytes[2] == 0;
    }
  }
  EXPECT_TRUE(loops);
  // Every frame shares the snapshot's axes at the animation's size.
  SnapshotOptions frame = o.frame;
  frame.width = o.width;
  frame.height = o.height;
  const FigureTransform t = ComputeSnapshotTransform(tr, frame);
  for (int k : {0, 4, 7, 10}) {
    for (int i = 0; i < 4; ++i) {
      const uint32_t at = gif.Rgb(k, t.ToPixel(TruePosition(i, 2.0 * k)));
      EXPECT_TRUE(Near(at, kColours[i], 6))
          << "frame " << k << " vehicle " << i << std::hex << ": " << at;
    }
  }
  // Vehicle 0 moves: where it is at the end is not its colour in the first frame.
  const Eigen::Vector2d end = t.ToPixel(TruePosition(0, 20.0));
  EXPECT_FALSE(Near(gif.Rgb(0, end), kColours[0], 6)) << std::hex << gif.Rgb(0, end);
  EXPECT_TRUE(Near(gif.Rgb(10, end), kColours[0], 6));
  EXPECT_EQ(gif.Rgb(5, t.ToPixel({-37, -37})), kWhite);
  // Deterministic.
  const std::string again = TempPath("run_again.gif");
  ASSERT_TRUE(WriteAnimation(tr, o, again, &error)) << error;
  EXPECT_EQ(ReadBytes(again), ReadBytes(path));
}

TEST(WriteAnimationTest, FrameCountAndDelayRounding) {
  const RunTrace tr = HoldingPattern();
  AnimationOptions o;
  o.width = o.height = 64;
  std::string error;
  const std::string path = TempPath("count.gif");
  // 20 s * 3 fps / 7 = 8.57 intervals: frames at 0, 7/3, ..., 56/3 s; round(100 / 3) = 33.
  o.fps = 3.0;
  o.speedup = 7.0;
  ASSERT_TRUE(WriteAnimation(tr, o, path, &error)) << error;
  {
    const LoadedGif gif(path);
    ASSERT_TRUE(gif.ok());
    EXPECT_EQ(gif.frames(), 9);
    EXPECT_EQ(gif.DelayCs(3), 33);
  }
  // A single-sample run is one frame; a very high fps still delays 1 cs.
  RunTrace still = Standing({{0, 0}});
  still.times = {0.0};
  still.positions[0].resize(1);
  still.headings[0].resize(1);
  still.roles[0].resize(1);
  o.fps = 1000.0;
  ASSERT_TRUE(WriteAnimation(still, o, path, &error)) << error;
  {
    const LoadedGif gif(path);
    ASSERT_TRUE(gif.ok());
    EXPECT_EQ(gif.frames(), 1);
    EXPECT_EQ(gif.DelayCs(0), 1);
  }
}

TEST(WriteAnimationTest, RejectsBadArguments) {
  const RunTrace tr = HoldingPattern();
  std::string error;
  const auto rejects = [&](const AnimationOptions& o, const std::string& path,
                           const std::string& expected) {
    error.clear();
    EXPECT_FALSE(WriteAnimation(tr, o, path, &error)) << expected;
    EXPECT_NE(error.find(expected), std::string::npos) << "want '" << expected << "' in: " << error;
  };
  AnimationOptions o;
  o.fps = 0.0;
  rejects(o, TempPath("a.gif"), "options.fps = 0");
  o.fps = -2.0;
  rejects(o, TempPath("a.gif"), "options.fps = -2");
  o.fps = NAN;
  rejects(o, TempPath("a.gif"), "options.fps");
  o = AnimationOptions();
  o.speedup = 0.0;
  rejects(o, TempPath("a.gif"), "options.speedup = 0");
  o = AnimationOptions();
  o.width = 15;
  rejects(o, TempPath("a.gif"), "options.width = 15");
  o = AnimationOptions();
  o.height = 4097;
  rejects(o, TempPath("a.gif"), "options.height = 4097");
  o = AnimationOptions();
  o.frame.view = Eigen::Vector4d(0, NAN, 0, 1);
  rejects(o, TempPath("a.gif"), "options.frame.view");
  o = AnimationOptions();
  o.speedup = 1e-4;  // 2e6 frames
  rejects(o, TempPath("a.gif"), "raise options.speedup");
  const std::string avi = TempPath("a.avi");
  rejects(AnimationOptions(), avi, avi);
  rejects(AnimationOptions(), avi, ".gif or .mp4");
  rejects(AnimationOptions(), TempPath("noextension"), ".gif or .mp4");
  o = AnimationOptions();
  o.width = 641;
  rejects(o, TempPath("a.mp4"), "even");
  rejects(AnimationOptions(), "/nonexistent-dir/a.gif", "/nonexistent-dir/a.gif");
  EXPECT_FALSE(WriteAnimation(RunTrace(), AnimationOptions(), TempPath("a.gif"), nullptr));
}

// Sets PATH for the scope.
class ScopedPath {
 public:
  explicit ScopedPath(const std::string& path) {
    const char* old = std::getenv("PATH");
    had_ = old != nullptr;
    if (had_) old_ = old;
    setenv("PATH", path.c_str(), 1);
  }
  ~ScopedPath() {
    if (had_) {
      setenv("PATH", old_.c_str(), 1);
    } else {
      unsetenv("PATH");
    }
  }
  ScopedPath(const ScopedPath&) = delete;
  ScopedPath& operator=(const ScopedPath&) = delete;

 private:
  bool had_ = false;
  std::string old_;
};

bool FfmpegOnPath() {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return false;
  const std::string dirs = path;
  for (size_t begin = 0; begin <= dirs.size();) {
    const size_t end = std::min(dirs.find(':', begin), dirs.size());
    const std::string file = (end == begin ? "." : dirs.substr(begin, end - begin)) + "/ffmpeg";
    if (access(file.c_str(), X_OK) == 0) return true;
    begin = end + 1;
  }
  return false;
}

// A directory holding an executable `ffmpeg` shell script with `body`.
std::string FakeFfmpegDir(const std::string& name, const std::string& body) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / name;
  std::filesystem::create_directories(dir);
  const std::filesystem::path script = dir / "ffmpeg";
  std::ofstream(script) << "#!/bin/sh\n" << body;
  std::filesystem::permissions(script, std::filesystem::perms::owner_all);
  return dir.string();
}

TEST(WriteAnimationTest, Mp4NeedsFfmpegOnPath) {
  const RunTrace tr = HoldingPattern();
  AnimationOptions o;
  o.width = 64;
  o.height = 48;
  o.speedup = 40.0;
  const std::string path = TempPath("run.mp4");
  std::string error;
  {
    const ScopedPath empty(::testing::TempDir() + "/no-such-directory");
    EXPECT_FALSE(WriteAnimation(tr, o, path, &error));
    EXPECT_NE(error.find(path + ": MP4 needs ffmpeg on PATH (Debian package ffmpeg)"),
              std::string::npos)
        << error;
    EXPECT_NE(error.find(".gif"), std::string::npos) << error;
  }
  if (!FfmpegOnPath()) {
    error.clear();
    EXPECT_FALSE(WriteAnimation(tr, o, path, &error));
    EXPECT_NE(error.find("needs ffmpeg on PATH"), std::string::npos) << error;
    GTEST_SKIP() << "ffmpeg is not on PATH: MP4 encoding not tested";
  }
  std::filesystem::remove(path);
  ASSERT_TRUE(WriteAnimation(tr, o, path, &error)) << error;
  EXPECT_TRUE(std::filesystem::exists(path));
  EXPECT_GT(std::filesystem::file_size(path), 0u);
}

TEST(WriteAnimationTest, Mp4PipesRawRgbFramesToFfmpeg) {
  const RunTrace tr = HoldingPattern();
  AnimationOptions o;
  o.width = 64;
  o.height = 48;
  o.fps = 5.0;
  o.speedup = 10.0;
  const std::string path = TempPath("fake.mp4");
  // Records its arguments, then copies stdin into its last argument (the output path).
  const std::string dir =
      FakeFfmpegDir("fake_ffmpeg",
                    "printf '%s\\n' \"$@\" > \"$0.args\"\nfor last; do :; done\n"
                    "exec /bin/cat > \"$last\"\n");
  std::string error;
  {
    const ScopedPath fake(dir);
    ASSERT_TRUE(WriteAnimation(tr, o, path, &error)) << error;
  }
  const std::string raw = ReadBytes(path);
  EXPECT_EQ(raw.size(), 64u * 48u * 3u * 11u);  // RGB24 x 11 frames
  ASSERT_GE(raw.size(), 3u);
  EXPECT_EQ(raw.substr(0, 3), std::string(3, '\xFF'));  // the top-left corner is background
  const std::string args = ReadBytes(dir + "/ffmpeg.args");
  for (const char* expected : {"-f\nrawvideo\n", "-pix_fmt\nrgb24\n", "-s\n64x48\n", "-r\n5\n",
                               "-i\n-\n", "-pix_fmt\nyuv420p\n", "-vcodec\nlibx264\n"}) {
    EXPECT_NE(args.find(expected), std::string::npos) << expected << " in:\n" << args;
  }
  // ffmpeg wrote a hidden .mp4 beside the target, renamed over it once complete.
  const std::string written = args.substr(args.rfind('\n', args.size() - 2) + 1);
  const std::filesystem::path staged(written.substr(0, written.size() - 1));
  EXPECT_EQ(staged.parent_path(), std::filesystem::path(path).parent_path()) << args;
  EXPECT_EQ(staged.extension(), ".mp4") << args;
  EXPECT_EQ(staged.filename().string().rfind(".fleetrhc_snapshot_fake.tmp-", 0), 0u) << args;
  EXPECT_FALSE(std::filesystem::exists(staged));
}

TEST(WriteAnimationTest, Mp4FailsCleanlyWhenFfmpegFails) {
  const RunTrace tr = HoldingPattern();
  AnimationOptions o;
  o.width = 400;  // frames larger than a pipe's buffer: writes fail with EPIPE, not SIGPIPE
  o.height = 400;
  o.speedup = 20.0;
  const std::string path = TempPath("failed.mp4");
  const std::string dir = FakeFfmpegDir("failing_ffmpeg", "exit 3\n");
  std::string error;
  {
    const ScopedPath fake(dir);
    EXPECT_FALSE(WriteAnimation(tr, o, path, &error));
  }
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("ffmpeg stopped reading frames"), std::string::npos) << error;
  EXPECT_FALSE(std::filesystem::exists(path));
  // An ffmpeg that reads everything but fails reports its exit status.
  const std::string draining = FakeFfmpegDir("draining_ffmpeg", "/bin/cat > /dev/null\nexit 4\n");
  {
    const ScopedPath fake(draining);
    EXPECT_FALSE(WriteAnimation(tr, o, path, &error));
  }
  EXPECT_NE(error.find(path + ": ffmpeg failed (exit status 4"), std::string::npos) << error;
  EXPECT_FALSE(std::filesystem::exists(path));
}

// Example figures of the holding pattern with a joining outsider and a spell of manual
// control: a snapshot at 14 s (PNG and SVG) and the run as a GIF.
TEST(WriteSnapshotTest, DemoFigures) {
  const char* env = std::getenv("FLEETRHC_VIZ_DEMO_DIR");
  const std::string dir = env != nullptr && *env != '\0' ? env : ::testing::TempDir();
  std::filesystem::create_directories(dir);
  const RunTrace tr = HoldingPattern(true);
  const std::string png = dir + "/holding_pattern_t14.png", svg = dir + "/holding_pattern_t14.svg";
  const std::string gif = dir + "/holding_pattern.gif";
  std::string error;
  SnapshotOptions snapshot;
  snapshot.trail_s = 8.0;
  ASSERT_TRUE(WriteSnapshot(tr, 14.0, snapshot, svg, png, &error)) << error;
  AnimationOptions animation;
  animation.fps = 10.0;
  animation.speedup = 4.0;
  animation.frame.trail_s = 8.0;
  ASSERT_TRUE(WriteAnimation(tr, animation, gif, &error)) << error;
  const LoadedPng image(png);
  EXPECT_TRUE(image.ok());
  const LoadedGif frames(gif);
  ASSERT_TRUE(frames.ok());
  EXPECT_EQ(frames.frames(), ExpectedFrames(20.0, 10.0, 4.0));
}

}  // namespace
}  // namespace fleetrhc
