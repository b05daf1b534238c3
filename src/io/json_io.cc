#include "fleetrhc/io/json_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include "fleetrhc/common/output_file.h"

namespace fleetrhc {

using nlohmann::json;

json ReadJsonFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(path + ": cannot read the JSON file: expected an existing regular file");
  }
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the JSON file for reading");
  // Duplicate keys are rejected (nlohmann keeps the last one silently).
  std::vector<std::set<std::string>> keys;
  const json::parser_callback_t reject_duplicates = [&](int /*depth*/, json::parse_event_t event,
                                                        json& parsed) {
    if (event == json::parse_event_t::object_start) keys.emplace_back();
    if (event == json::parse_event_t::object_end && !keys.empty()) keys.pop_back();
    if (event == json::parse_event_t::key && !keys.empty() &&
        !keys.back().insert(parsed.get<std::string>()).second) {
      throw InputError(path + ": duplicate key '" + parsed.get<std::string>() +
                       "': expected each key once per object");
    }
    return true;
  };
  try {
    return json::parse(in, reject_duplicates);
  } catch (const json::parse_error& e) {
    throw InputError(path + ": malformed JSON at byte " + std::to_string(e.byte) + ": " +
                     e.what());
  } catch (const json::exception& e) {  // e.g. a number out of the range of double
    throw InputError(path + ": invalid JSON value: " + e.what());
  }
}

void CheckWritable(const std::string& path, const std::string& option) {
  if (path.empty()) return;
  OutputTarget target;
  std::string error;
  if (!ResolveOutput(path, &target, &error)) {
    throw InputError((option.empty() ? "" : option + ": ") + error);
  }
  if (target.kind == OutputKind::kStandardOutput) ReserveStandardOutputForData();
}

void WriteJsonFile(const std::string& path, const json& doc) {
  // Invalid UTF-8 (a Latin-1 comment in config_text, a path) becomes U+FFFD, not an exception
  // at the end of a long run.
  WriteTextFile(path, doc.dump(2, ' ', false, json::error_handler_t::replace) + "\n");
}

void WriteTextFile(const std::string& path, const std::string& text) {
  std::string error;
  if (!WriteOutputFile(path, text, &error)) throw OutputError(error);  // checked first: exit 2
}

void WriteJsonCheckpoint(const std::string& path, const json& doc) {
  if (AcceptsCheckpoints(path)) WriteJsonFile(path, doc);
}

namespace {
// A JSON array of `size` finite numbers at `where`.
void ReadNumbers(const json& j, int size, const std::string& where, double* out) {
  if (!j.is_array() || static_cast<int>(j.size()) != size) {
    throw InputError(where + ": found " + (j.is_array() ? std::to_string(j.size()) + " entries"
                                                          : std::string(j.type_name())) +
                     ": expected a list of " + std::to_string(size) + " numbers");
  }
  for (int i = 0; i < size; ++i) {
    if (!j[i].is_number()) {
      throw InputError(where + "[" + std::to_string(i) + "]: found " + j[i].dump() +
                       ": expected a number");
    }
    out[i] = j[i].get<double>();
    if (!std::isfinite(out[i])) {
      throw InputError(where + "[" + std::to_string(i) + "]: expected a finite number");
    }
  }
}

const json& RequireArray(const json& doc, const char* key, int size, const std::string& source,
                         const std::string& what) {
  if (!doc.is_object() || !doc.contains(key)) {
    throw InputError(source + ": missing key '" + key + "': expected " + what);
  }
  const json& a = doc[key];
  if (!a.is_array() || static_cast<int>(a.size()) != size) {
    throw InputError(source + ": " + key + ": found " +
                     (a.is_array() ? std::to_string(a.size()) + " entries" : a.type_name()) +
                     ": expected " + what);
  }
  return a;
}

json Vector(const Eigen::Ref<const Eigen::VectorXd>& v) {
  json out = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v(i));
  return out;
}
}  // namespace

