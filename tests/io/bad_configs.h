// A valid config touching every section, and bad variants of it with the words their
// error message must contain. Shared by the library test (io) and the CLI test (exit code 2).
#ifndef FLEETRHC_TESTS_IO_BAD_CONFIGS_H_
#define FLEETRHC_TESTS_IO_BAD_CONFIGS_H_

#include <string>
#include <vector>

namespace fleetrhc::testing {

inline constexpr const char* kValidConfig = R"(
name: test
fleet:
  - model: unicycle
    count: 2
    v_min: 13
    v_max: 16
    accel_max: 0.5
    yaw_rate_max_deg_s: 30
  - model: kinematic_bicycle
    wheelbase: 2.0
    v_min: -1
    v_max: 5
    accel_max: 1
    steer_max_deg: 30
grid:
  horizon: 14
  step: 0.2
  sample_time: 7
safety:
  rho_min: 4
  r: 25
  separation: continuous
  terminal_set:
    center: [1, 2]
    radius: 150
holding_pattern:
  radius: 120
cost:
  type: formation
  radius: 100
)";

// Replaces the first occurrence of `from` in the valid config by `to`.
inline std::string Mutate(const std::string& from, const std::string& to) {
  std::string text = kValidConfig;
  const size_t at = text.find(from);
  if (at == std::string::npos) return "mutation target not found: " + from;
  return text.replace(at, from.size(), to);
}

// The valid config with RK4 predictions and `disturbance_keys` (indented lines) under
// safety.disturbance: a robust certificate's config.
inline std::string WithDisturbance(const std::string& disturbance_keys) {
  std::string text = Mutate("    radius: 150\n", "    radius: 150\n  disturbance:\n" + disturbance_keys);
  const std::string grid = "  sample_time: 7\n";
  return text.replace(text.find(grid), grid.size(), grid + "  integrator: rk4\n");
}

struct BadCase {
  const char* label;
  std::string text;
  std::vector<std::string> expected;  // substrings of the message
};

