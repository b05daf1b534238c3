#include "fleetrhc/io/sweep.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "fleetrhc/io/config.h"
#include "io/yaml_reader.h"

namespace fleetrhc {

namespace {
using internal::YamlReader;

constexpr int kMaxConditions = 10000;

std::string Num(double v) {
  std::ostringstream out;
  out.precision(12);
  out << v;
  return out.str();
}

std::string ReadText(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(path + ": cannot read the " + what + ": expected an existing regular file");
  }
  std::ifstream in(path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

// Sets `value` at the dotted `path` of `root` (maps are created as needed; a numeric part
// indexes a list). False when the path runs through something that is neither.
bool SetAt(YAML::Node root, const std::string& path, double value) {
  std::vector<std::string> parts;
  std::stringstream in(path);
  for (std::string part; std::getline(in, part, '.');) parts.push_back(part);
  YAML::Node node = root;
  for (size_t p = 0; p < parts.size(); ++p) {
    const std::string& part = parts[p];
    const bool last = p + 1 == parts.size();
    if (node.IsSequence()) {
      size_t index = 0;
      try {
        index = std::stoul(part);
      } catch (...) {
        return false;
      }
      if (index >= node.size()) return false;
      if (last) {
        node[index] = value;
        return true;
      }
      node.reset(node[index]);
    } else {
      if (!node.IsMap() && !node.IsNull() && node.IsDefined()) return false;
      if (last) {
        node[part] = value;
        return true;
      }
      YAML::Node child = node[part];
      if (!child.IsDefined() || child.IsNull()) {
        node[part] = YAML::Node(YAML::NodeType::Map);
      }
      node.reset(node[part]);
    }
  }
  return false;
}
}  // namespace

SweepSpec LoadSweep(const std::string& path) {
  SweepSpec spec;
  spec.source = path;
  const std::string text = ReadText(path, "sweep file");
  try {
    const YamlReader root = internal::ParseYamlRoot(text, path);
    root.RequireOnlyKeys({"config", "axes", "certify"});
    const std::filesystem::path config = root.String("config");
    spec.config_path = config.is_absolute()
                           ? config.string()
                           : (std::filesystem::path(path).parent_path() / config).string();
    spec.config_text = ReadText(spec.config_path, "base config (key 'config' of " + path + ")");
    const Config base = ParseConfig(spec.config_text, spec.config_path);
    const YamlReader axes = root.Map("axes");
    YAML::Node node = YAML::Load(text)["axes"];
    int conditions = 1;
    for (const auto& entry : node) {
      SweepAxis axis;
      axis.key = entry.first.as<std::string>();
      axis.config_key = axis.key == "wind_speed"        ? "ambient.speed"
                        : axis.key == "wind_toward_deg" ? "ambient.toward_deg"
                                                        : axis.key;
      axis.values = axes.NumberList(axis.key);
      if (axis.values.empty()) axes.FailKey(axis.key, "found an empty list: expected values");
      conditions *= static_cast<int>(axis.values.size());
      if (conditions > kMaxConditions) {
        axes.FailKey(axis.key, "the sweep has more than " + std::to_string(kMaxConditions) +
                                   " conditions");
      }
      spec.axes.push_back(std::move(axis));
    }
    if (spec.axes.empty()) root.FailKey("axes", "found no axis: expected at least one");
    const YamlReader c = root.Map("certify");
    c.RequireOnlyKeys({"r_min", "r_max", "resolution"});
    spec.r_min = c.Number("r_min", base.problem.safety.rho_min);
    spec.r_max = c.Number("r_max", 2.0 * base.problem.safety.r);
    spec.resolution = c.Number("resolution", 0.5);
    ProblemSpec at_r_min = base.problem;  // r_min obeys the rules on r (CheckProblemSpec)
    at_r_min.safety.r = spec.r_min;
    if (const std::optional<SpecViolation> v =
            CheckProblemSpec(at_r_min, base.fleet->position_dim())) {
      if (v->key == "safety.r") c.FailKey("r_min", v->message);
    }
    if (!(spec.r_max >= spec.r_min)) {
      c.FailKey("r_max", "found " + Num(spec.r_max) + ": expected >= r_min = " + Num(spec.r_min));
    }
    if (!(spec.resolution >= 1e-6)) {
      c.FailKey("resolution", "found " + Num(spec.resolution) + ": expected >= 1e-6 m");
    }
  } catch (const YAML::Exception& e) {
    throw InputError(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  ExpandSweep(spec);  // every condition must be a valid config
  return spec;
}

std::vector<SweepCondition> ExpandSweep(const SweepSpec& spec) {
  std::vector<SweepCondition> out;
  std::vector<size_t> index(spec.axes.size(), 0);
  for (;;) {
    SweepCondition c;
    YAML::Node root = YAML::Load(spec.config_text);
    for (size_t a = 0; a < spec.axes.size(); ++a) {
      const SweepAxis& axis = spec.axes[a];
      const double v = axis.values[index[a]];
      c.values.push_back(v);
      c.label += (a ? ", " : "") + axis.key + " = " + Num(v);
      if (!SetAt(root, axis.config_key, v)) {
        throw InputError(spec.source + ": axes." + axis.key + ": cannot set '" + axis.config_key +
                         "' in " + spec.config_path + ": expected a key path of the config");
      }
    }
    // A calm has no direction: its conditions become one config, certified once.
    YAML::Node ambient = root["ambient"];
    double speed = 1.0;
    if (ambient.IsMap() && ambient["speed"] && ambient["toward_deg"] &&
        YAML::convert<double>::decode(ambient["speed"], speed) && speed == 0.0) {
      ambient["toward_deg"] = 0.0;
    }
    YAML::Emitter emitter;
    emitter.SetDoublePrecision(17);
    emitter << root;
    c.config_text = emitter.c_str();
    try {
      ParseConfig(c.config_text, spec.config_path + " with " + c.label);
    } catch (const InputError& e) {
      throw InputError(spec.source + ": condition " + c.label + ": " + e.what());
    }
    out.push_back(std::move(c));
    // Next index, the last axis fastest.
    int a = static_cast<int>(spec.axes.size()) - 1;
    while (a >= 0 && ++index[a] == spec.axes[a].values.size()) index[a--] = 0;
    if (a < 0) break;
  }
  return out;
}

}  // namespace fleetrhc
