// Sweep files: the product of the axes, each condition's config with its values set, and
// errors that name the axis.
#include "fleetrhc/io/sweep.h"

#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "fleetrhc/io/config.h"
#include "fleetrhc/models/builtin_models.h"
#include "io/bad_configs.h"

namespace fleetrhc {
namespace {

namespace fs = std::filesystem;

class SweepTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("fleetrhc_sweep_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    std::ofstream(dir_ / "base.yaml") << testing::kValidConfig;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Sweep(const std::string& axes) {
    const fs::path p = dir_ / "sweep.yaml";
    std::ofstream(p) << "config: base.yaml\naxes:\n" << axes
                     << "certify:\n  r_min: 25\n  r_max: 40\n";
    return p.string();
  }
  fs::path dir_;
};

TEST_F(SweepTest, ConditionsAreTheProductWithEachValueSet) {
  const SweepSpec spec =
      LoadSweep(Sweep("  wind_speed: [0, 5]\n  wind_toward_deg: [0, 90, 180]\n  safety.rho_min: [4, 6]\n"));
  const std::vector<SweepCondition> conditions = ExpandSweep(spec);
  ASSERT_EQ(conditions.size(), 12u);
  EXPECT_EQ(conditions[1].values, (std::vector<double>{0, 0, 6}));  // the last axis fastest
  EXPECT_EQ(conditions[11].label, "wind_speed = 5, wind_toward_deg = 180, safety.rho_min = 6");
  // Condition (5 m/s toward 90 deg, rho_min 4): the wind moves a drone at theta = 0 north.
  const Config c = ParseConfig(conditions[8].config_text, "condition");
  EXPECT_EQ(c.problem.safety.rho_min, 4.0);
  Eigen::VectorXd xdot(4);
  c.fleet->model(0).Dynamics(Eigen::Vector4d(0.0, 0.0, 14.0, 0.0), Eigen::Vector2d::Zero(), xdot);
  EXPECT_NEAR(xdot(0), 14.0, 1e-9);
  EXPECT_NEAR(xdot(1), 5.0, 1e-9);
  EXPECT_EQ(spec.r_min, 25.0);
  EXPECT_EQ(spec.r_max, 40.0);
}

// A calm has no direction: its conditions are one problem (one config text, certified once
// by `fleetrhc sweep`); any wind keeps its direction.
TEST_F(SweepTest, CalmConditionsAreOneProblem) {
  const std::vector<SweepCondition> c =
      ExpandSweep(LoadSweep(Sweep("  wind_speed: [0, 2]\n  wind_toward_deg: [0, 90]\n")));
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[0].config_text, c[1].config_text);
  EXPECT_NE(c[0].label, c[1].label);
  EXPECT_NE(c[2].config_text, c[3].config_text);
  const Config windy = ParseConfig(c[3].config_text, "condition");
  Eigen::VectorXd xdot(4);
  windy.fleet->model(0).Dynamics(Eigen::Vector4d(0.0, 0.0, 14.0, 0.0), Eigen::Vector2d::Zero(), xdot);
  EXPECT_NEAR(xdot(1), 2.0, 1e-9);  // toward 90 deg: north
}

TEST_F(SweepTest, BadAxesAreNamed) {
  auto message = [&](const std::string& axes) {
    try {
      LoadSweep(Sweep(axes));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("  safety.rho_min: [4, 30]\n").find("safety.rho_min = 30"), std::string::npos);
  EXPECT_NE(message("  grid.nothing.here: [1]\n").find("grid.nothing"), std::string::npos);
  EXPECT_NE(message("  wind_speed: []\n").find("expected values"), std::string::npos);
  EXPECT_NE(message("  wind_speed: [500]\n").find("at most 100 m/s"), std::string::npos);
}

}  // namespace
}  // namespace fleetrhc
