#include "io/yaml_reader.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "fleetrhc/io/input_error.h"

namespace fleetrhc::internal {

namespace {
std::string Describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list";
  return "a mapping";
}
}  // namespace

YamlReader::YamlReader(YAML::Node node, std::string source, std::string path)
    : node_(std::move(node)), source_(std::move(source)), path_(std::move(path)) {}

void YamlReader::Fail(const std::string& message) const {
  const int line = node_.Mark().line;
  std::string where = source_;
  if (line >= 0) where += ":" + std::to_string(line + 1);
  throw InputError(where + ": " + (path_.empty() ? "" : path_ + ": ") + message);
}

void YamlReader::FailKey(const std::string& key, const std::string& message) const {
  std::string where = source_;
  const int line = LineOf(key);
  if (line >= 0) where += ":" + std::to_string(line + 1);
  throw InputError(where + ": " + KeyPath(key) + ": " + message);
}

std::string YamlReader::KeyPath(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

int YamlReader::LineOf(const std::string& key) const {
  if (node_.IsMap()) {
    const YAML::Node child = node_[key];
    if (child.IsDefined()) return child.Mark().line;
  }
  return node_.Mark().line;
}

bool YamlReader::Has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

void YamlReader::RequireOnlyKeys(const std::vector<std::string>& allowed) const {
  std::vector<std::string> seen;
  for (const auto& entry : node_) {
    if (!entry.first.IsScalar()) Fail("found a key that is not a plain name: expected names");
    const std::string key = entry.first.as<std::string>();
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) {
      // yaml-cpp keeps the first; a second value is almost certainly a mistake.
      FailKey(key, "duplicate key: expected each key once per mapping");
    }
    seen.push_back(key);
    bool known = false;
    for (const auto& a : allowed) known = known || a == key;
    if (!known) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      FailKey(key, "unknown key: expected one of " + list);
    }
  }
}

YAML::Node YamlReader::Get(const std::string& key) const {
  if (!Has(key)) Fail("missing key '" + key + "'");
  return node_[key];
}

YamlReader YamlReader::Map(const std::string& key) const {
  const YAML::Node child = Get(key);
  if (!child.IsMap()) FailKey(key, "found " + Describe(child) + ": expected a mapping");
  return YamlReader(child, source_, KeyPath(key));
}

std::optional<YamlReader> YamlReader::OptionalMap(const std::string& key) const {
  if (!Has(key)) return std::nullopt;
  return Map(key);
}

std::vector<YamlReader> YamlReader::MapList(const std::string& key) const {
  const YAML::Node child = Get(key);
  if (!child.IsSequence()) FailKey(key, "found " + Describe(child) + ": expected a list");
  std::vector<YamlReader> out;
  for (size_t i = 0; i < child.size(); ++i) {
    const std::string path = KeyPath(key) + "[" + std::to_string(i) + "]";
    if (!child[i].IsMap()) {
      YamlReader(child[i], source_, path).Fail("found " + Describe(child[i]) +
                                               ": expected a mapping");
    }
    out.emplace_back(child[i], source_, path);
  }
  return out;
}

double YamlReader::ToNumber(const YAML::Node& node, const std::string& key) const {
  if (!node.IsScalar()) FailKey(key, "found " + Describe(node) + ": expected a number");
  double value = 0.0;
  if (!YAML::convert<double>::decode(node, value)) {
    FailKey(key, "found " + Describe(node) + ": expected a number");
  }
  if (!std::isfinite(value)) FailKey(key, "found " + Describe(node) + ": expected a finite number");
  return value;
}

double YamlReader::Number(const std::string& key) const { return ToNumber(Get(key), key); }

double YamlReader::Number(const std::string& key, double fallback) const {
  return Has(key) ? Number(key) : fallback;
}

double YamlReader::NonNegative(const std::string& key, double fallback) const {
  const double v = Number(key, fallback);
  if (v < 0.0) {
    std::ostringstream found;
    found << v;
    FailKey(key, "found " + found.str() + ": expected a number >= 0");
  }
  return v;
}

int YamlReader::Integer(const std::string& key) const {
  const YAML::Node node = Get(key);
  const double value = ToNumber(node, key);
  if (value != std::floor(value) || std::abs(value) > 1e9) {
    FailKey(key, "found " + Describe(node) + ": expected an integer");
  }
  return static_cast<int>(value);
}

bool YamlReader::Boolean(const std::string& key, bool fallback) const {
  if (!Has(key)) return fallback;
  const YAML::Node node = Get(key);
  bool value = false;
  if (!node.IsScalar() || !YAML::convert<bool>::decode(node, value)) {
    FailKey(key, "found " + Describe(node) + ": expected true or false");
  }
  return value;
}

std::string YamlReader::String(const std::string& key) const {
  const YAML::Node node = Get(key);
  if (!node.IsScalar()) FailKey(key, "found " + Describe(node) + ": expected a string");
  return node.Scalar();
}

std::string YamlReader::String(const std::string& key, const std::string& fallback) const {
  return Has(key) ? String(key) : fallback;
}

std::vector<double> YamlReader::NumberList(const std::string& key) const {
  const YAML::Node node = Get(key);
  if (!node.IsSequence()) FailKey(key, "found " + Describe(node) + ": expected a list of numbers");
  std::vector<double> out;
  for (size_t i = 0; i < node.size(); ++i) {
    out.push_back(ToNumber(node[i], key + "[" + std::to_string(i) + "]"));
  }
  return out;
}

std::vector<double> YamlReader::NumberList(const std::string& key,
                                           std::vector<double> fallback) const {
  return Has(key) ? NumberList(key) : fallback;
}

YamlReader ParseYamlRoot(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(source + ":" + std::to_string(e.mark.line + 1) + ":" +
                     std::to_string(e.mark.column + 1) + ": malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) {
    throw InputError(source + ": expected a YAML mapping at the top level, found " +
                     Describe(root));
  }
  return YamlReader(root, source, "");
}

}  // namespace fleetrhc::internal
