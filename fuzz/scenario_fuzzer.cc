// The scenario loader (a config plus `simulation:`) on arbitrary bytes.
#include "fleetrhc/io/input_error.h"
#include "fleetrhc/io/scenario.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    fleetrhc::ParseScenario(fleetrhc::fuzz::Text(data, size), "fuzz.yaml");
  } catch (const fleetrhc::InputError&) {
  }
  return 0;
}
