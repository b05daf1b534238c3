// The trajectory figure: its data from a rollout (paths, headings, binding points), the
// data-to-pixel transform, and the SVG/PNG files Cairo writes.
#include "fleetrhc/viz/trajectory_figure.h"

#include <cairo.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "test_util.h"
#include "viz/png_pixels.h"

namespace fleetrhc {
namespace {

using test::LoadedPng;
using test::ReadBytes;
using test::UnicycleState;

constexpr double kPi = std::numbers::pi;

std::string TempPath(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / ("fleetrhc_viz_" + name)).string();
}


uint32_t BigEndian32(const std::string& bytes, size_t offset) {
  uint32_t v = 0;
  for (size_t b = 0; b < 4; ++b) v = (v << 8) | static_cast<unsigned char>(bytes[offset + b]);
  return v;
}

// Two paper drones flying head-on along parallel lines `offset` m apart, 23 m apart along x
// (separation_test.cc): the closest approach is inside step 3, between grid points.
Eigen::VectorXd HeadOnZeta(double offset) {
  Eigen::VectorXd zeta(8);
  zeta << UnicycleState(-11.5, -offset / 2, 16.0, 0.0), UnicycleState(11.5, offset / 2, 16.0, kPi);
  return zeta;
}

TEST(MakeTrajectoryFigureTest, PathsAndHeadingsAreTheRollouts) {
  const Fleet fleet = test::MakePaperFleet(4);
  const TimeGrid grid = test::PaperGrid();
  std::mt19937 rng(7);
  FleetTrajectory t(fleet, grid);
  t.Compute(test::RandomInitialState(fleet, &rng), test::RandomControls(fleet, grid.steps(), &rng));
  const int last = 15;
  const SeparationSummary binding = SummarizeSeparation(t, last, SeparationKind::kGrid);
  const TrajectoryFigure f = MakeTrajectoryFigure(t, last, binding, SeparationKind::kGrid);
  ASSERT_EQ(f.vehicles.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const FigureVehicle& v = f.vehicles[i];
    EXPECT_EQ(v.label, "vehicle " + std::to_string(i));
    EXPECT_EQ(v.heading, t.State(i, 0)(3));  // theta
    ASSERT_EQ(v.path.size(), static_cast<size_t>(last + 1));
    for (int k = 0; k <= last; ++k) {
      EXPECT_EQ(v.path[k].x(), t.Position(i, k, 0));
      EXPECT_EQ(v.path[k].y(), t.Position(i, k, 1));
    }
  }
  // kGrid: the binding points are the pair's positions at the binding grid point.
  EXPECT_EQ(f.binding_i, binding.vehicle_i);
  EXPECT_EQ(f.binding_j, binding.vehicle_j);
  EXPECT_EQ(f.binding_point_i, f.vehicles[binding.vehicle_i].path[binding.step]);
  EXPECT_EQ(f.binding_point_j, f.vehicles[binding.vehicle_j].path[binding.step]);
  EXPECT_NEAR(f.binding_distance, std::sqrt(binding.distance_squared), 1e-12);
  EXPECT_NEAR((f.binding_point_i - f.binding_point_j).norm(), f.binding_distance, 1e-9);
  EXPECT_NE(f.subtitle.find("(grid)"), std::string::npos) << f.subtitle;
}

TEST(MakeTrajectoryFigureTest, ContinuousBindingPointsAreInterpolated) {
  const Fleet fleet = test::MakePaperFleet(2);
  const TimeGrid grid = test::PaperGrid();
  FleetTrajectory t(fleet, grid);
  t.Compute(HeadOnZeta(3.0), Eigen::VectorXd::Zero(fleet.total_control_dim(grid.steps())));
  const int last = grid.steps();
  const SeparationSummary binding = SummarizeSeparation(t, last, SeparationKind::kContinuous);
  ASSERT_EQ(binding.step, 3);
  ASSERT_GT(binding.segment_parameter, 0.1);
  ASSERT_LT(binding.segment_parameter, 0.9);
  const TrajectoryFigure f = MakeTrajectoryFigure(t, last, binding, SeparationKind::kContinuous);
  const double s = binding.segment_parameter;
  const int k = binding.step;
  for (int a = 0; a < 2; ++a) {
    EXPECT_NEAR(f.binding_point_i(a), (1 - s) * t.Position(0, k, a) + s * t.Position(0, k + 1, a),
                1e-12);
    EXPECT_NEAR(f.binding_point_j(a), (1 - s) * t.Position(1, k, a) + s * t.Position(1, k + 1, a),
                1e-12);
  }
  // Not at a grid point: strictly closer than either neighbouring sample.
  EXPECT_LT((f.binding_point_i - f.binding_point_j).norm(),
            (f.vehicles[0].path[k] - f.vehicles[1].path[k]).norm());
  EXPECT_NEAR((f.binding_point_i - f.binding_point_j).norm(), std::sqrt(binding.distance_squared),
              1e-9);
  EXPECT_NEAR(f.binding_distance, 3.0, 1e-9);  // parallel lines 3 m apart
  EXPECT_NE(f.subtitle.find("(continuous)"), std::string::npos) << f.subtitle;
}

TEST(MakeTrajectoryFigureTest, HeadingFromVelocityAndThreeDimensionalProjection) {
  std::mt19937 rng(3);
  {
    const Fleet fleet = test::MakeMixed2dFleet();  // unicycle, double integrator, bicycle
    const TimeGrid grid(2.0, 10, 2.0);
    FleetTrajectory t(fleet, grid);
    t.Compute(test::RandomInitialState(fleet, &rng), test::RandomControls(fleet, 10, &rng));
    const SeparationSummary binding = SummarizeSeparation(t, 10, SeparationKind::kGrid);
    const TrajectoryFigure f = MakeTrajectoryFigure(t, 10, binding, SeparationKind::kGrid);
    const auto x1 = t.State(1, 0);  // (px, py, vx, vy)
    EXPECT_DOUBLE_EQ(f.vehicles[1].heading, std::atan2(x1(3), x1(2)));
    EXPECT_EQ(f.vehicles[2].heading, t.State(2, 0)(2));  // bicycle: (px, py, theta, v)
  }
  {
    const Fleet fleet = test::MakeMixed3dFleet();  // fixed wing, double integrator 3-D
    const TimeGrid grid(2.0, 10, 2.0);
    FleetTrajectory t(fleet, grid);
    t.Compute(test::RandomInitialState(fleet, &rng), test::RandomControls(fleet, 10, &rng));
    const SeparationSummary binding = SummarizeSeparation(t, 10, SeparationKind::kContinuous);
    const TrajectoryFigure f = MakeTrajectoryFigure(t, 10, binding, SeparationKind::kContinuous);
    for (int i = 0; i < 2; ++i) {
      for (int k = 0; k <= 10; ++k) {
        EXPECT_EQ(f.vehicles[i].path[k], Eigen::Vector2d(t.Position(i, k, 0), t.Position(i, k, 1)));
      }
    }
    EXPECT_EQ(f.vehicles[0].heading, t.State(0, 0)(4));  // psi
    // The annotated distance is the 3-D one, not the projected one.
    EXPECT_NEAR(f.binding_distance, std::sqrt(binding.distance_squared), 1e-12);
    EXPECT_LE((f.binding_point_i - f.binding_point_j).norm(), f.binding_distance + 1e-9);
  }
}

TEST(MakeTrajectoryFigureTest, RejectsBadSteps) {
  const Fleet fleet = test::MakePaperFleet(2);
  const TimeGrid grid = test::PaperGrid();
  FleetTrajectory t(fleet, grid);
  t.Compute(HeadOnZeta(0.0), Eigen::VectorXd::Zero(fleet.total_control_dim(grid.steps())));
  const SeparationSummary none;  // vehicle_i = -1: no binding pair
  const TrajectoryFigure f = MakeTrajectoryFigure(t, 5, none, SeparationKind::kGrid);
  EXPECT_EQ(f.binding_i, -1);
  EXPECT_EQ(f.vehicles[0].path.size(), 6u);
  EXPECT_THROW(MakeTrajectoryFigure(t, grid.steps() + 1, none, SeparationKind::kGrid),
               std::invalid_argument);
  EXPECT_THROW(MakeTrajectoryFigure(t, -1, none, SeparationKind::kGrid), std::invalid_argument);
  SeparationSummary late;
  late.vehicle_i = 0;
  late.vehicle_j = 1;
  late.step = 5;  // a segment 5..6 is past last_step = 5
  EXPECT_THROW(MakeTrajectoryFigure(t, 5, late, SeparationKind::kContinuous),
               std::invalid_argument);
}

// Two vertical paths 10 m apart and the binding segment between them, horizontal at y = 5.
TrajectoryFigure TwoLanes() {
  TrajectoryFigure f;
  f.title = "two lanes";
  f.subtitle = "test";
  for (double x : {0.0, 10.0}) {
    FigureVehicle v;
    for (int k = 0; k <= 10; ++k) v.path.emplace_back(x, k);
    v.heading = kPi / 2;
    v.label = x == 0.0 ? "left" : "right";
    f.vehicles.push_back(v);
  }
  f.binding_i = 0;
  f.binding_j = 1;
  f.binding_point_i = Eigen::Vector2d(0.0, 5.0);
  f.binding_point_j = Eigen::Vector2d(10.0, 5.0);
  f.binding_distance = 10.0;
  return f;
}

TEST(ComputeTransformTest, EqualAspectAndDataInsideThePlot) {
  TrajectoryFigure f = TwoLanes();
  f.vehicles[1].path.back() = Eigen::Vector2d(40.0, -3.0);  // a wide, short extent
  const FigureTransform t = ComputeTransform(f, kFigureWidth, kFigureHeight);
  const Eigen::Vector2d o = t.ToPixel({0.0, 0.0});
  const Eigen::Vector2d ex = t.ToPixel({1.0, 0.0}) - o, ey = t.ToPixel({0.0, 1.0}) - o;
  EXPECT_NEAR(ex.x(), t.scale, 1e-12);
  EXPECT_NEAR(ey.y(), -t.scale, 1e-12);  // y up
  EXPECT_EQ(ex.y(), 0.0);
  EXPECT_EQ(ey.x(), 0.0);
  EXPECT_NEAR((t.x_max - t.x_min) * t.scale, t.plot_width, 1e-9);
  EXPECT_NEAR((t.y_max - t.y_min) * t.scale, t.plot_height, 1e-9);
  EXPECT_GT(t.plot_top, 0.0);
  EXPECT_LE(t.plot_left + t.plot_width, kFigureWidth);
  EXPECT_LE(t.plot_top + t.plot_height, kFigureHeight);
  // Every point inside the plot with a margin, and the data fill its wider dimension.
  double lo = kFigureWidth, hi = 0.0;
  for (const FigureVehicle& v : f.vehicles) {
    for (const Eigen::Vector2d& p : v.path) {
      const Eigen::Vector2d q = t.ToPixel(p);
      EXPECT_GT(q.x(), t.plot_left + 20.0);
      EXPECT_LT(q.x(), t.plot_left + t.plot_width - 20.0);
      EXPECT_GT(q.y(), t.plot_top + 20.0);
      EXPECT_LT(q.y(), t.plot_top + t.plot_height - 20.0);
      lo = std::min(lo, q.x());
      hi = std::max(hi, q.x());
    }
  }
  EXPECT_GT(hi - lo, 0.8 * t.plot_width);
}

TEST(ComputeTransformTest, DegenerateData) {
  TrajectoryFigure empty;
  const FigureTransform t0 = ComputeTransform(empty);
  EXPECT_TRUE(std::isfinite(t0.scale));
  EXPECT_GT(t0.scale, 0.0);
  TrajectoryFigure point;
  point.vehicles.push_back({{Eigen::Vector2d(3.0, 4.0)}, 0.0, "p"});
  const FigureTransform t1 = ComputeTransform(point);
  const Eigen::Vector2d q = t1.ToPixel({3.0, 4.0});
  EXPECT_NEAR(q.x(), t1.plot_left + 0.5 * t1.plot_width, 1e-9);
  EXPECT_NEAR(q.y(), t1.plot_top + 0.5 * t1.plot_height, 1e-9);
}

TEST(WriteFigureTest, WritesPngAndSvg) {
  const TrajectoryFigure f = TwoLanes();
  const std::string png = TempPath("two_lanes.png"), svg = TempPath("two_lanes.svg");
  std::string error;
  ASSERT_TRUE(WriteFigure(f, svg, png, &error)) << error;

  const std::string bytes = ReadBytes(png);
  ASSERT_GT(bytes.size(), 33u);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(bytes.substr(12, 4), "IHDR");
  EXPECT_EQ(BigEndian32(bytes, 16), 800u);
  EXPECT_EQ(BigEndian32(bytes, 20), 800u);

  const std::string text = ReadBytes(svg);
  EXPECT_EQ(text.rfind("<?xml", 0), 0u) << text.substr(0, 80);
  EXPECT_NE(text.find("<svg"), std::string::npos);
  EXPECT_NE(text.find("width=\"800pt\""), std::string::npos);
  EXPECT_NE(text.find("height=\"800pt\""), std::string::npos);
  EXPECT_NE(text.find("</svg>"), std::string::npos);

  // Deterministic: the same figure gives the same bytes.
  const std::string png2 = TempPath("two_lanes_again.png"), svg2 = TempPath("two_lanes_again.svg");
  ASSERT_TRUE(WriteFigure(f, svg2, png2, &error)) << error;
  EXPECT_EQ(ReadBytes(png2), bytes);
  EXPECT_EQ(ReadBytes(svg2), text);

  // Only one format when the other path is empty.
  const std::string only = TempPath("only.png");
  std::filesystem::remove(only);
  ASSERT_TRUE(WriteFigure(f, "", only, &error)) << error;
  EXPECT_TRUE(std::filesystem::exists(only));
  EXPECT_TRUE(WriteFigure(f, "", "", &error));
}

TEST(WriteFigureTest, PixelsAreWhereTheTransformSays) {
  const TrajectoryFigure f = TwoLanes();
  const std::string png = TempPath("pixels.png");
  std::string error;
  ASSERT_TRUE(WriteFigure(f, "", png, &error)) << error;
  const LoadedPng image(png);
  ASSERT_TRUE(image.ok());
  ASSERT_EQ(image.width(), 800);
  ASSERT_EQ(image.height(), 800);
  const FigureTransform t = ComputeTransform(f, image.width(), image.height());
  const auto at = [&](const Eigen::Vector2d& p) {
    const Eigen::Vector2d q = t.ToPixel(p);
    return image.Rgb(static_cast<int>(q.x()), static_cast<int>(q.y()));
  };
  constexpr uint32_t kWhite = 0xFFFFFF;
  EXPECT_NE(at(f.vehicles[0].path[0]), kWhite);  // the first vehicle's arrow
  EXPECT_NE(at(f.vehicles[1].path[0]), kWhite);
  EXPECT_NE(at(f.vehicles[0].path[8]), kWhite);  // a dot on its path
  // The binding segment's midpoint is red.
  const uint32_t mid = at(0.5 * (f.binding_point_i + f.binding_point_j));
  EXPECT_GT((mid >> 16) & 0xFF, 0xB0u) << std::hex << mid;
  EXPECT_LT((mid >> 8) & 0xFF, 0x40u) << std::hex << mid;
  EXPECT_LT(mid & 0xFF, 0x40u) << std::hex << mid;
  // Empty plot area (between the lanes and the grid lines, away from the binding segment) is
  // background.
  EXPECT_EQ(at({4.5, 8.5}), kWhite);
  // The vehicles have different colours.
  EXPECT_NE(at(f.vehicles[0].path[8]), at(f.vehicles[1].path[8]));
}

TEST(WriteFigureTest, RendersAFigureWithoutData) {
  TrajectoryFigure f;
  f.initial_separation_r = 23.0;
  std::string error;
  EXPECT_TRUE(WriteFigure(f, TempPath("empty.svg"), TempPath("empty.png"), &error)) << error;
  f.vehicles.push_back({{Eigen::Vector2d(NAN, 0.0), Eigen::Vector2d(1.0, 1.0)}, NAN, "nan"});
  EXPECT_TRUE(WriteFigure(f, "", TempPath("nan.png"), &error)) << error;
}

TEST(WriteFigureTest, UnwritablePathFailsNamingIt) {
  const TrajectoryFigure f = TwoLanes();
  std::string error;
  EXPECT_FALSE(WriteFigure(f, "", "/nonexistent-dir/x.png", &error));
  EXPECT_NE(error.find("/nonexistent-dir/x.png"), std::string::npos) << error;
  error.clear();
  EXPECT_FALSE(WriteFigure(f, "/nonexistent-dir/x.svg", "", &error));
  EXPECT_NE(error.find("/nonexistent-dir/x.svg"), std::string::npos) << error;
  EXPECT_FALSE(WriteFigure(f, "/nonexistent-dir/x.svg", "", nullptr));
}

}  // namespace
}  // namespace fleetrhc
