// Typed, validated access to a YAML mapping, with messages that name the file, the line and
// the dotted key path ("grid.steps", "fleet[1].v_max").
#ifndef FLEETRHC_SRC_IO_YAML_READER_H_
#define FLEETRHC_SRC_IO_YAML_READER_H_

#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace fleetrhc::internal {

class YamlReader {
 public:
  YamlReader(YAML::Node node, std::string source, std::string path);

  // Throws InputError "<source>:<line>: <path>: <message>".
  [[noreturn]] void Fail(const std::string& message) const;
  [[noreturn]] void FailKey(const std::string& key, const std::string& message) const;

  bool Has(const std::string& key) const;
  // Rejects keys not in `allowed` (typos would otherwise be silently ignored).
  void RequireOnlyKeys(const std::vector<std::string>& allowed) const;
  // A nested mapping (required / optional).
  YamlReader Map(const std::string& key) const;
  std::optional<YamlReader> OptionalMap(const std::string& key) const;
  // A sequence of mappings.
  std::vector<YamlReader> MapList(const std::string& key) const;

  double Number(const std::string& key) const;  // finite
  double Number(const std::string& key, double fallback) const;
  double NonNegative(const std::string& key, double fallback) const;  // finite, >= 0
  int Integer(const std::string& key) const;
  bool Boolean(const std::string& key, bool fallback) const;
  std::string String(const std::string& key) const;
  std::string String(const std::string& key, const std::string& fallback) const;
  std::vector<double> NumberList(const std::string& key) const;  // finite entries
  std::vector<double> NumberList(const std::string& key, std::vector<double> fallback) const;

  const std::string& source() const { return source_; }
  std::string KeyPath(const std::string& key) const;
  int LineOf(const std::string& key) const;

 private:
  YAML::Node Get(const std::string& key) const;  // required
  double ToNumber(const YAML::Node& node, const std::string& key) const;

  YAML::Node node_;
  std::string source_;
  std::string path_;
};

// Parses YAML text into a top-level mapping; malformed text throws InputError with the
// parser's line and column.
YamlReader ParseYamlRoot(const std::string& text, const std::string& source);

}  // namespace fleetrhc::internal

#endif  // FLEETRHC_SRC_IO_YAML_READER_H_