inline std::vector<BadCase> BadConfigCases() {
  std::string grid_separation = WithDisturbance("    gust: 0.1\n");
  grid_separation.replace(grid_separation.find("continuous"), 10, "grid");
  std::string euler = WithDisturbance("    gust: 0.1\n");
  euler.replace(euler.find("  integrator: rk4\n"), 18, "");
  return {BadCase{"measurement error of half rho_min", WithDisturbance("    position_error: 2\n"),
                  {"safety.disturbance.position_error", "found 2", "below rho_min / 2 = 2"}},
          BadCase{"deviation that leaves no S", WithDisturbance("    gust: 30\n"),
                  {"safety.disturbance", "e = position_error + gust * Delta + model_error = 210",
                   "below the terminal set's radius 150"}},
          BadCase{"deviation that leaves no holding pattern", WithDisturbance("    gust: 18\n"),
                  {"holding_pattern.radius", "found 120", "e = 126"}},
          BadCase{"negative model error", WithDisturbance("    model_error: -1\n"),
                  {"safety.disturbance.model_error", "-1", "expected a number >= 0"}},
          BadCase{"unknown disturbance key", WithDisturbance("    gusts: 1\n"),
                  {"safety.disturbance", "gusts"}},
          BadCase{"disturbance with grid separation", grid_separation,
                  {"safety.separation", "found 'grid'", "expected continuous"}},
          BadCase{"disturbance with Euler predictions", euler,
                  {"grid.integrator", "found euler with a disturbance bound", "expected rk4"}},
          BadCase{"missing grid", Mutate("grid:\n  horizon: 14\n  step: 0.2\n  sample_time: 7\n", ""),
                {"missing key 'grid'"}},
        BadCase{"missing key", Mutate("  sample_time: 7\n", ""), {"grid", "missing key 'sample_time'"}},
        BadCase{"wrong type", Mutate("v_max: 16", "v_max: fast"),
                {"fleet[0].v_max", "'fast'", "expected a number"}},
        BadCase{"list for number", Mutate("rho_min: 4", "rho_min: [4]"),
                {"safety.rho_min", "expected a number"}},
        BadCase{"negative bound", Mutate("accel_max: 0.5", "accel_max: -0.5"),
                {"fleet[0].accel_max", "-0.5", "expected a number > 0"}},
        BadCase{"v_min > v_max", Mutate("v_min: 13", "v_min: 17"),
                {"fleet[0].v_min", "17", "v_max", "expected v_min <= v_max"}},
        BadCase{"Delta not a multiple of sigma", Mutate("sample_time: 7", "sample_time: 7.1"),
                {"grid.sample_time", "7.1", "not a multiple", "0.2"}},
        BadCase{"Delta beyond T", Mutate("sample_time: 7", "sample_time: 15"),
                {"grid.sample_time", "expected Delta <= T"}},
        BadCase{"steps and step", Mutate("  step: 0.2\n", "  step: 0.2\n  steps: 70\n"),
                {"grid", "exactly one of 'steps'"}},
        BadCase{"non-integer steps", Mutate("  step: 0.2\n", "  steps: 70.5\n"),
                {"grid.steps", "70.5", "expected an integer"}},
        BadCase{"unknown model", Mutate("model: kinematic_bicycle", "model: hovercraft"),
                {"fleet[1].model", "unknown model 'hovercraft'", "unicycle"}},
        BadCase{"malformed", Mutate("fleet:\n", "fleet: [\n"), {"malformed YAML"}},
        BadCase{"NaN", Mutate("r: 25", "r: .nan"), {"safety.r", "expected a finite number"}},
        BadCase{"infinity", Mutate("radius: 150", "radius: .inf"),
                {"safety.terminal_set.radius", "expected a finite number"}},
        BadCase{"r < rho_min", Mutate("r: 25", "r: 3"), {"safety.r", "expected r >= rho_min"}},
        BadCase{"typo key", Mutate("horizon: 14", "horizn: 14"),
                {"grid.horizn", "unknown key", "horizon"}},
        BadCase{"both angle units",
                Mutate("yaw_rate_max_deg_s: 30", "yaw_rate_max_deg_s: 30\n    yaw_rate_max: 0.5"),
                {"fleet[0]", "exactly one of 'yaw_rate_max'"}},
        BadCase{"center size", Mutate("center: [1, 2]", "center: [1, 2, 3]"),
                {"safety.terminal_set.center", "found 3 coordinates", "expected 2"}},
        BadCase{"unknown separation", Mutate("separation: continuous", "separation: exact"),
                {"safety.separation", "'exact'", "'grid' or 'continuous'"}},
        BadCase{"unknown cost", Mutate("type: formation", "type: cheapest"),
                {"cost.type", "'cheapest'", "fuel"}},
        BadCase{"count zero", Mutate("count: 2", "count: 0"), {"fleet[0].count", "expected 1 to 1000"}},
        BadCase{"count huge", Mutate("count: 2", "count: 1000000000"),
                {"fleet[0].count", "1000000000", "expected 1 to 1000"}},
        BadCase{"duplicate key", Mutate("r: 25", "r: 25\n  r: 400"),
                {"safety.r", "duplicate key"}},
        BadCase{"steps huge", Mutate("  step: 0.2\n", "  steps: 1000000000\n"),
                {"grid.steps", "expected 1 to 10000"}},
        BadCase{"step tiny", Mutate("step: 0.2", "step: 1e-9"),
                {"grid.step", "expected at most 10000"}},
        BadCase{"ignored cost key", Mutate("type: formation", "type: formation\n  weight: 3"),
                {"cost.weight", "unknown key", "type, radius"}},
        BadCase{"mixed dimensions",
                Mutate("  - model: kinematic_bicycle\n    wheelbase: 2.0\n    v_min: -1\n    v_max: 5\n    accel_max: 1\n    steer_max_deg: 30\n",
                       "  - model: double_integrator_3d\n    v_max: 5\n    accel_max: 1\n"),
                {"fleet", "3-D", "expected one position dimension"}},
        BadCase{"ambient velocity and speed", Mutate("name: test\n", "name: test\nambient:\n  velocity: [1, 0]\n  speed: 3\n"),
                {"ambient", "expected either 'velocity'"}},
        BadCase{"ambient with 4 components", Mutate("name: test\n", "name: test\nambient:\n  velocity: [1, 0, 0, 0]\n"),
                {"ambient.velocity", "expected 2 or 3"}},
        BadCase{"ambient too strong", Mutate("name: test\n", "name: test\nambient:\n  speed: 500\n  toward_deg: 0\n"),
                {"ambient", "at most 100 m/s"}},
        BadCase{"top level list", "- 1\n- 2\n", {"expected a YAML mapping"}}};
}

}  // namespace fleetrhc::testing

#endif  // FLEETRHC_TESTS_IO_BAD_CONFIGS_H_