InitialStates ParseInitialStates(const json& doc, const Fleet& fleet, const std::string& source) {
  InitialStates out;
  const json& states = RequireArray(doc, "states", fleet.size(), source,
                                    "one state per vehicle (" + std::to_string(fleet.size()) +
                                        " vehicles)");
  out.zeta.resize(fleet.total_state_dim());
  for (int i = 0; i < fleet.size(); ++i) {
    ReadNumbers(states[i], fleet.state_dim(i),
                source + ": states[" + std::to_string(i) + "] (" + fleet.model(i).Name() + ")",
                out.zeta.data() + fleet.state_offset(i));
  }
  if (doc.contains("r")) {
    if (!doc["r"].is_number() || !std::isfinite(doc["r"].get<double>()) ||
        doc["r"].get<double>() <= 0.0) {
      throw InputError(source + ": r: found " + doc["r"].dump() + ": expected a distance > 0 m");
    }
    out.r = doc["r"].get<double>();
  }
  return out;
}

json InitialStatesToJson(const Fleet& fleet, const Eigen::VectorXd& zeta, std::optional<double> r) {
  json doc;
  if (r) doc["r"] = *r;
  doc["states"] = json::array();
  for (int i = 0; i < fleet.size(); ++i) {
    doc["states"].push_back(Vector(zeta.segment(fleet.state_offset(i), fleet.state_dim(i))));
  }
  return doc;
}

Eigen::VectorXd ParseControls(const json& doc, const Fleet& fleet, int steps,
                              const std::string& source) {
  const json& controls = RequireArray(doc, "controls", fleet.size(), source,
                                      "controls for each of the " + std::to_string(fleet.size()) +
                                          " vehicles");
  Eigen::VectorXd out(fleet.total_control_dim(steps));
  for (int i = 0; i < fleet.size(); ++i) {
    const std::string where = source + ": controls[" + std::to_string(i) + "]";
    const json& per_vehicle = controls[i];
    if (!per_vehicle.is_array() || static_cast<int>(per_vehicle.size()) != steps) {
      throw InputError(where + ": found " +
                       (per_vehicle.is_array() ? std::to_string(per_vehicle.size()) + " steps"
                                               : std::string(per_vehicle.type_name())) +
                       ": expected one input per step, N = " + std::to_string(steps));
    }
    const int m = fleet.input_dim(i);
    for (int k = 0; k < steps; ++k) {
      ReadNumbers(per_vehicle[k], m, where + "[" + std::to_string(k) + "]",
                  out.data() + fleet.control_offset(i, steps) + k * m);
    }
  }
  return out;
}

json ControlsToJson(const Fleet& fleet, int steps, const Eigen::VectorXd& controls) {
  json doc;
  doc["controls"] = json::array();
  for (int i = 0; i < fleet.size(); ++i) {
    json per_vehicle = json::array();
    const int m = fleet.input_dim(i);
    for (int k = 0; k < steps; ++k) {
      per_vehicle.push_back(Vector(controls.segment(fleet.control_offset(i, steps) + k * m, m)));
    }
    doc["controls"].push_back(per_vehicle);
  }
  return doc;
}

