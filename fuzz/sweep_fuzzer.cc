// The sweep loader on arbitrary bytes, and the expansion of what it accepts into conditions.
// The sweep names its base config by path: the paper's, copied beside the input.
#include "fleetrhc/io/input_error.h"
#include "fleetrhc/io/sweep.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string base = fleetrhc::fuzz::InputFile("base.yaml", R"(
name: fuzz base
fleet:
  - {model: unicycle, count: 2, v_min: 13, v_max: 16, accel_max: 0.5, yaw_rate_max_deg_s: 30}
grid: {horizon: 7, steps: 35, sample_time: 7}
safety: {rho_min: 4, r: 23, terminal_set: {center: [0, 0], radius: 150}}
)");
  (void)base;
  try {
    const fleetrhc::SweepSpec spec =
        fleetrhc::LoadSweep(fleetrhc::fuzz::InputFile("sweep.yaml", fleetrhc::fuzz::Text(data, size)));
    if (spec.axes.size() <= 3) {  // the expansion is a product: keep each input quick
      size_t conditions = 1;
      for (const auto& axis : spec.axes) conditions *= axis.values.size();
      if (conditions <= 64) fleetrhc::ExpandSweep(spec);
    }
  } catch (const fleetrhc::InputError&) {
  }
  return 0;
}
