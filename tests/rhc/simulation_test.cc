// Closed-loop runs: a short holding pattern with a join, an operator override, a hold and
// injected faults (the short version of the one-hour run), and determinism.
#include "fleetrhc/rhc/simulation.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "fleetrhc/io/scenario.h"
#include "test_util.h"

namespace fleetrhc {
namespace {

ScenarioFile ShortHoldingPattern() {
  HoldingScenarioOptions o;
  o.vehicles = 4;
  o.joins = 1;
  o.duration = 140.0;  // 20 steps
  o.first_join = 0.0;  // the joiner heads straight in
  o.override_at = 42.0;
  o.hold_at = 98.0;
  o.seed = 3;
  ScenarioFile file = ParseScenario(GenerateHoldingScenario(o), "<generated>");
  file.scenario.faults = {{5, InjectedFault::kFail}, {6, InjectedFault::kTimeout}};
  // A budget that never binds on a loaded machine: the run is then deterministic.
  file.scenario.controller.time_budget_s = 60.0;
  return file;
}

// The generator's --fault-rate/--timeout-rate (the soak's faults): seeded, at their rates
// (10 000 steps: 5 sigma of the binomial counts), and on a stream of their own, so the
// vehicles do not move when the rates change.
TEST(GeneratedScenarioTest, FaultsAreSeededAtTheirRatesAndLeaveTheVehicles) {
  HoldingScenarioOptions o;
  o.vehicles = 8;
  o.joins = 2;
  o.duration = 70000.0;  // 10 000 steps of 7 s
  o.seed = 5;
  const Scenario calm = ParseScenario(GenerateHoldingScenario(o), "calm").scenario;
  EXPECT_TRUE(calm.faults.empty());
  o.fault_rate = 0.02;
  o.timeout_rate = 0.01;
  const Scenario faulty = ParseScenario(GenerateHoldingScenario(o), "faulty").scenario;
  int fails = 0, timeouts = 0, last = -1;
  for (const FaultInjection& f : faulty.faults) {
    EXPECT_GT(f.step, last);  // one per step, in order, inside the run
    EXPECT_LT(f.step, 10000);
    last = f.step;
    (f.fault == InjectedFault::kFail ? fails : timeouts) += 1;
  }
  EXPECT_NEAR(fails, 200, 5 * 14.0);     // sqrt(10^4 x 0.02 x 0.98) = 14
  EXPECT_NEAR(timeouts, 100, 5 * 10.0);  // sqrt(10^4 x 0.01 x 0.99) = 10
  ASSERT_EQ(faulty.vehicles.size(), calm.vehicles.size());
  for (size_t i = 0; i < calm.vehicles.size(); ++i) {
    EXPECT_EQ(faulty.vehicles[i].initial_state, calm.vehicles[i].initial_state) << i;
  }
  const Scenario again = ParseScenario(GenerateHoldingScenario(o), "again").scenario;
  ASSERT_EQ(again.faults.size(), faulty.faults.size());
  for (size_t k = 0; k < again.faults.size(); ++k) {
    EXPECT_EQ(again.faults[k].step, faulty.faults[k].step);
    EXPECT_EQ(again.faults[k].fault, faulty.faults[k].fault);
  }
  o.timeout_rate = 0.99;  // with fault_rate 0.02: more than every step
  std::string error;
  EXPECT_FALSE(o.Validate(&error));
  EXPECT_NE(error.find("timeout_rate = 0.99"), std::string::npos) << error;
}

TEST(SimulationTest, HoldingPatternWithJoinOverrideHoldAndFaultsStaysSeparated) {
  const ScenarioFile file = ShortHoldingPattern();
  const Config& c = file.config;
  int calls = 0;
  const SimulationResult r = RunSimulation(*c.fleet, c.grid, c.problem, file.scenario,
                                           [&](const StepRecord&) { return ++calls > 0; });
  ASSERT_EQ(r.steps.size(), 20u);
  EXPECT_EQ(calls, 20);
  EXPECT_TRUE(r.violations.empty());
  EXPECT_GE(r.min_distance, c.problem.safety.rho_min);
  // The joiner (vehicle 3) is admitted; the operator takes drone_0 and hands it back, and
  // it is re-admitted.
  bool admitted = false, taken = false, handed_back = false, readmitted = false;
  for (const StepRecord& s : r.steps) {
    for (const std::string& n : s.notes) {
      admitted = admitted || n == "admitted 3";
      taken = taken || n.rfind("operator takes 0", 0) == 0;
      if (n.rfind("operator hands 0 back", 0) == 0) handed_back = true;
      if (handed_back && n == "admitted 0") readmitted = true;
    }
  }
  EXPECT_TRUE(admitted);
  EXPECT_TRUE(taken);
  EXPECT_TRUE(handed_back);
  EXPECT_TRUE(readmitted);
  // The two injected faults are the failures; each fallback is explained and its plan is
  // feasible (the fleet stays in I(r)); the hold flies phi3's plan.
  EXPECT_EQ(r.solver_failures, 2);
  EXPECT_EQ(r.fallbacks, 2);
  for (const StepRecord& s : r.steps) {
    const StepReport& rep = s.report;
    EXPECT_TRUE(rep.feasible) << "step " << s.step << ": " << rep.cause;
    if (rep.fallback) {
      EXPECT_TRUE(s.fault != InjectedFault::kNone) << "step " << s.step << ": " << rep.cause;
      EXPECT_FALSE(rep.cause.empty());
      EXPECT_EQ(rep.source, PlanSource::kPhi3) << rep.cause;
    }
    if (s.hold) {
      EXPECT_EQ(rep.source, PlanSource::kPhi3);
    }
    // Members are at least r apart at every sampling time (up to the model's mismatch).
    EXPECT_GE(s.min_member_distance_at_sample, c.problem.safety.r - 0.05) << "step " << s.step;
  }
  EXPECT_EQ(r.steps[7].report.source, PlanSource::kSolve);  // recovered after the faults
}

// Joins beyond the drones outside (the soak day's): a member other than drone_0 leaves half
// an interval after each join, one away at a time, flies out of S under the operator's
// commands, and comes back to be re-admitted; under a disturbance inside the bound it plans
// for. Memory-flat runs (keep_history off) give the same steps.
TEST(GeneratedScenarioTest, MembersLeaveOneAtATimeAndRejoinUnderTheBound) {
  HoldingScenarioOptions o;
  o.vehicles = 4;
  o.joins = 3;
  o.outside = 1;  // joins 1 and 2 by members that leave
  o.first_join = 0.0;
  o.join_interval = 378.0;  // away (1 - 1/2) x 378 = 189 s
  o.duration = 840.0;       // past the second return (at 756 s) and its admission
  o.gust = 0.1;
  o.position_noise = 0.25;
  o.r = 31.5;
  o.seed = 2;
  std::string error;
  ASSERT_TRUE(o.Validate(&error)) << error;
  const ScenarioFile file = ParseScenario(GenerateHoldingScenario(o), "<generated>");
  const Scenario& sc = file.scenario;
  EXPECT_EQ(file.config.problem.safety.disturbance.position_error, 0.25);
  EXPECT_EQ(sc.disturbances.gust_max, 0.1);
  ASSERT_EQ(sc.events.size(), 2u);  // joins 1 and 2 are flown by members that left
  for (size_t k = 0; k < sc.events.size(); ++k) {
    EXPECT_EQ(sc.events[k].type, OperatorEvent::Type::kManual);
    EXPECT_NE(sc.events[k].vehicle, 0);
    if (k > 0) {
      EXPECT_GE(sc.events[k].start, sc.events[k - 1].end);  // one away at a time
    }
  }
  const Config& c = file.config;
  std::vector<std::string> notes;
  const SimulationResult r =
      RunSimulation(*c.fleet, c.grid, c.problem, sc, [&](const StepRecord& s) {
        for (const std::string& n : s.notes) notes.push_back(n);
        return true;
      });
  EXPECT_TRUE(r.violations.empty());
  EXPECT_GE(r.min_distance, c.problem.safety.rho_min);
  for (const OperatorEvent& ev : sc.events) {
    const std::string i = std::to_string(ev.vehicle);
    const auto taken = std::find(notes.begin(), notes.end(), "operator takes " + i + " (was member)");
    ASSERT_NE(taken, notes.end()) << i;
    const auto back = std::find_if(taken, notes.end(), [&](const std::string& n) {
      return n.rfind("operator hands " + i + " back", 0) == 0;
    });
    ASSERT_NE(back, notes.end()) << i;
    EXPECT_NE(std::find(back, notes.end(), "admitted " + i), notes.end()) << i;
  }
  // Outside the controller the leaving drone was out of S: > rho + 20 m from the centre.
  double farthest = 0.0;
  for (const TraceSample& t : r.trace) {
    farthest = std::max(farthest, c.fleet->PositionOf(t.state, sc.events[0].vehicle).norm());
  }
  EXPECT_GT(farthest, c.problem.safety.terminal_set.radius + 20.0);

  Scenario flat = sc;
  flat.keep_history = false;
  SetScenarioDuration(&flat, 140.0, c.grid.sample_time());
  Scenario full = flat;
  full.keep_history = true;
  const SimulationResult a = RunSimulation(*c.fleet, c.grid, c.problem, flat);
  const SimulationResult b = RunSimulation(*c.fleet, c.grid, c.problem, full);
  ASSERT_EQ(a.steps.size(), 1u);
  ASSERT_EQ(a.trace.size(), 1u);
  EXPECT_EQ(a.steps.back().true_state, b.steps.back().true_state);
  EXPECT_EQ(a.trace.back().state, b.trace.back().state);
  EXPECT_EQ(a.min_distance, b.min_distance);
}

// The generator refuses what it cannot fly safely: more joins than drones outside need
// exactly one outside, and time away for the legs.
TEST(GeneratedScenarioTest, RefusesRecyclingItCannotFly) {
  HoldingScenarioOptions o;
  o.vehicles = 6;
  o.joins = 10;
  o.outside = 2;
  std::string error;
  EXPECT_FALSE(o.Validate(&error));
  EXPECT_NE(error.find("need exactly 1 outside"), std::string::npos) << error;
  o.outside = -1;
  o.join_interval = 400.0;  // away 200 s
  EXPECT_TRUE(o.Validate(&error)) << error;
  o.join_interval = 300.0;  // away 150 s
  EXPECT_FALSE(o.Validate(&error));
  EXPECT_NE(error.find("expected at least 180 s"), std::string::npos) << error;
}

// --duration shortens a day's scenario: its later events and faults are left out.
TEST(SimulationTest, ShorterDurationDropsTheLaterEventsAndFaults) {
  ScenarioFile file = ShortHoldingPattern();
  const size_t events = file.scenario.events.size(), faults = file.scenario.faults.size();
  ASSERT_EQ(events, 2u);  // override at 42 s, hold at 98 s
  EXPECT_EQ(SetScenarioDuration(&file.scenario, 98.0, 7.0), 1);
  EXPECT_EQ(file.scenario.events.size(), 1u);
  EXPECT_EQ(file.scenario.faults.size(), faults);
  EXPECT_EQ(SetScenarioDuration(&file.scenario, 42.0, 7.0), 2);  // the override, fault 6
  EXPECT_TRUE(file.scenario.events.empty());
  EXPECT_EQ(file.scenario.faults.size(), 1u);
  const Config& c = file.config;
  std::string error;
  EXPECT_TRUE(ValidateScenario(file.scenario, *c.fleet, c.grid, c.problem, &error)) << error;
}

TEST(SimulationTest, SameScenarioSameRun) {
  ScenarioFile file = ShortHoldingPattern();
  file.scenario.duration = 49.0;
  file.scenario.events.clear();  // the hold is after 49 s
  file.scenario.disturbances.gust_std = 0.5;
  file.scenario.disturbances.position_noise_std = 0.02;
  // Runs are deterministic unless a wall-clock limit binds (controller.h): lift the limits,
  // which a slow build (the sanitizers' on a loaded machine) can reach.
  file.scenario.controller.time_budget_s = 3600.0;
  file.scenario.controller.fallback_budget_s = 3600.0;
  const Config& c = file.config;
  const SimulationResult a = RunSimulation(*c.fleet, c.grid, c.problem, file.scenario);
  const SimulationResult b = RunSimulation(*c.fleet, c.grid, c.problem, file.scenario);
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (size_t s = 0; s < a.trace.size(); ++s) ASSERT_EQ(a.trace[s].state, b.trace[s].state);
  EXPECT_EQ(a.min_distance, b.min_distance);
}

TEST(SimulationTest, StoppingEarlyKeepsTheFinishedSteps) {
  const ScenarioFile file = ShortHoldingPattern();
  const Config& c = file.config;
  const SimulationResult r = RunSimulation(*c.fleet, c.grid, c.problem, file.scenario,
                                           [](const StepRecord& s) { return s.step < 2; });
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.steps.size(), 3u);
}

}  // namespace
}  // namespace fleetrhc

