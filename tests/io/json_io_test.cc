#include "fleetrhc/io/json_io.h"

#include <cmath>

#include <gtest/gtest.h>

#include "fleetrhc/models/builtin_models.h"

namespace fleetrhc {
namespace {

using nlohmann::json;

Fleet TwoDrones() {
  auto m = std::make_shared<UnicycleModel>();
  return Fleet({m, m});
}

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(JsonIoTest, InitialStatesRoundTrip) {
  const Fleet fleet = TwoDrones();
  Eigen::VectorXd zeta(8);
  zeta << 1, 2, 13, 0.5, -3, 4, 16, -1;
  const json doc = InitialStatesToJson(fleet, zeta, 23.0);
  const InitialStates back = ParseInitialStates(doc, fleet, "z.json");
  EXPECT_EQ(back.zeta, zeta);
  ASSERT_TRUE(back.r.has_value());
  EXPECT_EQ(*back.r, 23.0);
}

TEST(JsonIoTest, ControlsRoundTripInTheContractLayout) {
  const Fleet fleet = TwoDrones();
  const int N = 3;
  Eigen::VectorXd u(fleet.total_control_dim(N));
  for (int i = 0; i < u.size(); ++i) u(i) = 0.01 * i;
  const json doc = ControlsToJson(fleet, N, u);
  // {"controls": [[[a, delta] per step] per vehicle]}
  EXPECT_EQ(doc["controls"].size(), 2u);
  EXPECT_EQ(doc["controls"][1].size(), 3u);
  EXPECT_DOUBLE_EQ(doc["controls"][1][2][1].get<double>(), u(fleet.control_offset(1, N) + 2 * 2 + 1));
  EXPECT_EQ(ParseControls(doc, fleet, N, "u.json"), u);
}

TEST(JsonIoTest, BadDocumentsNameTheFileAndEntry) {
  const Fleet fleet = TwoDrones();
  EXPECT_NE(MessageOf([&] { ParseInitialStates(json::parse(R"({"state": []})"), fleet, "z.json"); })
                .find("z.json: missing key 'states'"),
            std::string::npos);
  const std::string wrong_count =
      MessageOf([&] { ParseInitialStates(json::parse(R"({"states": [[1,2,13,0]]})"), fleet, "z.json"); });
  EXPECT_NE(wrong_count.find("found 1 entries"), std::string::npos) << wrong_count;
  EXPECT_NE(wrong_count.find("2 vehicles"), std::string::npos) << wrong_count;
  const std::string short_state = MessageOf([&] {
    ParseInitialStates(json::parse(R"({"states": [[1,2,13,0],[1,2,13]]})"), fleet, "z.json");
  });
  EXPECT_NE(short_state.find("states[1]"), std::string::npos) << short_state;
  EXPECT_NE(short_state.find("expected a list of 4 numbers"), std::string::npos) << short_state;
  const std::string text = MessageOf([&] {
    ParseInitialStates(json::parse(R"({"states": [[1,2,13,0],[1,"x",13,0]]})"), fleet, "z.json");
  });
  EXPECT_NE(text.find("states[1] (unicycle)[1]: found \"x\": expected a number"), std::string::npos)
      << text;
  const std::string steps = MessageOf([&] {
    ParseControls(json::parse(R"({"controls": [[[0,0]],[[0,0],[0,0]]]})"), fleet, 2, "u.json");
  });
  EXPECT_NE(steps.find("controls[0]: found 1 steps: expected one input per step, N = 2"),
            std::string::npos)
      << steps;
  const std::string bad_r = MessageOf([&] {
    ParseInitialStates(json::parse(R"({"r": -1, "states": [[1,2,13,0],[1,2,13,0]]})"), fleet, "z.json");
  });
  EXPECT_NE(bad_r.find("z.json: r: found -1"), std::string::npos) << bad_r;
  EXPECT_NE(MessageOf([] { ReadJsonFile("/nonexistent.json"); }).find("/nonexistent.json"),
            std::string::npos);
}

TEST(JsonIoTest, RolloutReportAgreesWithTheTrajectory) {
  const Fleet fleet = TwoDrones();
  const TimeGrid grid(7.0, 35, 7.0);
  // Head-on, 23 m apart, no control: they meet at t = 23 / 32 s, between samples.
  Eigen::VectorXd zeta(8);
  zeta << -11.5, 0, 16, 0, 11.5, 0, 16, M_PI;
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(fleet.total_control_dim(35));
  FleetTrajectory t(fleet, grid);
  t.Compute(zeta, u);
  ProblemSpec spec;
  spec.safety.terminal_set.center = Eigen::Vector2d::Zero();
  const json report = RolloutReport(t, spec, {"a", "b"}, 1e-6);
  ASSERT_EQ(report["positions"].size(), 2u);
  ASSERT_EQ(report["positions"][0].size(), 36u);
  EXPECT_NEAR(report["positions"][0][35][0].get<double>(), -11.5 + 16 * 7.0, 1e-9);
  // Grid points: separations 23 - 6.4 k, the closest |23 - 6.4*4| = 2.6 m at k = 4.
  EXPECT_NEAR(report["min_distance_grid"].get<double>(), 2.6, 1e-9);
  EXPECT_EQ(report["binding_step"].get<int>(), 4);
  EXPECT_NEAR(report["min_distance_continuous"].get<double>(), 0.0, 1e-9);
  EXPECT_FALSE(report["feasible"].get<bool>());
  bool found_min_sep = false, found_terminal = false;
  for (const auto& v : report["violations"]) {
    found_min_sep |= v["kind"] == "min_separation";
    found_terminal |= v["kind"] == "terminal_region";  // they fly out of S: |p| = 100.5 < 150
  }
  EXPECT_TRUE(found_min_sep);
  EXPECT_FALSE(found_terminal);
  ASSERT_EQ(report["terminal_distances"].size(), 1u);
  EXPECT_NEAR(report["terminal_distances"][0]["distance"].get<double>(), 2 * 16 * 7.0 - 23, 1e-9);
}

}  // namespace
}  // namespace fleetrhc
