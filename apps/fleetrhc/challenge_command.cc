// fleetrhc challenge CERT.json --zeta ZETA.json: does this configuration refute the
// certificate's separation? The certificate carries its config's text, so the challenge
// solves exactly the certified problem.
#include <cmath>
#include <cstdio>

#include "commands.h"
#include "fleetrhc/common/hash.h"
#include "fleetrhc/io/config.h"
#include "fleetrhc/io/json_io.h"
#include "fleetrhc/safety/certification.h"
#include "fleetrhc/safety/initial_state_domain.h"

namespace fleetrhc::cli {

namespace {

// A string field of the certificate, or InputError naming it.
std::string Field(const nlohmann::json& doc, const std::string& path, const char* key) {
  if (!doc.is_object() || !doc.contains(key) || !doc[key].is_string()) {
    throw InputError(path + ": " + key + ": expected a string (a certificate written by "
                     "fleetrhc certify)");
  }
  return doc[key].get<std::string>();
}

}  // namespace

Runner RegisterChallenge(CLI::App& app) {
  struct Args {
    std::string certificate, zeta, json;
  };
  auto args = std::make_shared<Args>();
  app.add_option("certificate", args->certificate, "A certificate (the JSON of fleetrhc certify)")
      ->required();
  app.add_option("--zeta", args->zeta,
                 "The configuration: {\"states\": [[...], ...]} in I(r*) (its \"r\" is ignored)")
      ->required();
  app.add_option("--json", args->json, "Write the verdict here (JSON)");
  return [args]() {
    const nlohmann::json cert = ReadJsonFile(args->certificate);
    if (!cert.is_object() || !cert.contains("found") || !cert["found"].is_boolean()) {
      throw InputError(args->certificate + ": expected a certificate written by fleetrhc certify "
                       "(no \"found\")");
    }
    if (!cert["found"].get<bool>()) {
      throw InputError(args->certificate + ": found: false: the certificate certifies no r");
    }
    if (!cert.contains("r_star") || !cert["r_star"].is_number()) {
      throw InputError(args->certificate + ": r_star: expected a number");
    }
    const double r = cert["r_star"].get<double>();
    const std::string text = Field(cert, args->certificate, "config_text");
    const std::string hash = Field(cert, args->certificate, "config_hash");
    if (HashHex(text) != hash) {
      throw InputError(args->certificate + ": config_text does not match config_hash " + hash +
                       ": the certificate was altered");
    }
    Config config = ParseConfig(text, args->certificate + " (config_text)");
    const std::string separation = Field(cert, args->certificate, "separation");
    if (!FromString(separation, &config.problem.safety.separation)) {
      throw InputError(args->certificate + ": separation: found '" + separation +
                       "': expected 'grid' or 'continuous'");
    }
    config.problem.safety.r = r;
    CheckEffectiveProblem(config, {{"safety.r", args->certificate + ": r_star"},
                                   {"safety.separation", args->certificate + ": separation"}});
    const Fleet& fleet = *config.fleet;
    const InitialStates zeta = ParseInitialStates(ReadJsonFile(args->zeta), fleet, args->zeta);
    // The challenge is about configurations of I(r*) (measured ones under a disturbance bound).
    const InitialStateDomain domain(fleet, config.problem, r);
    if (!domain.Contains(zeta.zeta)) {
      std::string error, note;
      CheckInitialState(fleet, InitialRegionOf(config.problem, r), zeta.zeta, &error, &note);
      throw InputError(args->zeta + ": not a configuration of I(r*) for r* = " +
                       std::to_string(r) + " m: " + (error.empty() ? note : error));
    }
    CheckWritable(args->json, "--json");
    const ChallengeResult c =
        Challenge(fleet, config.grid, config.problem, r, zeta.zeta, Phi3Options{});
    std::printf("challenge of r* = %g m (%s): %s\n", r, args->certificate.c_str(),
                c.verdict.c_str());
    std::printf("%s\n", c.message.c_str());
    std::printf("phi3 = %.6f m^2 (%s), upper bound %s\n", c.phi3.phi3,
                ToString(c.phi3.status).c_str(),
                std::isfinite(c.phi3.upper_bound) ? std::to_string(c.phi3.upper_bound).c_str()
                                                  : "none proven");
    if (!args->json.empty()) {
      WriteJsonFile(args->json, ChallengeToJson(fleet, config.grid.steps(), r, c,
                                                config.problem.safety.separation));
    }
    if (c.verdict == "refuted") return 3;
    return c.verdict == "holds" ? 0 : 4;
  };
}

}  // namespace fleetrhc::cli
