// The config loader (docs/config.md) on arbitrary bytes.
#include "fleetrhc/io/config.h"
#include "fleetrhc/io/input_error.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    fleetrhc::ParseConfig(fleetrhc::fuzz::Text(data, size), "fuzz.yaml");
  } catch (const fleetrhc::InputError&) {
  }
  return 0;
}
