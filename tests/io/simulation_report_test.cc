// summary.json as running totals (SimulationSummary): hand-made steps with known counts.
#include "fleetrhc/io/simulation_report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace fleetrhc {
namespace {

const std::string kSource = FLEETRHC_SOURCE_DIR;

StepRecord Step(int k, double delta, int vehicles, int members) {
  StepRecord s;
  s.step = k;
  s.time = k * delta;
  s.roles.assign(vehicles, Role::kOutsider);
  for (int i = 0; i < members; ++i) s.roles[i] = Role::kMember;
  s.report.feasible = true;
  s.report.solve_time_s = 0.01 * (k + 1);
  s.report.total_time_s = 0.02 * (k + 1);
  s.min_member_distance_at_sample = 30.0 - k;
  return s;
}

TEST(SimulationSummaryTest, CountsFallbacksHoldsEventsAndSourcesAsTheyArrive) {
  ScenarioFile file = LoadScenario(kSource + "/examples/paper_join.yaml");
  const double delta = file.config.grid.sample_time();
  const int nv = file.config.fleet->size();
  file.scenario.duration = 5 * delta;
  SimulationSummary summary(file);

  StepRecord a = Step(0, delta, nv, 3);
  a.notes = {"admitted 3"};
  StepRecord b = Step(1, delta, nv, 3);  // an injected failure, fallback (a)
  b.fault = InjectedFault::kFail;
  b.report.solver_failed = b.report.fallback = true;
  b.report.source = PlanSource::kPhi3;
  b.report.cause = "injected solver failure";
  StepRecord c = Step(2, delta, nv, 3);  // an operator hold: not a fallback, not a solve time
  c.hold = true;
  c.report.source = PlanSource::kPhi3;
  // Nobody commanded: no source, no times and no fallback log, but its note, its hold and
  // its failure count like every step's.
  StepRecord d = Step(3, delta, nv, 0);
  d.notes = {"operator takes 1 (was member)"};
  d.hold = true;
  d.report.solver_failed = true;
  StepRecord e = Step(4, delta, nv, 3);  // an infeasible plan, fallback (c)
  e.report.fallback = true;
  e.report.feasible = false;
  e.report.source = PlanSource::kEmergency;
  e.report.violations = {"speed"};

  for (const StepRecord* s : {&a, &b}) summary.Add(*s);
  const nlohmann::json partial = summary.ToJson(nullptr);
  EXPECT_FALSE(partial["complete"].get<bool>());
  EXPECT_TRUE(partial["min_separation"].is_null());
  EXPECT_TRUE(partial["violations"].is_null());
  EXPECT_EQ(partial["steps"], 2);
  EXPECT_EQ(partial["fallbacks"], 1);
  EXPECT_TRUE(partial["resident_memory"].empty());  // no hour crossed, not the last step

  for (const StepRecord* s : {&c, &d, &e}) summary.Add(*s);
  SimulationResult finished;
  finished.min_distance = finished.min_distance_members = 12.5;
  finished.min_pair_i = 0;
  finished.min_pair_j = 1;
  finished.wall_time_s = 3.0;
  finished.violations.push_back({0, 2, 10.0, 10.5, 3.5});
  const nlohmann::json j = summary.ToJson(&finished);
  EXPECT_TRUE(j["complete"].get<bool>());
  EXPECT_EQ(j["steps"], 5);
  EXPECT_EQ(j["min_separation"], 12.5);
  EXPECT_EQ(j["wall_time_s"], 3.0);
  EXPECT_EQ(j["min_separation_pair"], nlohmann::json::array({file.config.vehicle_names[0],
                                                             file.config.vehicle_names[1]}));
  EXPECT_EQ(j["violations"], 1);
  ASSERT_EQ(j["violation_list"].size(), 1u);
  EXPECT_EQ(j["violation_list"][0]["pair"], nlohmann::json::array({file.config.vehicle_names[0],
                                                                   file.config.vehicle_names[2]}));
  EXPECT_EQ(j["violation_list"][0]["min_distance"], 3.5);
  EXPECT_EQ(j["solver_failures"], 2);
  EXPECT_EQ(j["fallbacks"], 2);
  EXPECT_EQ(j["hold_steps"], 2);
  EXPECT_EQ(j["infeasible_plans"], 1);
  EXPECT_EQ(j["plan_sources"], (nlohmann::json{{"solve", 1}, {"phi3", 2}, {"emergency", 1}}));
  // The last commanded step (e) has the smallest sample distance: 30 - 4.
  EXPECT_EQ(j["min_sample_separation_members"], 26.0);
  ASSERT_EQ(j["fallback_log"].size(), 3u);  // b, the hold c, e
  EXPECT_EQ(j["fallback_log"][0]["injected"], "fail");
  EXPECT_EQ(j["fallback_log"][0]["cause"], "injected solver failure");
  EXPECT_TRUE(j["fallback_log"][1]["hold"].get<bool>());
  EXPECT_EQ(j["fallback_log"][2]["violates"], nlohmann::json::array({"speed"}));
  ASSERT_EQ(j["events"].size(), 2u);
  EXPECT_EQ(j["events"][0], (nlohmann::json{{"step", 0}, {"time_s", 0.0}, {"event", "admitted 3"}}));
  EXPECT_EQ(j["events"][1]["step"], 3);
  // Solve times of the commanded steps that were not holds (a, b, e): 0.01, 0.02, 0.05.
  EXPECT_DOUBLE_EQ(j["median_solve_s"].get<double>(), 0.02);
  EXPECT_DOUBLE_EQ(j["max_solve_s"].get<double>(), 0.05);
  // Step times of the commanded steps (a, b, c, e): 0.02, 0.04, 0.06, 0.10.
  EXPECT_DOUBLE_EQ(j["median_step_s"].get<double>(), 0.05);
  ASSERT_EQ(j["resident_memory"].size(), 1u);  // after the last step
  EXPECT_DOUBLE_EQ(j["resident_memory"][0]["time_s"].get<double>(), 5 * delta);
  EXPECT_GT(j["resident_memory"][0]["resident_mb"].get<double>(), 0.0);
  EXPECT_GT(j["resident_memory"][0]["resident_trimmed_mb"].get<double>(), 0.0);
#if !defined(__SANITIZE_ADDRESS__)  // ASan's allocator answers mallinfo2 with zeros
  EXPECT_GT(j["resident_memory"][0]["heap_in_use_mb"].get<double>(), 0.0);
#endif
  // A run stopped early is not complete.
  finished.interrupted = true;
  EXPECT_FALSE(summary.ToJson(&finished)["complete"].get<bool>());
}

TEST(SimulationSummaryTest, SamplesMemoryAtEverySimulatedHour) {
  ScenarioFile file = LoadScenario(kSource + "/examples/paper_join.yaml");
  const double delta = file.config.grid.sample_time();  // 7 s
  file.scenario.duration = 7300.0;
  SimulationSummary summary(file);
  const int steps = static_cast<int>(std::ceil(7300.0 / delta));
  for (int k = 0; k < steps; ++k) summary.Add(Step(k, delta, file.config.fleet->size(), 3));
  const nlohmann::json memory = summary.ToJson(nullptr)["resident_memory"];
  // Steps ending past 3600 s and 7200 s, and the last: 3605, 7203 and 7301 s.
  ASSERT_EQ(memory.size(), 3u);
  EXPECT_DOUBLE_EQ(memory[0]["time_s"].get<double>(), 3605.0);
  EXPECT_DOUBLE_EQ(memory[1]["time_s"].get<double>(), 7203.0);
  EXPECT_DOUBLE_EQ(memory[2]["time_s"].get<double>(), steps * delta);
}

}  // namespace
}  // namespace fleetrhc
