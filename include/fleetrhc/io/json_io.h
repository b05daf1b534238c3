// JSON documents of the user contract (DESIGN.md): initial states (ZETA.json), controls
// (U.json) and the rollout checker's report.
#ifndef FLEETRHC_IO_JSON_IO_H_
#define FLEETRHC_IO_JSON_IO_H_

#include <optional>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "fleetrhc/discretization/rollout.h"
#include "fleetrhc/io/input_error.h"
#include "fleetrhc/problem/fleet_problem.h"
#include "fleetrhc/safety/phi3.h"
#include "fleetrhc/safety/certification.h"
#include "fleetrhc/safety/psi_search.h"

namespace fleetrhc {

// Reads and parses a JSON file; throws InputError naming the file on failure.
nlohmann::json ReadJsonFile(const std::string& path);
// Writes `doc` (pretty-printed) through the output rules of common/output_file.h: "-" is
// standard output, a device or FIFO is written in place, a regular file replaced atomically.
// Throws InputError for a path that must not be written, OutputError when the write fails.
void WriteJsonFile(const std::string& path, const nlohmann::json& doc);
// `text` as the whole of `path`, by the same rules (a CSV table, a YAML scenario); OutputError
// when the write fails.
void WriteTextFile(const std::string& path, const std::string& text);
// The partial result of a long run, rewritten as it proceeds: written only where it can be
// replaced (a regular file); a stream or standard output gets the final WriteJsonFile alone.
void WriteJsonCheckpoint(const std::string& path, const nlohmann::json& doc);
// Throws InputError (naming `option`, the path and what was expected) unless `path` may be
// written; checked before a long computation whose result goes there. When the path is "-",
// standard output is kept for the data from here on (the human summary goes to standard
// error). An empty path passes.
void CheckWritable(const std::string& path, const std::string& option = "");

// ZETA.json: {"r": 23.0, "states": [[px, py, v, theta], ...]}, one state per vehicle in the
// model's state order; "r" is optional.
struct InitialStates {
  std::optional<double> r;
  Eigen::VectorXd zeta;  // stacked (fleet.h)
};
InitialStates ParseInitialStates(const nlohmann::json& doc, const Fleet& fleet,
                                 const std::string& source);
nlohmann::json InitialStatesToJson(const Fleet& fleet, const Eigen::VectorXd& zeta,
                                   std::optional<double> r);

// U.json: {"controls": [[[a, delta], ...], ...]}: per vehicle, per step k = 0..N-1, the input.
Eigen::VectorXd ParseControls(const nlohmann::json& doc, const Fleet& fleet, int steps,
                              const std::string& source);
nlohmann::json ControlsToJson(const Fleet& fleet, int steps, const Eigen::VectorXd& controls);

// The rollout checker's report: positions (per vehicle, k = 0..N), states, min_distance
// (m, over k = 0..N_Delta, by the separation in force), min_distance_grid,
// min_distance_continuous, binding_pair, binding_step, terminal_distances, violations,
// feasible.
nlohmann::json RolloutReport(const FleetTrajectory& trajectory, const ProblemSpec& spec,
                             const std::vector<std::string>& vehicle_names, double tolerance);

// The phi3 result document (DESIGN.md): phi3 (m^2), min_distance, min_distance_grid,
// min_distance_continuous (m), status, controls, time_s, plus the starts and counts.
nlohmann::json Phi3ResultToJson(const Fleet& fleet, int steps, const Phi3Result& result,
                                Phi3Backend backend, SeparationKind separation);

// One entry of the psi document's "results" (DESIGN.md): r, psi (m^2), psi_distance (m),
// certified, worst_zeta (as ZETA.json), worst_controls, phi3_evaluations, time_s, and what
// stands behind them: the verdict, the proven upper bound and refutation, the worst case's
// distances at grid points and between samples, each stage's count and best, status counts,
// history and the verification.
nlohmann::json PsiResultToJson(const Fleet& fleet, int steps, const PsiResult& result);
nlohmann::json VerificationToJson(const PsiVerification& verification);

// The certificate of `certify` (DESIGN.md): found, r_star, at_r_star and, when a smaller r was
// evaluated, r_below and below_r_star; every r evaluated with its verdict; what the
// certificate is. `header` (the run's inputs: config, its hash and text, separation, ...) is
// merged in first.
nlohmann::json CertificateToJson(const Fleet& fleet, int steps, const CertifyResult& result,
                                 const nlohmann::json& header);

nlohmann::json ChallengeToJson(const Fleet& fleet, int steps, double r, const ChallengeResult& c,
                               SeparationKind separation);

}  // namespace fleetrhc

#endif  // FLEETRHC_IO_JSON_IO_H_
