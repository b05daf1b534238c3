// fleetrhc psi / certify: the worst-case search psi(r) (43) and the smallest certified r.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "commands.h"
#include "fleetrhc/common/output_file.h"
#include "fleetrhc/io/config.h"
#include "fleetrhc/io/json_io.h"
#include "fleetrhc/io/sqlite_store.h"
#include "fleetrhc/problem/separation.h"
#include "fleetrhc/safety/initial_state_domain.h"
#include "fleetrhc/safety/initial_state_sampler.h"
#include "fleetrhc/safety/certification.h"
#include "fleetrhc/safety/psi_search.h"
#include "fleetrhc/safety/psi_verification.h"
#include "fleetrhc/viz/replay.h"
#include "fleetrhc/io/sweep.h"
#include "fleetrhc/viz/line_plot.h"
#include "fleetrhc/viz/trajectory_figure.h"
#include "distributed.h"
#include "progress.h"

namespace fleetrhc::cli {

namespace {

// Options shared by psi and certify.
struct SearchArgs {
  std::string config, separation, method = "combined", db, json, out;
  std::vector<std::string> seeds;
  int samples = 5000;
  int64_t seed = 1;
  int threads = 0;
  int starts = -1;       // -1: not given (the default multi-start, adaptive)
  int edge_starts = -1;  // -1: not given (64, at most --samples)
  int pair_evaluations = -1;     // -1: automatic (--samples / 4 within [min(--samples, 300), 1500])
  int cluster_evaluations = -1;  // -1: automatic (PsiOptions::ClusterBudget)
  int attack_samples = -1;  // -1: the command's default (psi: none; certify, sweep: automatic)
  int attack_walks = 4;
  bool no_db = false, quiet = false, no_verify = false, early_stop = false;
  bool full_evaluations = false;
  bool full_search = false;  // certify and sweep: early_stop unless this is set
};

// certify and sweep bracket r*: an r with a confirmed phi3 below rho_min^2 is not certified
// whatever the rest of its budget finds, so they stop there by default (--early-stop).
void AddFullSearchFlag(CLI::App& app, SearchArgs* args) {
  app.get_option("--early-stop")
      ->description("The default here: stop each r at the first confirmed phi3 below rho_min^2 "
                    "(the robust one's under a disturbance bound) or the first unresolved "
                    "evaluation, which settles that r is not certified");
  app.add_flag("--full-search", args->full_search,
               "Spend every r's whole budget even after its verdict is settled (a lower psi "
               "for the r's that are not certified; r* is the same)");
}

// early_stop from --full-search (the two flags exclude each other).
void ApplyFullSearchFlag(SearchArgs* args) {
  if (args->full_search && args->early_stop) {
    throw InputError("--full-search and --early-stop: expected at most one of them");
  }
  args->early_stop = !args->full_search;
}

void AddSearchOptions(CLI::App& app, SearchArgs* args) {
  app.add_option("config", args->config, "Config file (YAML)")->required();
  app.add_option("--samples", args->samples,
                 "phi3 evaluations per r: the vectors of I(r) the search evaluates (default "
                 "5000, the paper's protocol)");
  app.add_option("--seed", args->seed, "Seed of the random vectors of I(r) (default 1)");
  app.add_option("--threads", args->threads, "Worker threads (default: all cores)");
  app.add_option("--method", args->method,
                 "combined (default: the pair stage, clusters and edge starts, then screening, "
                 "descents and Hooke-Jeeves seeded from them) | descent | hooke-jeeves (the "
                 "paper's)");
  app.add_option("--separation", args->separation,
                 "grid | continuous (default: the config's safety.separation)");
  app.add_option("--starts", args->starts,
                 "Local solves per phi3 at most, from the best distinct combinations of evasive "
                 "manoeuvres (default 6, adaptive)");
  app.add_option("--pair-evaluations", args->pair_evaluations,
                 "Two-vehicle phi3 evaluations of the pair stage (combined; default --samples / "
                 "4, within [min(--samples, 300), 1500])");
  app.add_option("--cluster-evaluations", args->cluster_evaluations,
                 "Three- and four-vehicle phi3 evaluations of the cluster stage (combined; "
                 "default: as many as the pair stage's)");
  app.add_option("--attack-samples", args->attack_samples,
                 "The attack: random converging clusters (general triangles, every twist and "
                 "speed of its own) screened per kind of cluster, then confirmed walks from the "
                 "best (psi: a stage of every r, default 0; certify and sweep: run at r* before "
                 "it is reported, and at each r* that replaces a refuted one, default --samples "
                 "/ 5 within [min(--samples, 200), 1000]; 0: none)");
  app.add_option("--attack-walks", args->attack_walks,
                 "The attack's confirmed pattern searches per kind of cluster (default 4)");
  app.add_option("--db", args->db,
                 "Result store (SQLite): every phi3 evaluation is recorded there and reused "
                 "when the run is restarted (default: DIR/fleetrhc-psi-<fingerprint>.sqlite, "
                 "DIR = --out or the current directory)");
  app.add_flag("--no-db", args->no_db, "Keep evaluations in memory only (not resumable)");
  app.add_flag("--no-verify", args->no_verify,
               "Skip the re-verification of each worst case (Polak-He from 64 distinct starts, "
               "then IPOPT's multi-start, both with the relaxation bound)");
  app.add_flag("--full-evaluations", args->full_evaluations,
               "Evaluate every phi3 to the end, also where the search only needs to know that "
               "it is above the value a probe must beat (the default stops there: the same "
               "moves, faster)");
  app.add_flag("--quiet", args->quiet, "No progress on stderr");
  app.add_option("--seeds", args->seeds,
                 "Configurations to start from, before the random vectors (repeatable): a psi "
                 "or certify JSON (its worst cases) or a ZETA.json; each is used at every r "
                 "whose I(r) contains it");
  app.add_option("--edge-starts", args->edge_starts,
                 "Configurations with a vehicle on the edge of S moving straight out, the ones a "
                 "wind or current pushes out of S (default 64)");
  app.add_flag("--early-stop", args->early_stop,
               "Stop each r at the first confirmed phi3 below rho_min^2 (the robust one's "
               "(rho_min + 2e)^2 under a disturbance bound) or the first unresolved evaluation: "
               "enough to know r is not certified (its psi is then an upper estimate)");
  app.add_option("--json", args->json, "Write the results here (JSON)");
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

struct Search {
  Config config;
  PsiOptions options;
  std::vector<Eigen::VectorXd> seeds;  // from --seeds, in file order
  std::string config_text, config_hash, fingerprint, db_path;
  std::unique_ptr<EvaluationStore> store;
};

// r (from `what`, e.g. --r-min) obeys the problem's rules (r >= rho_min: CheckProblemSpec).
void CheckR(double r, const Config& config, const std::string& what) {
  ProblemSpec at_r = config.problem;
  at_r.safety.r = r;
  CheckEffectiveProblem(config, {{"safety.r", what}}, &at_r);
}

// I(r) must be sampleable: exit 2 when it is empty or nearly so.
void CheckDomain(const Search& s, double r) {
  InitialStateSampler sampler(*s.config.fleet, s.config.problem, r, s.options.seed,
                              s.options.sampler_attempts);
  const std::string diagnosis = sampler.Diagnose();
  Eigen::VectorXd zeta;
  // A nearly empty I(r) is refused too: its rejection sampler would take ~1e4+ draws per
  // vector, and a search there would say little.
  if (!diagnosis.empty() || !sampler.Sample(0, &zeta)) {
    std::ostringstream m;
    m << s.config.source << ": r = " << r << " m: "
      << (diagnosis.empty() ? "no vector of I(r) could be drawn" : diagnosis)
      << ": expected a smaller r or a larger terminal set";
    throw InputError(m.str());
  }
}

// `worker`: an MPI rank that only evaluates (no store, no output files). `config_text` (may
// be null): the config itself, instead of reading args.config (a sweep's condition).
Search PrepareSearch(const SearchArgs& args, bool worker, const std::string* config_text = nullptr) {
  Search s;
  s.config = config_text != nullptr ? ParseConfig(*config_text, args.config) : LoadConfig(args.config);
  const Fleet& fleet = *s.config.fleet;
  if (fleet.size() < 2) {
    throw InputError(args.config + ": fleet: found " + std::to_string(fleet.size()) +
                     " vehicle: psi needs at least 2");
  }
  if (!args.separation.empty() &&
      !FromString(args.separation, &s.config.problem.safety.separation)) {
    throw InputError("--separation: found '" + args.separation +
                     "': expected 'grid' or 'continuous'");
  }
  // The effective problem, after the override: e.g. a disturbance bound with --separation grid.
  CheckEffectiveProblem(s.config, args.separation.empty()
                                      ? std::map<std::string, std::string>{}
                                      : std::map<std::string, std::string>{
                                            {"safety.separation", "--separation"}});
  if (!FromString(args.method, &s.options.method)) {
    throw InputError("--method: found '" + args.method +
                     "': expected 'combined', 'descent' or 'hooke-jeeves'");
  }
  if (args.samples < 1) {
    throw InputError("--samples: found " + std::to_string(args.samples) + ": expected >= 1");
  }
  if (args.samples > 10000000) {
    throw InputError("--samples: found " + std::to_string(args.samples) + ": expected <= 10000000");
  }
  if (args.seed < 0) {
    throw InputError("--seed: found " + std::to_string(args.seed) + ": expected >= 0");
  }
  if (args.threads < 0 || args.threads > 1024) {
    throw InputError("--threads: found " + std::to_string(args.threads) +
                     ": expected 0 (all cores) to 1024");
  }
  if (args.starts != -1 && (args.starts < 1 || args.starts > 10000)) {
    throw InputError("--starts: found " + std::to_string(args.starts) + ": expected 1 to 10000");
  }
  if (args.edge_starts != -1 && (args.edge_starts < 0 || args.edge_starts > args.samples)) {
    throw InputError("--edge-starts: found " + std::to_string(args.edge_starts) +
                     ": expected 0 to --samples = " + std::to_string(args.samples));
  }
  if (args.pair_evaluations != -1 &&
      (args.pair_evaluations < 0 || args.pair_evaluations > 10000000)) {
    throw InputError("--pair-evaluations: found " + std::to_string(args.pair_evaluations) +
                     ": expected 0 to 10000000");
  }
  if (args.cluster_evaluations != -1 &&
      (args.cluster_evaluations < 0 || args.cluster_evaluations > 10000000)) {
    throw InputError("--cluster-evaluations: found " + std::to_string(args.cluster_evaluations) +
                     ": expected 0 to 10000000");
  }
  if (args.attack_samples != -1 && (args.attack_samples < 0 || args.attack_samples > 10000000)) {
    throw InputError("--attack-samples: found " + std::to_string(args.attack_samples) +
                     ": expected 0 to 10000000");
  }
  if (args.attack_walks < 1 || args.attack_walks > 1000) {
    throw InputError("--attack-walks: found " + std::to_string(args.attack_walks) +
                     ": expected 1 to 1000");
  }
  if (args.no_db && !args.db.empty()) throw InputError("--db and --no-db: expected at most one");
  s.options.samples = args.samples;
  s.options.seed = static_cast<uint64_t>(args.seed);
  s.options.threads = args.threads;
  if (args.starts > 0) s.options.phi3.local_solves = args.starts;
  s.options.edge_starts =
      args.edge_starts >= 0 ? args.edge_starts : std::min(s.options.edge_starts, args.samples);
  s.options.pair_evaluations = args.pair_evaluations;
  s.options.cluster_evaluations = args.cluster_evaluations;
  s.options.stop_when_refuted = args.early_stop;
  s.options.partial_evaluations = !args.full_evaluations;

  // The store is valid for one problem (StoreFingerprint: the config's contents, the
  // separation in force and the phi3 settings).
  s.config_text = config_text != nullptr ? *config_text : ReadFile(args.config);
  s.config_hash = SqliteEvaluationStore::Fingerprint(s.config_text);
  s.fingerprint = StoreFingerprint(s.config_hash, s.config.problem, s.options);
  if (worker) {
    s.store = std::make_unique<MemoryEvaluationStore>();
    return s;
  }
  if (!args.out.empty()) CreateOutputDirectory("--out", args.out);
  for (const std::string& path : args.seeds) {
    const nlohmann::json doc = ReadJsonFile(path);
    std::vector<nlohmann::json> found;
    if (doc.is_object() && doc.contains("results") && doc["results"].is_array()) {
      for (const auto& res : doc["results"]) {
        if (res.is_object() && res.contains("worst_zeta") && res["worst_zeta"].is_object()) {
          found.push_back(res["worst_zeta"]);
        }
      }
    }
    for (const char* key : {"at_r_star", "below_r_star"}) {
      if (doc.is_object() && doc.contains(key) && doc[key].is_object() &&
          doc[key].contains("worst_zeta") && doc[key]["worst_zeta"].is_object()) {
        found.push_back(doc[key]["worst_zeta"]);
      }
    }
    if (doc.is_object() && doc.contains("states")) found.push_back(doc);
    if (found.empty()) {
      throw InputError("--seeds: " + path + ": found no configurations: expected a psi or "
                       "certify JSON (results[].worst_zeta) or a ZETA.json (states)");
    }
    for (const nlohmann::json& z : found) {
      s.seeds.push_back(ParseInitialStates(z, fleet, path).zeta);
    }
  }
  CheckWritable(args.json, "--json");
  if (!args.no_db) {
    const std::string dir = args.out.empty() ? "." : args.out;
    s.db_path = !args.db.empty() ? args.db : dir + "/fleetrhc-psi-" + s.fingerprint + ".sqlite";
    OutputTarget db;
    std::string db_error;
    const bool resolved = ResolveOutput(s.db_path, &db, &db_error);
    if (!resolved || db.kind != OutputKind::kFile) {
      const std::string what = resolved ? s.db_path + ": is a stream or standard output"
                                        : db_error.substr(0, db_error.find(": expected"));
      throw InputError("--db: " + what + ": expected the path of a SQLite file (new or existing) "
                       "in an existing directory");
    }
    s.store = std::make_unique<SqliteEvaluationStore>(
        s.db_path, s.fingerprint,
        args.config + " (config " + s.config_hash + ", " +
            ToString(s.config.problem.safety.separation) + " separation)");
  } else {
    s.store = std::make_unique<MemoryEvaluationStore>();
  }
  return s;
}

// The re-verification of a result's worst case (psi_verification.h).
void Verify(const Search& s, PsiResult* result) {
  VerifyWorstCases(*s.config.fleet, s.config.grid, s.config.problem, DefaultVerifiers(s.options),
                   64, 1e-3, result);
}

void WriteWorstFigure(const Search& s, const PsiResult& result, const std::string& out) {
  if (out.empty() || result.status != PsiStatus::kOk || result.worst.controls.size() == 0) return;
  const Config& c = s.config;
  FleetTrajectory trajectory(*c.fleet, c.grid, RolloutOptions{false, false, -1});
  trajectory.Compute(result.worst.zeta, result.worst.controls);
  const SeparationKind kind = c.problem.safety.separation;
  const int nd = c.grid.sample_steps();
  const SeparationSummary binding = SummarizeSeparation(trajectory, nd, kind);
  TrajectoryFigure figure = MakeTrajectoryFigure(trajectory, nd, binding, kind);
  for (size_t i = 0; i < figure.vehicles.size() && i < c.vehicle_names.size(); ++i) {
    figure.vehicles[i].label = c.vehicle_names[i];
  }
  char title[128], subtitle[256];
  std::snprintf(title, sizeof(title), "Worst case found, r = %g m", result.r);
  std::snprintf(subtitle, sizeof(subtitle),
                "psi = %.4f m (%s); %.4f m at grid points, %.4f m between samples",
                result.psi_distance, ToString(kind).c_str(), result.worst.min_distance_grid,
                result.worst.min_distance_continuous);
  figure.title = title;
  figure.subtitle = subtitle;
  char stem[64];
  std::snprintf(stem, sizeof(stem), "/psi_r%g", result.r);
  std::string error;
  if (!WriteFigure(figure, out + stem + ".svg", out + stem + ".png", &error)) {
    throw OutputError(error);
  }
  // The interactive replay of the worst case.
  const RunTrace trace = RolloutTrace(c, trajectory, c.name + ": " + title);
  const nlohmann::json doc = PsiResultToJson(*c.fleet, c.grid.steps(), result);
  nlohmann::json numbers = nlohmann::json::object();
  for (const char* key : {"r", "psi", "psi_distance", "certified", "verdict",
                          "worst_min_distance_grid", "worst_min_distance_continuous",
                          "phi3_evaluations"}) {
    numbers[key] = doc.value(key, nlohmann::json());
  }
  WriteTextFile(out + stem + ".html", ReplayHtml(trace, numbers.dump()));
  // A close-up of the encounter: the binding pair until a little after it binds.
  if (figure.binding_i < 0 || figure.binding_j < 0) return;
  TrajectoryFigure closeup = figure;
  closeup.vehicles = {figure.vehicles[figure.binding_i], figure.vehicles[figure.binding_j]};
  const size_t keep = static_cast<size_t>(std::min(nd, binding.step + 8)) + 1;
  for (FigureVehicle& v : closeup.vehicles) {
    if (v.path.size() > keep) v.path.resize(keep);
  }
  closeup.binding_i = 0;
  closeup.binding_j = 1;
  closeup.title = std::string(title) + ": the encounter";
  if (!WriteFigure(closeup, out + stem + "_closeup.svg", out + stem + "_closeup.png", &error)) {
    throw OutputError(error);
  }
}

// The --seeds configurations that lie in I(r).
std::vector<Eigen::VectorXd> SeedsFor(const Search& s, double r) {
  InitialStateDomain domain(*s.config.fleet, s.config.problem, r);
  std::vector<Eigen::VectorXd> inside;
  for (const Eigen::VectorXd& zeta : s.seeds) {
    if (domain.Contains(zeta)) inside.push_back(zeta);
  }
  return inside;
}

nlohmann::json RunHeader(const Search& s, const SearchArgs& args) {
  nlohmann::json doc = {{"config", args.config},
                        {"config_hash", s.config_hash},
                        {"separation", ToString(s.config.problem.safety.separation)},
                        {"rho_min", s.config.problem.safety.rho_min},
                        {"method", ToString(s.options.method)},
                        {"samples", s.options.samples},
                        {"seed", s.options.seed},
                        {"starts", s.options.phi3.local_solves},
                        {"pair_evaluations", s.options.PairBudget()},
                        {"edge_starts", s.options.edge_starts},
                        {"method_stages", s.options.method == PsiMethod::kCombined
                                              ? nlohmann::json({"pairs", "clusters", "edges",
                                                                "random", "descent",
                                                                "hooke-jeeves"})
                                              : nlohmann::json(ToString(s.options.method))},
                        {"early_stop", s.options.stop_when_refuted},
                        {"seeds", args.seeds},
                        {"software", std::string("fleetrhc ") + FLEETRHC_VERSION}};
  const DisturbanceBound& b = s.config.problem.safety.disturbance;
  if (b.active()) {
    // The robust certificate (docs/robust.md): what phi3 was solved with.
    const double delta = s.config.grid.sample_time();
    const ProblemSpec planning = PlanningSpec(s.config.problem, delta).problem();
    doc["disturbance"] = {{"position_error", b.position_error},
                          {"gust", b.gust},
                          {"model_error", b.model_error},
                          {"deviation", b.Deviation(delta)},
                          {"rho_min_planned", planning.safety.rho_min},
                          {"terminal_separation_added", planning.safety.r - s.config.problem.safety.r},
                          {"terminal_set_radius_planned", planning.safety.terminal_set.radius},
                          {"initial_separation_removed", 2.0 * b.position_error},
                          {"initial_region_radius", InitialRegionOf(s.config.problem, 1.0).region.radius}};
  }
  return doc;
}

nlohmann::json RunInfo(const Search& s, const PsiSearch& search,
                       const std::vector<PsiResult>& results) {
  nlohmann::json run = {{"threads", search.threads()}, {"db", s.db_path}};
  nlohmann::json reused = nlohmann::json::array();
  double time = 0.0;
  for (const PsiResult& r : results) {
    reused.push_back(r.reused);
    time += r.time_s;
  }
  run["reused_evaluations"] = reused;
  run["time_s"] = time;
  return run;
}

void PrintTable(const std::vector<PsiResult>& results, const Config& config) {
  std::printf("%8s  %10s  %10s  %10s  %9s  %11s  %8s  %8s\n", "r (m)", "psi (m)", "grid (m)",
              "cont. (m)", "certified", "evaluations", "time (s)", "verified");
  for (size_t i = 0; i < results.size(); ++i) {
    const PsiResult& r = results[i];
    const PsiVerification& v = r.verification;
    const std::string ipopt = !v.performed ? "-" : (v.verified ? "yes" : "NO");
    if (r.status != PsiStatus::kOk) {
      std::printf("%8g  %10s  %10s  %10s  %9s  %11d  %8.1f  %8s   %s\n", r.r, "-", "-", "-", "no",
                  r.evaluations, r.time_s, "-", r.message.c_str());
      continue;
    }
    std::printf("%8g  %10.4f  %10.4f  %10.4f  %9s  %11d  %8.1f  %8s  %s\n", r.r, r.psi_distance,
                r.worst.min_distance_grid, r.worst.min_distance_continuous,
                r.certified ? "yes" : "no", r.evaluations, r.time_s, ipopt.c_str(),
                r.refuted ? ("refuted: psi <= " +
                             std::to_string(std::sqrt(std::max(0.0, r.psi_upper_bound))) + " m")
                                .c_str()
                          : "");
  }
  const DisturbanceBound& b = config.problem.safety.disturbance;
  if (b.active()) {
    const double e = b.Deviation(config.grid.sample_time());
    std::printf("separation in force: %s; robust: certified means psi >= rho_min + 2e = %g m "
                "(e = %g m; docs/robust.md)\n",
                ToString(config.problem.safety.separation).c_str(),
                config.problem.safety.rho_min + 2.0 * e, e);
  } else {
    std::printf("separation in force: %s; certified means psi >= rho_min = %g m (Prop. 3.2)\n",
                ToString(config.problem.safety.separation).c_str(), config.problem.safety.rho_min);
  }
}

}  // namespace

Runner RegisterPsi(CLI::App& app) {
  auto args = std::make_shared<SearchArgs>();
  auto rs = std::make_shared<std::vector<double>>();
  AddSearchOptions(app, args.get());
  app.add_option("--r", *rs, "Terminal separations r, m, comma-separated (default: the "
                             "config's safety.r)")
      ->delimiter(',');
  app.add_option("--out", args->out,
                 "Directory for the worst-case figures (psi_rR.svg/png) and the default store");
  return [args, rs]() {
    const bool worker = GetRanks().worker();
    Search s = PrepareSearch(*args, worker);
    std::vector<double> radii = rs->empty() ? std::vector<double>{s.config.problem.safety.r} : *rs;
    for (double r : radii) CheckR(r, s.config, "--r");
    for (double r : radii) CheckDomain(s, r);
    s.options.attack_samples = std::max(0, args->attack_samples);
    s.options.attack_walks = args->attack_walks;
    PsiSearch search(*s.config.fleet, s.config.grid, s.config.problem, s.options);
    if (worker) {
      ServeTasks([&](int) -> PsiSearch& { return search; }, search.threads());
      return 0;
    }
    const std::unique_ptr<Phi3TaskRunner> runner = MakeTaskRunner();
    search.SetTaskRunner(runner.get());
    ProgressReporter progress(!args->quiet);
    std::vector<PsiResult> results;
    nlohmann::json doc = RunHeader(s, *args);
    doc["results"] = nlohmann::json::array();
    for (double r : radii) {
      results.push_back(search.Run(r, s.store.get(),
                                   [&](const PsiProgress& p) { progress.Update(p); },
                                   SeedsFor(s, r)));
      progress.Finish();
      PsiResult& result = results.back();
      if (result.status == PsiStatus::kEmptyDomain) throw InputError(s.config.source + ": " + result.message);
      if (!args->no_verify) {
        if (!args->quiet) {
          std::fprintf(stderr, "psi r = %g m: re-verifying the worst case (lowest candidates "
                       "first, up to 64)...\n", result.r);
        }
        Verify(s, &result);
        if (!args->quiet) {
          std::fprintf(stderr, "psi r = %g m: %s\n", result.r,
                       result.verification.message.c_str());
        }
      }
      doc["results"].push_back(PsiResultToJson(*s.config.fleet, s.config.grid.steps(), result));
      // Written after every r, before the figures: a long multi-r run keeps what it finished.
      doc["run"] = RunInfo(s, search, results);
      if (!args->json.empty()) WriteJsonCheckpoint(args->json, doc);
      WriteWorstFigure(s, result, args->out);
    }
    if (!args->json.empty()) WriteJsonFile(args->json, doc);
    PrintTable(results, s.config);
    bool ok = true;
    for (const PsiResult& r : results) ok = ok && r.status == PsiStatus::kOk;
    return ok ? 0 : 1;
  };
}

Runner RegisterCertify(CLI::App& app) {
  auto args = std::make_shared<SearchArgs>();
  struct Range {
    double r_min = NAN, r_max = NAN, resolution = 0.25;
  };
  auto range = std::make_shared<Range>();
  AddSearchOptions(app, args.get());
  app.add_option("--r-min", range->r_min, "Smallest r tried, m (default rho_min)");
  app.add_option("--r-max", range->r_max, "Largest r tried, m (default 2 x the config's r)");
  app.add_option("--resolution", range->resolution, "Bisection resolution, m (default 0.25)");
  app.add_option("--out", args->out, "Directory for the default store");
  AddFullSearchFlag(app, args.get());
  return [args, range]() {
    const bool worker = GetRanks().worker();
    ApplyFullSearchFlag(args.get());
    Search s = PrepareSearch(*args, worker);
    // A bracket needs each r's verdict, not a refuted r's full psi.
    s.options.stop_when_proven_refuted = true;
    const double rho = s.config.problem.safety.rho_min;
    CertifyOptions options;
    options.r_min = std::isnan(range->r_min) ? rho : range->r_min;
    options.r_max = std::isnan(range->r_max) ? 2.0 * s.config.problem.safety.r : range->r_max;
    options.resolution = range->resolution;
    options.verify = !args->no_verify;
    if (args->attack_samples >= 0) options.attack_samples = args->attack_samples;
    options.attack_walks = args->attack_walks;
    CheckR(options.r_min, s.config, "--r-min");
    CheckR(options.r_max, s.config, "--r-max");
    if (options.r_max < options.r_min) {
      throw InputError("--r-max: found " + std::to_string(options.r_max) +
                       " m: expected >= --r-min = " + std::to_string(options.r_min) + " m");
    }
    if (!(std::isfinite(range->resolution) && range->resolution >= 1e-6)) {
      throw InputError("--resolution: found " + std::to_string(range->resolution) +
                       ": expected a distance >= 1e-6 m");
    }
    CheckDomain(s, options.r_max);
    PsiSearch search(*s.config.fleet, s.config.grid, s.config.problem, s.options);
    if (worker) {
      ServeTasks([&](int) -> PsiSearch& { return search; }, search.threads());
      return 0;
    }
    const std::unique_ptr<Phi3TaskRunner> runner = MakeTaskRunner();
    search.SetTaskRunner(runner.get());
    ProgressReporter progress(!args->quiet);
    // Each r's verdict as it is settled: a long run shows its bracket before it ends.
    auto settled = [&](const PsiResult& r) {
      if (args->quiet) return;
      progress.Finish();
      const bool attacked =
          std::any_of(r.stages.begin(), r.stages.end(),
                      [](const PsiStage& stage) { return stage.name == "attack"; });
      std::fprintf(stderr, "certify: r = %g m%s: %s, psi = %.4f m (%d evaluations, %.0f s)\n",
                   r.r, attacked ? " after the attack" : "", ToString(VerdictOf(r)).c_str(),
                   std::sqrt(std::max(0.0, r.psi)), r.evaluations, r.time_s);
    };
    const CertifyResult c = CertifySeparation(
        search, options, s.store.get(), [&](const PsiProgress& p) { progress.Update(p); },
        [&](double r) { return SeedsFor(s, r); }, {}, settled);
    progress.Finish();
    nlohmann::json header = RunHeader(s, *args);
    header["config_text"] = s.config_text;
    header["r_min"] = options.r_min;
    header["r_max"] = options.r_max;
    header["resolution"] = options.resolution;
    header["verified"] = options.verify;
    nlohmann::json doc = CertificateToJson(*s.config.fleet, s.config.grid.steps(), c, header);
    doc["run"] = RunInfo(s, search, c.evaluated);
    if (!args->json.empty()) WriteJsonFile(args->json, doc);
    for (const PsiResult& r : c.evaluated) {
      std::printf("r = %8.4f m: psi = %s m  %-13s (%d evaluations, %.1f s)%s\n", r.r,
                  r.status == PsiStatus::kOk ? std::to_string(r.psi_distance).c_str() : "-",
                  ToString(VerdictOf(r)).c_str(), r.evaluations, r.time_s,
                  r.refuted ? (" proven: phi3 <= " +
                               std::to_string(std::sqrt(std::max(0.0, r.psi_upper_bound))) +
                               " m at its worst case")
                                  .c_str()
                            : "");
    }
    std::printf("%s\n", c.message.c_str());
    for (const std::string& v : c.monotonicity_violations) {
      std::printf("warning: not monotone: %s\n", v.c_str());
    }
    return c.found ? 0 : 3;
  };
}

}  // namespace fleetrhc::cli

namespace fleetrhc::cli {

Runner RegisterSweep(CLI::App& app) {
  auto args = std::make_shared<SearchArgs>();
  AddSearchOptions(app, args.get());
  app.get_option("config")->description("Sweep file (YAML): base config, axes, certify range");
  app.add_option("--out", args->out,
                 "Directory for the table (sweep.csv), the plot (sweep.png/.svg) and the stores");
  AddFullSearchFlag(app, args.get());
  return [args]() {
    const bool worker = GetRanks().worker();
    ApplyFullSearchFlag(args.get());
    if (!args->db.empty()) {
      throw InputError("--db: found '" + args->db + "': a sweep keeps one store per condition "
                       "in --out; expected no --db");
    }
    if (!args->seeds.empty()) {
      throw InputError("--seeds: a sweep's conditions are different problems: expected none");
    }
    const SweepSpec spec = LoadSweep(args->config);
    const std::vector<SweepCondition> conditions = ExpandSweep(spec);
    // One search (and store) per condition, built on first use on every rank alike.
    std::vector<std::unique_ptr<Search>> searches(conditions.size());
    std::vector<std::unique_ptr<PsiSearch>> engines(conditions.size());
    auto search = [&](int k) -> PsiSearch& {
      if (!engines[k]) {
        searches[k] = std::make_unique<Search>(PrepareSearch(*args, worker, &conditions[k].config_text));
        searches[k]->options.stop_when_proven_refuted = true;  // as certify
        CheckDomain(*searches[k], spec.r_max);
        const Search& s = *searches[k];
        engines[k] = std::make_unique<PsiSearch>(*s.config.fleet, s.config.grid, s.config.problem,
                                                 s.options);
      }
      return *engines[k];
    };
    if (worker) {
      ServeTasks(search, args->threads > 0 ? args->threads
                                           : static_cast<int>(std::thread::hardware_concurrency()));
      return 0;
    }
    const std::string out = args->out.empty() ? "." : args->out;
    CreateOutputDirectory("--out", out);
    CheckWritable(args->json, "--json");
    for (const char* name : {"/sweep.csv", "/sweep.svg", "/sweep.png"}) {
      CheckWritable(out + name, "--out");
    }
    const std::unique_ptr<Phi3TaskRunner> runner = MakeTaskRunner();
    nlohmann::json doc = {{"sweep", args->config},
                          {"config", spec.config_path},
                          {"samples", args->samples},
                          {"seed", args->seed},
                          {"r_min", spec.r_min},
                          {"r_max", spec.r_max},
                          {"resolution", spec.resolution},
                          {"edge_starts", args->edge_starts},
                          {"early_stop", args->early_stop},
                          {"software", std::string("fleetrhc ") + FLEETRHC_VERSION}};
    doc["axes"] = nlohmann::json::array();
    for (const SweepAxis& a : spec.axes) doc["axes"].push_back({{"key", a.key}, {"values", a.values}});
    doc["conditions"] = nlohmann::json::array();
    std::string header;
    for (const SweepAxis& a : spec.axes) header += a.key + ",";
    CsvTable csv(out + "/sweep.csv", header + "found,r_star_m,r_below_m,psi_at_r_star_m,evaluations,time_s\n");
    ProgressReporter progress(!args->quiet);
    // Row k of sweep.csv from condition k's JSON entry.
    auto write_row = [&csv](long k, const std::vector<double>& values, const nlohmann::json& entry) {
      auto number = [&entry](const char* key) {
        return entry.contains(key) ? std::to_string(entry[key].get<double>()) : std::string();
      };
      std::ostringstream row;
      for (double v : values) row << v << ",";
      row << (entry["found"].get<bool>() ? "yes" : "no") << "," << number("r_star") << ","
          << number("r_below") << "," << number("psi_distance_at_r_star") << ","
          << entry["phi3_evaluations"].get<long>() << "," << entry["time_s"].get<double>()
          << "\n";
      csv.Add(k, row.str());
    };
    std::map<std::string, size_t> first_with;  // config text -> the condition certifying it
    for (size_t k = 0; k < conditions.size(); ++k) {
      const auto [same, fresh] = first_with.emplace(conditions[k].config_text, k);
      if (!fresh) {  // the same problem (e.g. a calm in every direction): the same answer
        nlohmann::json entry = doc["conditions"][same->second];
        entry["label"] = conditions[k].label;
        entry["values"] = conditions[k].values;
        entry["same_as"] = conditions[same->second].label;
        entry["phi3_evaluations"] = 0;
        entry["time_s"] = 0.0;
        doc["conditions"].push_back(entry);
        write_row(static_cast<long>(k), conditions[k].values, entry);
        if (!args->json.empty()) WriteJsonCheckpoint(args->json, doc);
        std::printf("%-40s  same as %s\n", conditions[k].label.c_str(),
                    conditions[same->second].label.c_str());
        continue;
      }
      PsiSearch& engine = search(static_cast<int>(k));
      engine.SetTaskRunner(runner.get(), static_cast<int>(k));
      Search& s = *searches[k];
      if (!args->quiet) std::fprintf(stderr, "sweep %zu/%zu: %s\n", k + 1, conditions.size(),
                                     conditions[k].label.c_str());
      CertifyOptions options;
      options.r_min = spec.r_min;
      options.r_max = spec.r_max;
      options.resolution = spec.resolution;
      options.verify = !args->no_verify;
      if (args->attack_samples >= 0) options.attack_samples = args->attack_samples;
      options.attack_walks = args->attack_walks;
      CertifyResult c = CertifySeparation(
          engine, options, s.store.get(), [&](const PsiProgress& p) { progress.Update(p); },
          [&](double r) { return SeedsFor(s, r); });
      progress.Finish();
      long evaluations = 0;
      double time = 0.0;
      for (const PsiResult& r : c.evaluated) {
        evaluations += r.evaluations;
        time += r.time_s;
      }
      nlohmann::json entry = {{"label", conditions[k].label},
                              {"values", conditions[k].values},
                              {"found", c.found},
                              {"message", c.message},
                              {"phi3_evaluations", evaluations},
                              {"time_s", time}};
      if (c.found) {
        entry["r_star"] = c.r_star;
        entry["psi_distance_at_r_star"] = c.at_r_star.psi_distance;
        entry["verification"] = VerificationToJson(c.at_r_star.verification);
        if (c.r_below > 0.0) entry["r_below"] = c.r_below;
      }
      doc["conditions"].push_back(entry);
      write_row(static_cast<long>(k), conditions[k].values, entry);
      if (!args->json.empty()) WriteJsonCheckpoint(args->json, doc);  // after every condition
      std::printf("%-40s  %s\n", conditions[k].label.c_str(),
                  c.found ? ("r* = " + std::to_string(c.r_star) + " m").c_str()
                          : "not certified in range");
      std::fflush(stdout);
    }
    csv.Write();
    if (!args->json.empty()) WriteJsonFile(args->json, doc);
    // The plot: r* against the first axis, one line per value of the others.
    LinePlot plot;
    plot.title = "Certified separation r*";
    plot.x_label = spec.axes[0].key;
    plot.y_label = "r* [m]";
    std::map<std::string, size_t> series;
    for (size_t k = 0; k < conditions.size(); ++k) {
      std::string label;
      for (size_t a = 1; a < spec.axes.size(); ++a) {
        std::ostringstream v;
        v << spec.axes[a].key << " = " << conditions[k].values[a];
        label += (a > 1 ? ", " : "") + v.str();
      }
      if (label.empty()) label = "r*";
      auto [it, inserted] = series.emplace(label, plot.series.size());
      if (inserted) plot.series.push_back({label, {}, {}, {}});
      LineSeries& line = plot.series[it->second];
      const nlohmann::json& e = doc["conditions"][k];
      line.x.push_back(conditions[k].values[0]);
      const bool found = e["found"].get<bool>();
      line.y.push_back(found ? e["r_star"].get<double>() : spec.r_max);
      line.lower_bound.push_back(!found);
    }
    std::string error;
    if (!WriteLinePlot(plot, out + "/sweep.svg", out + "/sweep.png", &error)) {
      throw OutputError(error);
    }
    std::printf("table: %s/sweep.csv; plot: %s/sweep.png (.svg)\n", out.c_str(), out.c_str());
    return 0;
  };
}

}  // namespace fleetrhc::cli