json RolloutReport(const FleetTrajectory& t, const ProblemSpec& spec,
                   const std::vector<std::string>& vehicle_names, double tolerance) {
  const Fleet& fleet = t.fleet();
  const int N = t.steps();
  const int nd = t.grid().sample_steps();
  json doc;
  doc["vehicles"] = vehicle_names;
  doc["step"] = t.grid().step();
  doc["steps"] = N;
  doc["sample_steps"] = nd;
  doc["separation"] = ToString(spec.safety.separation);
  json positions = json::array(), states = json::array();
  for (int i = 0; i < fleet.size(); ++i) {
    json p = json::array(), s = json::array();
    for (int k = 0; k <= N; ++k) {
      json pk = json::array();
      for (int a = 0; a < fleet.position_dim(); ++a) pk.push_back(t.Position(i, k, a));
      p.push_back(pk);
      s.push_back(Vector(t.State(i, k)));
    }
    positions.push_back(p);
    states.push_back(s);
  }
  doc["positions"] = positions;
  doc["states"] = states;

  if (fleet.size() >= 2) {
    const SeparationSummary grid = SummarizeSeparation(t, nd, SeparationKind::kGrid);
    const SeparationSummary continuous =
        nd >= 1 ? SummarizeSeparation(t, nd, SeparationKind::kContinuous) : grid;
    const SeparationSummary& used =
        spec.safety.separation == SeparationKind::kGrid ? grid : continuous;
    doc["min_distance"] = std::sqrt(used.distance_squared);
    doc["min_distance_grid"] = std::sqrt(grid.distance_squared);
    doc["min_distance_continuous"] = std::sqrt(continuous.distance_squared);
    doc["binding_pair"] = {used.vehicle_i, used.vehicle_j};
    doc["binding_step"] = used.step;
    if (spec.safety.separation == SeparationKind::kContinuous) {
      doc["binding_time"] = (used.step + used.segment_parameter) * t.grid().step();
    } else {
      doc["binding_time"] = used.step * t.grid().step();
    }
    json terminal = json::array();
    for (int i = 0; i < fleet.size(); ++i) {
      for (int j = i + 1; j < fleet.size(); ++j) {
        double d2 = 0.0;
        for (int a = 0; a < fleet.position_dim(); ++a) {
          const double diff = t.Position(i, nd, a) - t.Position(j, nd, a);
          d2 += diff * diff;
        }
        terminal.push_back({{"pair", {i, j}}, {"distance", std::sqrt(d2)}});
      }
    }
    doc["terminal_distances"] = terminal;
  } else {
    doc["min_distance"] = nullptr;
    doc["min_distance_grid"] = nullptr;
    doc["min_distance_continuous"] = nullptr;
    doc["binding_pair"] = nullptr;
    doc["binding_step"] = nullptr;
    doc["terminal_distances"] = json::array();
  }
  json violations = json::array();
  for (const Violation& v : CheckTrajectory(t, spec, tolerance)) {
    violations.push_back({{"constraint", v.constraint},
                          {"kind", v.kind},
                          {"vehicles", v.vehicles},
                          {"step", v.step},
                          {"value", v.value}});
  }
  doc["feasible"] = violations.empty();
  doc["violations"] = violations;
  doc["tolerance"] = tolerance;
  return doc;
}

json Phi3ResultToJson(const Fleet& fleet, int steps, const Phi3Result& result,
                      Phi3Backend backend, SeparationKind separation) {
  json doc;
  doc["r"] = result.r;
  doc["status"] = ToString(result.status);
  doc["message"] = result.message;
  doc["backend"] = ToString(backend);
  doc["separation"] = ToString(separation);
  doc["phi3"] = result.phi3;
  doc["min_distance"] = result.status == Phi3Status::kInfeasible ? 0.0 : result.min_distance;
  doc["min_distance_grid"] = result.min_distance_grid;
  doc["min_distance_continuous"] = result.min_distance_continuous;
  doc["verified"] = result.verified;
  doc["controls"] = result.controls.size() == fleet.total_control_dim(steps)
                        ? ControlsToJson(fleet, steps, result.controls)["controls"]
                        : json::array();
  // Never a non-finite number: null when nothing was proven.
  doc["upper_bound"] = std::isfinite(result.upper_bound) ? json(result.upper_bound) : json(nullptr);
  doc["gap"] = std::isfinite(result.gap) ? json(result.gap) : json(nullptr);
  doc["bound"] = {{"method", result.bound.method},
                  {"pair", result.bound.vehicle_i >= 0
                               ? json::array({result.bound.vehicle_i, result.bound.vehicle_j})
                               : json(nullptr)},
                  {"steps", result.bound.steps},
                  {"nodes", result.bound.nodes},
                  {"time_s", result.bound.time_s}};
  doc["combinations"] = result.combinations;
  doc["distinct_maxima"] = result.distinct_maxima;
  doc["spread"] = result.spread;
  doc["iterations"] = result.iterations;
  doc["evaluations"] = result.evaluations;
  json starts = json::array();
  for (const Phi3Start& s : result.starts) {
    starts.push_back({{"origin", s.origin},
                      {"repaired", s.repaired},
                      {"candidate_separation", s.candidate_separation},
                      {"candidate_violation", s.candidate_violation},
                      {"feasible", s.feasible},
                      {"value", s.feasible ? json(s.value) : json(nullptr)},
                      {"solver_status", ToString(s.solver_status)},
                      {"optimality", s.optimality},
                      {"iterations", s.iterations},
                      {"time_s", s.time_s}});
  }
  doc["starts"] = starts;
  doc["time_s"] = result.time_s;
  return doc;
}

