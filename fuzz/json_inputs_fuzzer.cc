// The JSON readers of the CLI's inputs on arbitrary bytes: the file itself (duplicate keys,
// malformed documents), then ZETA.json and U.json against the paper's fleet and grid.
#include "fleetrhc/io/config.h"
#include "fleetrhc/io/input_error.h"
#include "fleetrhc/io/json_io.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const fleetrhc::Config config = fleetrhc::ParseConfig(R"(
name: fuzz
fleet:
  - {model: unicycle, count: 4, v_min: 13, v_max: 16, accel_max: 0.5, yaw_rate_max_deg_s: 30}
grid: {horizon: 7, steps: 35, sample_time: 7}
safety: {rho_min: 4, r: 23, terminal_set: {center: [0, 0], radius: 150}}
)", "fuzz config");
  try {
    const nlohmann::json doc = fleetrhc::ReadJsonFile(
        fleetrhc::fuzz::InputFile("input.json", fleetrhc::fuzz::Text(data, size)));
    try {
      fleetrhc::ParseInitialStates(doc, *config.fleet, "zeta.json");
    } catch (const fleetrhc::InputError&) {
    }
    fleetrhc::ParseControls(doc, *config.fleet, config.grid.steps(), "u.json");
  } catch (const fleetrhc::InputError&) {
  }
  return 0;
}