namespace fleetrhc {
namespace {

// A generated holding pattern of 4 drones over 14 s, with `lines` added to its controller
// section (none: the generator's own).
std::string HoldingScenarioWith(const std::string& lines = "") {
  HoldingScenarioOptions o;
  o.vehicles = 4;
  o.joins = 0;
  o.duration = 14.0;
  std::string text = GenerateHoldingScenario(o);
  const std::string from = "  controller:\n";
  const size_t at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("the generator wrote no controller section");
  return text.replace(at, from.size(), from + lines);
}

// controller.solver picks the primary solve's backend by registry name; an unknown name is an
// input error naming the key, the value and the names there are.
TEST(ScenarioSolverKeyTest, NamesTheBackendOrFailsWithTheKey) {
  EXPECT_EQ(ParseScenario(HoldingScenarioWith(), "default").scenario.controller.solver_name,
            "polak_he_gn");
  EXPECT_EQ(ParseScenario(HoldingScenarioWith("    solver: polak_he\n"), "chosen")
                .scenario.controller.solver_name,
            "polak_he");
  const std::string unknown = HoldingScenarioWith("    solver: newton\n");
  try {
    ParseScenario(unknown, "unknown.yaml");
    ADD_FAILURE() << "an unknown solver was accepted";
  } catch (const std::exception& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("solver"), std::string::npos) << message;
    EXPECT_NE(message.find("unknown solver 'newton'"), std::string::npos) << message;
    EXPECT_NE(message.find("polak_he_gn"), std::string::npos) << message;
  }
}

// controller.pair_filter switches the reachability filter; it is on by default, and a
// closed-loop run flies the same plans without it (the filter leaves the same problem).
TEST(ScenarioSolverKeyTest, PairFilterKeyAndTheSameFlightWithout) {
  ScenarioFile on = ParseScenario(HoldingScenarioWith(), "default");
  EXPECT_TRUE(on.scenario.controller.pair_filter);
  ScenarioFile off = ParseScenario(HoldingScenarioWith("    pair_filter: false\n"), "off");
  EXPECT_FALSE(off.scenario.controller.pair_filter);
  std::vector<SimulationResult> runs;
  for (ScenarioFile* f : {&on, &off}) {
    f->scenario.controller.time_budget_s = 60.0;  // no time-out under load
    runs.push_back(RunSimulation(*f->config.fleet, f->config.grid, f->config.problem,
                                 f->scenario));
  }
  ASSERT_EQ(runs[0].steps.size(), runs[1].steps.size());
  for (size_t s = 0; s < runs[0].steps.size(); ++s) {
    const StepReport& a = runs[0].steps[s].report;
    const StepReport& b = runs[1].steps[s].report;
    EXPECT_LT(a.separation_pieces_kept, a.separation_pieces) << "step " << s;
    EXPECT_EQ(b.separation_pieces_kept, b.separation_pieces) << "step " << s;
    EXPECT_EQ(a.source, PlanSource::kSolve);
    EXPECT_NEAR(a.cost, b.cost, 1e-6 * std::max(1.0, b.cost)) << "step " << s;
  }
  EXPECT_TRUE(runs[0].violations.empty());
  const std::string bad = HoldingScenarioWith("    pair_filter: maybe\n");
  try {
    ParseScenario(bad, "bad.yaml");
    ADD_FAILURE() << "pair_filter: maybe was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("pair_filter"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fleetrhc
