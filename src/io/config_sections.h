// The sections of a config, for documents that embed one (a scenario is a config plus a
// `simulation` section).
#ifndef FLEETRHC_SRC_IO_CONFIG_SECTIONS_H_
#define FLEETRHC_SRC_IO_CONFIG_SECTIONS_H_

#include <string>
#include <vector>

#include "fleetrhc/io/config.h"
#include "io/yaml_reader.h"

namespace fleetrhc::internal {

// The top-level keys of a config.
const std::vector<std::string>& ConfigKeys();
// Parses and validates those sections of `root` into *config (source already set).
void ParseConfigSections(const YamlReader& root, Config* config);

}  // namespace fleetrhc::internal

#endif  // FLEETRHC_SRC_IO_CONFIG_SECTIONS_H_
