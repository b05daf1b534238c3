#include "fleetrhc/io/config.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fleetrhc/models/builtin_models.h"
#include "io/config_sections.h"
#include "io/yaml_reader.h"

namespace fleetrhc {

namespace {
using internal::YamlReader;

constexpr double kDegToRad = M_PI / 180.0;
// Sizes beyond which a config is rejected rather than exhausting memory: the sensitivities
// grow as N^2 per vehicle.
constexpr int kMaxVehicles = 1000;
constexpr int kMaxSteps = 10000;

std::string Num(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

double Positive(const YamlReader& r, const std::string& key) {
  const double v = r.Number(key);
  if (v <= 0.0) r.FailKey(key, "found " + Num(v) + ": expected a number > 0");
  return v;
}

// An angle (rate) given either in radians under `key` or in degrees under `key_deg`.
double Angle(const YamlReader& r, const std::string& key, const std::string& key_deg) {
  const bool rad = r.Has(key), deg = r.Has(key_deg);
  if (rad == deg) {
    r.Fail("expected exactly one of '" + key + "' (rad) or '" + key_deg + "' (degrees)" +
           (rad ? ", found both" : ", found neither"));
  }
  return rad ? Positive(r, key) : Positive(r, key_deg) * kDegToRad;
}

// Builds a model and turns a parameter error ("v_min = 17 exceeds ...") into an InputError
// pointing at the offending key.
template <class Model, class Params>
std::shared_ptr<const VehicleModel> Build(const YamlReader& r, const Params& params) {
  std::string error;
  if (!params.Validate(&error)) {
    const std::string field = error.substr(0, error.find(' '));
    r.FailKey(field, error);
  }
  return std::make_shared<Model>(params);
}

// The ambient velocity (wind, current) of `ambient:`, m/s, 3 components (z = 0 in 2-D).
Eigen::Vector3d ParseAmbient(const YamlReader& root) {
  const auto a = root.OptionalMap("ambient");
  if (!a) return Eigen::Vector3d::Zero();
  a->RequireOnlyKeys({"velocity", "speed", "toward_deg"});
  if (a->Has("velocity") == (a->Has("speed") || a->Has("toward_deg"))) {
    a->Fail("expected either 'velocity' ([vx, vy] or [vx, vy, vz], m/s) or 'speed' (m/s) with "
            "'toward_deg' (the direction the air moves to, degrees counterclockwise from +x)");
  }
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  if (a->Has("velocity")) {
    const std::vector<double> v = a->NumberList("velocity");
    if (v.size() != 2 && v.size() != 3) {
      a->FailKey("velocity", "found " + std::to_string(v.size()) + " components: expected 2 or 3");
    }
    for (size_t c = 0; c < v.size(); ++c) w(c) = v[c];
  } else {
    const double speed = a->Number("speed");
    if (speed < 0.0) a->FailKey("speed", "found " + Num(speed) + ": expected a speed >= 0 m/s");
    const double toward = a->Number("toward_deg", 0.0) * kDegToRad;
    w << speed * std::cos(toward), speed * std::sin(toward), 0.0;
  }
  if (w.norm() > 100.0) a->Fail("found a wind of " + Num(w.norm()) + " m/s: expected at most 100 m/s");
  return w;
}

std::shared_ptr<const VehicleModel> ParseModel(const YamlReader& r, const std::string& model,
                                               const Eigen::Vector3d& ambient) {
  auto no_ambient = [&]() {
    if (ambient.norm() > 0.0) {
      r.FailKey("model", "'" + model + "' has no ambient drift (its velocity is its state): "
                         "expected a fleet of unicycle, kinematic_bicycle or fixed_wing models "
                         "with 'ambient'");
    }
  };
  auto planar = [&]() {
    if (ambient(2) != 0.0) {
      r.FailKey("model", "'" + model + "' is planar: expected a 2-component ambient velocity");
    }
  };
  const std::vector<std::string> common = {"model", "count", "name"};
  auto keys = [&](std::vector<std::string> extra) {
    extra.insert(extra.end(), common.begin(), common.end());
    r.RequireOnlyKeys(extra);
  };
  if (model == "unicycle") {
    keys({"v_min", "v_max", "accel_max", "yaw_rate_max", "yaw_rate_max_deg_s"});
    UnicycleParams p;
    p.v_min = r.Number("v_min");
    p.v_max = r.Number("v_max");
    p.accel_max = Positive(r, "accel_max");
    p.yaw_rate_max = Angle(r, "yaw_rate_max", "yaw_rate_max_deg_s");
    planar();
    p.ambient = ambient.head<2>();
    return Build<UnicycleModel>(r, p);
  }
  if (model == "double_integrator_2d" || model == "double_integrator_3d") {
    keys({"v_min", "v_max", "accel_max"});
    DoubleIntegratorParams p;
    p.v_min = r.Number("v_min", 0.0);
    p.v_max = Positive(r, "v_max");
    p.accel_max = Positive(r, "accel_max");
    no_ambient();
    if (model == "double_integrator_2d") return Build<DoubleIntegrator2dModel>(r, p);
    return Build<DoubleIntegrator3dModel>(r, p);
  }
  if (model == "kinematic_bicycle") {
    keys({"wheelbase", "v_min", "v_max", "accel_max", "steer_max", "steer_max_deg"});
    KinematicBicycleParams p;
    p.wheelbase = Positive(r, "wheelbase");
    planar();
    p.ambient = ambient.head<2>();
    p.v_min = r.Number("v_min");
    p.v_max = r.Number("v_max");
    p.accel_max = Positive(r, "accel_max");
    p.steer_max = Angle(r, "steer_max", "steer_max_deg");
    return Build<KinematicBicycleModel>(r, p);
  }
  if (model == "fixed_wing") {
    keys({"v_min", "v_max", "accel_max", "yaw_rate_max", "yaw_rate_max_deg_s", "climb_rate_max",
          "altitude_min", "altitude_max"});
    FixedWingParams p;
    p.ambient = ambient;
    p.v_min = r.Number("v_min");
    p.v_max = r.Number("v_max");
    p.accel_max = Positive(r, "accel_max");
    p.yaw_rate_max = Angle(r, "yaw_rate_max", "yaw_rate_max_deg_s");
    p.climb_rate_max = Positive(r, "climb_rate_max");
    p.altitude_min = r.Number("altitude_min", -INFINITY);
    p.altitude_max = r.Number("altitude_max", INFINITY);
    return Build<FixedWingModel>(r, p);
  }
  std::string names;
  for (const auto& n : BuiltinModelNames()) names += (names.empty() ? "" : ", ") + n;
  r.FailKey("model", "unknown model '" + model + "': expected one of " + names);
}

Eigen::VectorXd Point(const YamlReader& r, const std::string& key, int d, bool required) {
  if (!required && !r.Has(key)) return Eigen::VectorXd::Zero(d);
  const std::vector<double> v = r.NumberList(key);
  if (static_cast<int>(v.size()) != d) {
    r.FailKey(key, "found " + std::to_string(v.size()) + " coordinates: expected " +
                       std::to_string(d) + " (the fleet's position dimension)");
  }
  return Eigen::Map<const Eigen::VectorXd>(v.data(), d);
}

void ParseFleet(const YamlReader& root, Config* config) {
  const Eigen::Vector3d ambient = ParseAmbient(root);
  std::vector<std::shared_ptr<const VehicleModel>> models;
  const std::vector<YamlReader> groups = root.MapList("fleet");
  if (groups.empty()) root.FailKey("fleet", "found an empty list: expected at least one vehicle");
  for (const YamlReader& g : groups) {
    const std::string model = g.String("model");
    const int count = g.Has("count") ? g.Integer("count") : 1;
    if (count < 1 || count > kMaxVehicles) {
      g.FailKey("count", "found " + std::to_string(count) + ": expected 1 to " +
                             std::to_string(kMaxVehicles));
    }
    if (static_cast<int>(models.size()) + count > kMaxVehicles) {
      g.FailKey("count", "the fleet would have more than " + std::to_string(kMaxVehicles) +
                             " vehicles");
    }
    const std::string name = g.String("name", model);
    auto m = ParseModel(g, model, ambient);
    for (int c = 0; c < count; ++c) {
      models.push_back(m);
      config->vehicle_names.push_back(count == 1 ? name : name + "_" + std::to_string(c));
    }
  }
  const int d = models.front()->PositionDim();
  for (size_t i = 0; i < models.size(); ++i) {
    if (models[i]->PositionDim() != d) {
      root.FailKey("fleet", "vehicle " + std::to_string(i) + " (" + models[i]->Name() + ") is " +
                                std::to_string(models[i]->PositionDim()) + "-D but vehicle 0 is " +
                                std::to_string(d) + "-D: expected one position dimension");
    }
  }
  config->fleet = std::make_unique<Fleet>(std::move(models));
}

void ParseGrid(const YamlReader& root, Config* config) {
  const YamlReader g = root.Map("grid");
  g.RequireOnlyKeys({"horizon", "steps", "step", "sample_time", "integrator"});
  const double horizon = Positive(g, "horizon");
  const double sample_time = Positive(g, "sample_time");
  if (g.Has("steps") == g.Has("step")) {
    g.Fail("expected exactly one of 'steps' (N) or 'step' (sigma, s)");
  }
  int steps = 0;
  if (g.Has("steps")) {
    steps = g.Integer("steps");
    if (steps < 1 || steps > kMaxSteps) {
      g.FailKey("steps", "found " + std::to_string(steps) + ": expected 1 to " +
                             std::to_string(kMaxSteps));
    }
  } else {
    const double step = Positive(g, "step");
    const double n = horizon / step;
    if (!(n <= kMaxSteps)) {
      g.FailKey("step", "found " + Num(step) + ": horizon / step = " + Num(n) +
                            " steps, expected at most " + std::to_string(kMaxSteps));
    }
    if (std::abs(n - std::round(n)) > 1e-9 * n || std::round(n) < 1) {
      g.FailKey("step", "found " + Num(step) + ": expected horizon / step = " + Num(n) +
                            " to be an integer");
    }
    steps = static_cast<int>(std::round(n));
  }
  std::string error;
  if (!TimeGrid::Create(horizon, steps, sample_time, &config->grid, &error)) {
    // The grid's message starts with the quantity at fault.
    const std::string quantity = error.substr(0, error.find(' '));
    g.FailKey(quantity == "steps" ? (g.Has("steps") ? "steps" : "step") : quantity, error);
  }
  const std::string integrator = g.String("integrator", "euler");
  Integrator kind;
  if (!FromString(integrator, &kind)) {
    g.FailKey("integrator", "found '" + integrator + "': expected euler (the paper's (37)) or rk4");
  }
  config->grid.set_integrator(kind);
}

// Fails at `key_path` ("safety.disturbance.gust"): at the deepest map of the path the file
// has, so the message carries that key's line.
[[noreturn]] void FailAtKey(const YamlReader& root, const std::string& key_path,
                            const std::string& message) {
  YamlReader at = root;
  std::string rest = key_path;
  for (size_t dot = rest.find('.'); dot != std::string::npos; dot = rest.find('.')) {
    const std::optional<YamlReader> next = at.OptionalMap(rest.substr(0, dot));
    if (!next) break;
    at = *next;
    rest = rest.substr(dot + 1);
  }
  at.FailKey(rest, message);
}

void ParseProblem(const YamlReader& root, Config* config) {
  const int d = config->fleet->position_dim();
  ProblemSpec& spec = config->problem;

  const YamlReader s = root.Map("safety");
  s.RequireOnlyKeys({"rho_min", "r", "separation", "terminal_set", "disturbance"});
  spec.safety.rho_min = Positive(s, "rho_min");
  spec.safety.r = Positive(s, "r");
  const std::string separation = s.String("separation", "grid");
  if (!FromString(separation, &spec.safety.separation)) {
    s.FailKey("separation", "found '" + separation + "': expected 'grid' or 'continuous'");
  }
  const YamlReader ts = s.Map("terminal_set");
  ts.RequireOnlyKeys({"center", "radius"});
  spec.safety.terminal_set.center = Point(ts, "center", d, false);
  spec.safety.terminal_set.radius = Positive(ts, "radius");
  if (const auto db = s.OptionalMap("disturbance")) {
    db->RequireOnlyKeys({"position_error", "gust", "model_error"});
    DisturbanceBound& b = spec.safety.disturbance;
    b.position_error = db->NonNegative("position_error", 0.0);
    b.gust = db->NonNegative("gust", 0.0);
    b.model_error = db->NonNegative("model_error", 0.0);
  }

  if (const auto h = root.OptionalMap("holding_pattern")) {
    h->RequireOnlyKeys({"center", "radius"});
    spec.holding_pattern = HoldingPattern{Point(*h, "center", d, false), Positive(*h, "radius")};
  }

  spec.cost.center = Eigen::VectorXd::Zero(d);
  if (const auto c = root.OptionalMap("cost")) {
    const std::string type = c->String("type");
    if (!FromString(type, &spec.cost.type)) {
      c->FailKey("type", "found '" + type +
                             "': expected one of none, fuel, arrival, join_holding, formation");
    }
    // Only the keys the cost uses: a key that would be ignored is an error.
    switch (spec.cost.type) {
      case CostType::kNone:
      case CostType::kFuel: c->RequireOnlyKeys({"type"}); break;
      case CostType::kArrival: c->RequireOnlyKeys({"type", "weight", "target_time"}); break;
      case CostType::kJoinHolding:
        c->RequireOnlyKeys({"type", "weight", "center", "radius"});
        break;
      case CostType::kFormation: c->RequireOnlyKeys({"type", "radius"}); break;
    }
    spec.cost.weight = c->Number("weight", 1.0);
    if (spec.cost.weight < 0.0) {
      c->FailKey("weight", "found " + Num(spec.cost.weight) + ": expected a weight >= 0");
    }
    spec.cost.target_time = c->Number("target_time", config->grid.horizon());
    spec.cost.center = Point(*c, "center", d, false);
    if (spec.cost.type == CostType::kJoinHolding || spec.cost.type == CostType::kFormation) {
      spec.cost.radius = Positive(*c, "radius");
    }
  }
  // The rules across fields belong to the library (CheckProblemSpec); here they get the
  // file and line of the key at fault.
  if (const std::optional<SpecViolation> v = CheckProblemSpec(spec, config->grid, d)) {
    FailAtKey(root, v->key, v->message);
  }
}
}  // namespace

namespace internal {
const std::vector<std::string>& ConfigKeys() {
  static const std::vector<std::string> keys = {"name",   "fleet",           "grid",   "safety",
                                                "holding_pattern", "cost", "ambient"};
  return keys;
}

void ParseConfigSections(const YamlReader& root, Config* config) {
  config->name = root.String("name", "");
  ParseFleet(root, config);
  ParseGrid(root, config);
  ParseProblem(root, config);
}
}  // namespace internal

Config ParseConfig(const std::string& text, const std::string& source) {
  Config config;
  config.source = source;
  try {
    const YamlReader root = internal::ParseYamlRoot(text, source);
    root.RequireOnlyKeys(internal::ConfigKeys());
    internal::ParseConfigSections(root, &config);
  } catch (const YAML::Exception& e) {  // e.g. a key that is not a scalar
    throw InputError(source + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  return config;
}

Config LoadConfig(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(path + ": cannot read the config file: expected an existing regular file");
  }
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read the config file (does it exist?)");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseConfig(buffer.str(), path);
}

InputKind DetectInputKind(const std::string& path) {
  try {
    const YAML::Node root = YAML::LoadFile(path);
    if (root.IsMap()) {
      if (root["simulation"]) return InputKind::kScenario;
      if (root["axes"]) return InputKind::kSweep;
    }
  } catch (const YAML::Exception&) {
    // Unreadable or malformed: the config loader reports it with the file and line.
  }
  return InputKind::kConfig;
}

}  // namespace fleetrhc
