// Sweep files for `fleetrhc sweep`: a base config and axes of conditions (the wind, or any
// numeric config key), each condition certified separately (docs/config.md#sweeps).
#ifndef FLEETRHC_IO_SWEEP_H_
#define FLEETRHC_IO_SWEEP_H_

#include <string>
#include <vector>

namespace fleetrhc {

struct SweepAxis {
  std::string key;             // as written: wind_speed, wind_toward_deg, or a dotted config key
  std::string config_key;      // where it goes: ambient.speed, ambient.toward_deg, ...
  std::vector<double> values;
};

struct SweepSpec {
  std::string source;          // the sweep file
  std::string config_path;     // the base config (relative paths resolved against the file)
  std::string config_text;
  std::vector<SweepAxis> axes;  // conditions: the product, the last axis fastest
  double r_min = 0.0, r_max = 0.0, resolution = 0.5;  // m, the certify range per condition
};

struct SweepCondition {
  std::vector<double> values;  // one per axis
  std::string config_text;     // the base config with the values set (a calm: direction 0)
  std::string label;           // "wind_speed = 4, wind_toward_deg = 90"
};

// Reads and validates the sweep and every condition's config (each parsed as a config;
// an error names the axis and value). Throws InputError.
SweepSpec LoadSweep(const std::string& path);
std::vector<SweepCondition> ExpandSweep(const SweepSpec& spec);

}  // namespace fleetrhc

#endif  // FLEETRHC_IO_SWEEP_H_