namespace {
// A number, or null when it is not finite (never an infinity in a result).
json Finite(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

// Each stage's evaluations, best (m^2 and m) and time.
json StagesToJson(const std::vector<PsiStage>& stages) {
  json out = json::array();
  for (const PsiStage& s : stages) {
    out.push_back({{"name", s.name},
                   {"evaluations", s.evaluations},
                   {"subfleet_evaluations", s.subfleet_evaluations},
                   {"time_s", s.time_s},
                   {"best", Finite(s.best)},
                   {"best_distance", std::isfinite(s.best) ? json(std::sqrt(std::max(0.0, s.best)))
                                                           : json(nullptr)}});
  }
  return out;
}
}  // namespace

json VerificationToJson(const PsiVerification& v) {
  json doc = {{"performed", v.performed}};
  if (!v.performed) {
    if (!v.message.empty()) doc["message"] = v.message;
    return doc;
  }
  doc["verifiers"] = v.verifiers;
  doc["verified"] = v.verified;
  doc["checked"] = v.checked;
  doc["corrected"] = v.corrected;
  doc["verifier_phi3"] = v.verifier_phi3;
  doc["relative_excess"] = v.relative_excess;
  doc["message"] = v.message;
  return doc;
}

json PsiResultToJson(const Fleet& fleet, int steps, const PsiResult& result) {
  json doc;
  doc["r"] = result.r;
  doc["status"] = ToString(result.status);
  doc["verdict"] = ToString(VerdictOf(result));
  doc["message"] = result.message;
  const bool ok = result.status == PsiStatus::kOk;
  // Never a non-finite number reported as a result: null when psi is unknown.
  doc["psi"] = ok ? json(result.psi) : json(nullptr);
  doc["psi_distance"] = ok ? json(result.psi_distance) : json(nullptr);
  doc["certified"] = ok && result.certified;
  doc["psi_upper_bound"] = ok ? Finite(result.psi_upper_bound) : json(nullptr);
  doc["psi_upper_bound_distance"] =
      ok && std::isfinite(result.psi_upper_bound)
          ? json(std::sqrt(std::max(0.0, result.psi_upper_bound)))
          : json(nullptr);
  doc["refuted"] = ok && result.refuted;
  const Phi3Record& worst = result.worst;
  doc["worst_zeta"] = ok ? InitialStatesToJson(fleet, worst.zeta, result.r) : json(nullptr);
  doc["worst_controls"] = ok && worst.controls.size() == fleet.total_control_dim(steps)
                              ? ControlsToJson(fleet, steps, worst.controls)["controls"]
                              : json::array();
  doc["worst_status"] = ToString(worst.status);
  doc["worst_upper_bound"] = ok ? Finite(worst.upper_bound) : json(nullptr);
  doc["worst_min_distance_grid"] = worst.min_distance_grid;
  doc["worst_min_distance_continuous"] = worst.min_distance_continuous;
  doc["phi3_evaluations"] = result.evaluations;
  doc["subfleet_evaluations"] = result.subfleet_evaluations;
  doc["confirmations"] = result.confirmations;
  doc["optimal"] = result.optimal;
  doc["local"] = result.local;
  doc["partial"] = result.partial;
  doc["infeasible"] = result.infeasible;
  doc["failed"] = result.failed;
  doc["unresolved"] = result.unresolved;
  doc["refuted_early"] = result.refuted_early;
  doc["restarts"] = result.restarts;
  doc["stages"] = StagesToJson(result.stages);
  json history = json::array();
  for (const auto& [evaluations, psi] : result.history) history.push_back({evaluations, psi});
  doc["history"] = history;
  doc["verification"] = VerificationToJson(result.verification);
  doc["time_s"] = result.time_s;
  return doc;
}

json CertificateToJson(const Fleet& fleet, int steps, const CertifyResult& c,
                       const json& header) {
  json doc = header;
  doc["found"] = c.found;
  doc["message"] = c.message;
  doc["what_this_is"] =
      "r_star is certified by its own psi: the least verified phi3 over the configurations of "
      "I(r_star) that the listed search stages and verifiers evaluated, an upper estimate of "
      "the true minimum that survived them, not a proof that no configuration is worse. A "
      "refutation (verdict refuted) is proven: its worst configuration carries an upper bound "
      "on phi3 below rho_min^2. Test a configuration of your own with fleetrhc challenge.";
  doc["monotonicity_note"] =
      "psi is not monotone in r at the scale of one step of closure, so bisection can step over "
      "a certified r below a refuted one; every r evaluated is listed with its verdict";
  doc["monotonicity_violations"] = c.monotonicity_violations;
  json evaluated = json::array();
  for (const PsiResult& r : c.evaluated) {
    const bool ok = r.status == PsiStatus::kOk;
    const bool attacked = std::any_of(c.attacks.begin(), c.attacks.end(),
                                      [&](const PsiResult& a) { return a.r == r.r; });
    evaluated.push_back({{"r", r.r},
                         {"attacked", attacked},
                         {"verdict", ToString(VerdictOf(r))},
                         {"psi", ok ? json(r.psi) : json(nullptr)},
                         {"psi_distance", ok ? json(r.psi_distance) : json(nullptr)},
                         {"psi_upper_bound", ok ? Finite(r.psi_upper_bound) : json(nullptr)},
                         {"certified", ok && r.certified},
                         {"refuted", ok && r.refuted},
                         {"verified", r.verification.verified},
                         {"phi3_evaluations", r.evaluations},
                         {"time_s", r.time_s},
                         // What keeps the verdict, re-checkable with phi3 and challenge.
                         {"worst_zeta", ok && r.worst.zeta.size() > 0
                                            ? InitialStatesToJson(fleet, r.worst.zeta, r.r)
                                            : json(nullptr)},
                         {"worst_status", ok ? json(ToString(r.worst.status)) : json(nullptr)}});
  }
  doc["evaluated"] = evaluated;
  // Each attack on an r* (CertifyOptions::attack_samples), as it was run.
  json attacks = json::array();
  for (const PsiResult& a : c.attacks) {
    const bool ok = a.status == PsiStatus::kOk;
    attacks.push_back({{"r", a.r},
                       {"verdict", ToString(VerdictOf(a))},
                       {"psi_distance", ok ? json(a.psi_distance) : json(nullptr)},
                       {"worst_zeta", ok ? InitialStatesToJson(fleet, a.worst.zeta, a.r)
                                         : json(nullptr)},
                       {"verified", a.verification.verified},
                       {"phi3_evaluations", a.evaluations},
                       {"subfleet_evaluations", a.subfleet_evaluations},
                       {"stages", StagesToJson(a.stages)},
                       {"time_s", a.time_s}});
  }
  doc["attacks"] = attacks;
  if (c.found) {
    doc["r_star"] = c.r_star;
    doc["at_r_star"] = PsiResultToJson(fleet, steps, c.at_r_star);
    if (c.r_below > 0.0) {
      doc["r_below"] = c.r_below;
      doc["below_refuted"] = c.below_refuted;
      doc["below_r_star"] = PsiResultToJson(fleet, steps, c.below_r_star);
    }
  }
  return doc;
}

json ChallengeToJson(const Fleet& fleet, int steps, double r, const ChallengeResult& c,
                     SeparationKind separation) {
  json doc = {{"r", r},
              {"verdict", c.verdict},
              {"message", c.message},
              {"threshold", c.threshold},
              {"refutes", c.verdict == "refuted"}};
  doc["phi3"] = Phi3ResultToJson(fleet, steps, c.phi3, Phi3Backend::kPolakHe, separation);
  return doc;
}

}  // namespace fleetrhc
