#include "fleetrhc/io/config.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "fleetrhc/models/builtin_models.h"
#include "io/bad_configs.h"

namespace fleetrhc {
namespace {

using testing::BadCase;
using testing::kValidConfig;
using testing::Mutate;



TEST(ConfigTest, PaperExampleEncodesSection5) {
  const Config c = LoadConfig(std::string(FLEETRHC_SOURCE_DIR) + "/examples/paper_drones.yaml");
  ASSERT_EQ(c.fleet->size(), 4);
  for (int i = 0; i < 4; ++i) {
    const auto* m = dynamic_cast<const UnicycleModel*>(&c.fleet->model(i));
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->params().v_min, 13.0);
    EXPECT_EQ(m->params().v_max, 16.0);
    EXPECT_EQ(m->params().accel_max, 0.5);
    EXPECT_NEAR(m->params().yaw_rate_max, 30.0 * M_PI / 180.0, 1e-15);
  }
  EXPECT_EQ(c.grid.steps(), 35);
  EXPECT_NEAR(c.grid.step(), 0.2, 1e-15);
  EXPECT_EQ(c.grid.sample_steps(), 35);
  EXPECT_EQ(c.grid.sample_time(), 7.0);
  EXPECT_EQ(c.problem.safety.rho_min, 4.0);
  EXPECT_EQ(c.problem.safety.r, 23.0);
  EXPECT_EQ(c.problem.safety.terminal_set.radius, 150.0);
  EXPECT_EQ(c.problem.safety.separation, SeparationKind::kGrid);
  EXPECT_EQ(c.vehicle_names[3], "drone_3");
}

TEST(ConfigTest, ParsesEverySection) {
  const Config c = ParseConfig(kValidConfig, "valid.yaml");
  ASSERT_EQ(c.fleet->size(), 3);
  EXPECT_EQ(c.fleet->model(2).Name(), "kinematic_bicycle");
  EXPECT_EQ(c.grid.steps(), 70);
  EXPECT_EQ(c.grid.sample_steps(), 35);
  EXPECT_EQ(c.problem.safety.separation, SeparationKind::kContinuous);
  EXPECT_EQ(c.problem.safety.terminal_set.center(1), 2.0);
  ASSERT_TRUE(c.problem.holding_pattern.has_value());
  EXPECT_EQ(c.problem.holding_pattern->radius, 120.0);
  EXPECT_EQ(c.problem.holding_pattern->center.size(), 2);
  EXPECT_EQ(c.problem.cost.type, CostType::kFormation);
  EXPECT_EQ(c.problem.cost.radius, 100.0);
}

// A uniform wind by speed and direction enters every model's kinematics: a unicycle at
// theta = 0 moves at (v + w_x, w_y).
TEST(ConfigTest, AmbientWindEntersTheModels) {
  const Config c = ParseConfig(Mutate("name: test\n", "name: test\nambient:\n  speed: 4\n  toward_deg: 90\n"),
                               "wind.yaml");
  Eigen::VectorXd xdot(4);
  c.fleet->model(0).Dynamics(Eigen::Vector4d(0.0, 0.0, 14.0, 0.0), Eigen::Vector2d::Zero(), xdot);
  EXPECT_NEAR(xdot(0), 14.0, 1e-12);
  EXPECT_NEAR(xdot(1), 4.0, 1e-12);
  c.fleet->model(2).Dynamics(Eigen::Vector4d(0.0, 0.0, 0.0, 3.0), Eigen::Vector2d::Zero(), xdot);
  EXPECT_NEAR(xdot(0), 3.0, 1e-12);  // the bicycle (a tug, a vessel in a current) drifts too
  EXPECT_NEAR(xdot(1), 4.0, 1e-12);
  const Config v = ParseConfig(Mutate("name: test\n", "name: test\nambient:\n  velocity: [-2, 1]\n"),
                               "wind.yaml");
  v.fleet->model(1).Dynamics(Eigen::Vector4d(0.0, 0.0, 13.0, M_PI / 2), Eigen::Vector2d::Zero(), xdot);
  EXPECT_NEAR(xdot(0), -2.0, 1e-12);
  EXPECT_NEAR(xdot(1), 14.0, 1e-12);
  // A double integrator's velocity is its state: an ambient drift has no meaning there.
  EXPECT_THROW(ParseConfig(std::string("ambient:\n  velocity: [1, 0]\n") +
                               Mutate("  - model: kinematic_bicycle\n    wheelbase: 2.0\n    v_min: -1\n    v_max: 5\n    accel_max: 1\n    steer_max_deg: 30\n",
                                      "  - model: double_integrator_2d\n    v_max: 5\n    accel_max: 1\n"),
                           "di.yaml"),
               InputError);
}

// safety.disturbance: the bound of the robust certificate (docs/robust.md), e = 1 m here.
TEST(ConfigTest, DisturbanceBoundIsParsed) {
  const Config c = ParseConfig(
      testing::WithDisturbance("    position_error: 0.25\n    gust: 0.1\n    model_error: 0.05\n"),
      "robust.yaml");
  const DisturbanceBound& b = c.problem.safety.disturbance;
  EXPECT_EQ(b.position_error, 0.25);
  EXPECT_EQ(b.gust, 0.1);
  EXPECT_EQ(b.model_error, 0.05);
  EXPECT_NEAR(b.Deviation(c.grid.sample_time()), 1.0, 1e-12);
  EXPECT_FALSE(ParseConfig(testing::kValidConfig, "plain.yaml").problem.safety.disturbance.active());
}

class BadConfigTest : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadConfigTest, RejectedWithAMessageNamingFileKeyAndExpectation) {
  const BadCase& c = GetParam();
  try {
    ParseConfig(c.text, "bad.yaml");
    FAIL() << c.label << ": accepted";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("bad.yaml", 0), 0u) << message;  // names the file first
    for (const std::string& s : c.expected) {
      EXPECT_NE(message.find(s), std::string::npos) << c.label << ": '" << s << "' not in: "
                                                    << message;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, BadConfigTest, ::testing::ValuesIn(testing::BadConfigCases()));

TEST(ConfigTest, LineNumbersPointAtTheKey) {
  try {
    ParseConfig(Mutate("v_max: 16", "v_max: fast"), "bad.yaml");
    FAIL();
  } catch (const InputError& e) {
    // v_max is on line 7 of kValid (line 1 is empty).
    EXPECT_EQ(std::string(e.what()).rfind("bad.yaml:7:", 0), 0u) << e.what();
  }
}

// The example in docs/config.md is a valid config (the docs stay true to the parser).
TEST(ConfigTest, DocumentedExampleParses) {
  std::ifstream in(std::string(FLEETRHC_SOURCE_DIR) + "/docs/config.md");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string doc = buffer.str();
  const size_t begin = doc.find("```yaml\n");
  ASSERT_NE(begin, std::string::npos);
  const size_t end = doc.find("```", begin + 8);
  ASSERT_NE(end, std::string::npos);
  const Config c = ParseConfig(doc.substr(begin + 8, end - begin - 8), "docs/config.md");
  EXPECT_EQ(c.fleet->size(), 4);
  EXPECT_EQ(c.problem.cost.type, CostType::kFormation);
  EXPECT_TRUE(c.problem.holding_pattern.has_value());
}

TEST(ConfigTest, MissingFileIsAnInputError) {
  EXPECT_THROW(LoadConfig("/nonexistent/config.yaml"), InputError);
  EXPECT_THROW(LoadConfig("/tmp"), InputError);
}

}  // namespace
}  // namespace fleetrhc
