// Runs the fleetrhc binary as a user would: exit codes, messages, and the rollout report
// checked against the library.
#include <signal.h>
#include <sys/wait.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fleetrhc/common/hash.h"
#include "fleetrhc/io/config.h"
#include "fleetrhc/io/json_io.h"
#include "fleetrhc/io/scenario.h"
#include "io/bad_configs.h"

namespace fleetrhc {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code = -1;
  std::string out, err;
};

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("fleetrhc_cli_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // `shell` goes before the command in the same shell (e.g. a ulimit).
  CliRun Cli(const std::string& args, const std::string& shell = "") {
    const fs::path out = dir_ / "stdout", err = dir_ / "stderr";
    const std::string cmd = shell + std::string(FLEETRHC_CLI) + " " + args + " >" + out.string() +
                            " 2>" + err.string() + " </dev/null";
    const int status = std::system(cmd.c_str());
    CliRun r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.out = Slurp(out);
    r.err = Slurp(err);
    return r;
  }
  std::string Write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  static std::string Example(const std::string& name) {
    return std::string(FLEETRHC_SOURCE_DIR) + "/examples/" + name;
  }
  std::string PaperRolloutArgs() {
    return "rollout " + Example("paper_drones.yaml") + " --zeta " + Example("paper_zeta.json") +
           " --controls " + Example("paper_controls.json");
  }

  fs::path dir_;
};

TEST_F(CliTest, HelpListsSubcommandsAndExitsZero) {
  const CliRun r = Cli("--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("rollout"), std::string::npos);
  EXPECT_NE(r.out.find("validate"), std::string::npos);
  for (const char* sub : {"rollout", "validate", "models"}) {
    const CliRun s = Cli(std::string(sub) + " --help");
    EXPECT_EQ(s.code, 0) << sub;
    EXPECT_NE(s.out.find("Usage"), std::string::npos) << sub;
  }
}

TEST_F(CliTest, ArgumentErrorsExitTwo) {
  EXPECT_EQ(Cli("").code, 2);
  EXPECT_EQ(Cli("no-such-command").code, 2);
  const CliRun missing = Cli("rollout " + Example("paper_drones.yaml"));
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("--zeta"), std::string::npos) << missing.err;
  const CliRun sep = Cli(PaperRolloutArgs() + " --separation sometimes");
  EXPECT_EQ(sep.code, 2);
  EXPECT_NE(sep.err.find("--separation: found 'sometimes'"), std::string::npos) << sep.err;
  const CliRun r = Cli(PaperRolloutArgs() + " --r 2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--r: found 2 m: expected r >= rho_min = 4 m"),
            std::string::npos)
      << r.err;
}

TEST_F(CliTest, EveryBadConfigExitsTwoWithOneClearMessage) {
  for (const testing::BadCase& c : testing::BadConfigCases()) {
    const std::string path = Write("bad.yaml", c.text);
    const CliRun r = Cli("validate " + path);
    EXPECT_EQ(r.code, 2) << c.label << "\n" << r.err;
    EXPECT_EQ(r.err.rfind("fleetrhc: error: " + path, 0), 0u) << c.label << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.label << ": " << r.err;
    for (const std::string& s : c.expected) {
      EXPECT_NE(r.err.find(s), std::string::npos) << c.label << ": '" << s << "' not in "
                                                  << r.err;
    }
  }
  const CliRun missing = Cli("validate " + (dir_ / "nope.yaml").string());
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("nope.yaml"), std::string::npos);
}

// `validate` reads every shipped example, whatever its kind (config, scenario or sweep),
// and a broken scenario is reported by the scenario loader, not as an unknown config key.
TEST_F(CliTest, Phi3OutWritesTheReplayOfItsSolution) {
  const std::string json = (dir_ / "phi3.json").string(), out = (dir_ / "replay").string();
  const CliRun r = Cli("phi3 " + Example("paper_drones.yaml") + " --zeta " +
                       Example("paper_zeta.json") + " --json " + json + " --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = ReadJsonFile(json);
  const std::string page = Slurp(fs::path(out) / "phi3.html");
  // The page shows the document's numbers as they are, and draws the four drones.
  EXPECT_NE(page.find("\"phi3\":" + doc["phi3"].dump()), std::string::npos);
  EXPECT_NE(page.find("\"status\":" + doc["status"].dump()), std::string::npos);
  EXPECT_NE(page.find("\"names\":[\"drone_0\",\"drone_1\",\"drone_2\",\"drone_3\"]"),
            std::string::npos);
  EXPECT_EQ(Cli("phi3 " + Example("paper_drones.yaml") + " --zeta " + Example("paper_zeta.json") +
                " --out " + json).code,
            2);  // --out must be a directory
}

TEST_F(CliTest, MistypedCommandsAndOptionsSuggestTheNearestValidOne) {
  CliRun r = Cli("psy " + Example("paper_drones.yaml"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("did you mean 'psi'?"), std::string::npos) << r.err;
  r = Cli("certfy " + Example("paper_drones.yaml"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("did you mean 'certify'?"), std::string::npos) << r.err;
  r = Cli("psi " + Example("paper_drones.yaml") + " --r 23 --sample 10");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("did you mean '--samples'?"), std::string::npos) << r.err;
  r = Cli("simulate " + Example("paper_join.yaml") + " --no-figure");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("did you mean '--no-figures'?"), std::string::npos) << r.err;
  // Nothing near: no guess.
  r = Cli("xyzzy");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err.find("did you mean"), std::string::npos) << r.err;
}

TEST_F(CliTest, ValidateReadsEveryShippedExampleByItsKind) {
  int scenarios = 0, sweeps = 0;
  for (const auto& entry : fs::directory_iterator(std::string(FLEETRHC_SOURCE_DIR) + "/examples")) {
    if (entry.path().extension() != ".yaml") continue;
    const CliRun r = Cli("validate " + entry.path().string());
    EXPECT_EQ(r.code, 0) << entry.path() << "\n" << r.err;
    EXPECT_NE(r.out.find("\nok\n"), std::string::npos) << r.out;
    scenarios += r.out.find("\nscenario: ") != std::string::npos ? 1 : 0;
    sweeps += r.out.rfind("sweep: ", 0) == 0 ? 1 : 0;
  }
  EXPECT_GE(scenarios, 4);
  EXPECT_GE(sweeps, 1);
  std::ifstream in(Example("paper_join.yaml"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text.replace(text.find("duration:"), 9, "duraton:");
  const CliRun bad = Cli("validate " + Write("bad_scenario.yaml", text));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("simulation"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("duraton"), std::string::npos) << bad.err;
}

TEST_F(CliTest, BadJsonInputsExitTwo) {
  const std::string zeta = Write("z.json", R"({"states": [[0, 0, 13, 0]]})");
  CliRun r = Cli("rollout " + Example("paper_drones.yaml") + " --zeta " + zeta + " --controls " +
              Example("paper_controls.json"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(zeta + ": states: found 1 entries"), std::string::npos) << r.err;
  const std::string broken = Write("u.json", "{\"controls\": [");
  r = Cli("rollout " + Example("paper_drones.yaml") + " --zeta " + Example("paper_zeta.json") +
          " --controls " + broken);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(broken + ": malformed JSON"), std::string::npos) << r.err;
  const std::string huge = Write("huge.json", R"({"states": [[1e400, 0, 13, 0], [0, 30, 13, 0],
      [30, 0, 13, 0], [0, -30, 13, 0]]})");
  r = Cli("rollout " + Example("paper_drones.yaml") + " --zeta " + huge + " --controls " +
          Example("paper_controls.json"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find(huge + ": invalid JSON value"), std::string::npos) << r.err;
  const std::string duplicate = Write("dup.json", R"({"r": 23, "r": 30, "states": []})");
  r = Cli("rollout " + Example("paper_drones.yaml") + " --zeta " + duplicate + " --controls " +
          Example("paper_controls.json"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find(duplicate + ": duplicate key 'r'"), std::string::npos) << r.err;
  r = Cli(PaperRolloutArgs() + " --r nan");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--r: found nan"), std::string::npos) << r.err;
  r = Cli(PaperRolloutArgs() + " --json " + dir_.string());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("is a directory"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << "checked before computing: " << r.out;
}

TEST_F(CliTest, RolloutReportMatchesTheLibrary) {
  const std::string out = (dir_ / "report.json").string();
  const CliRun r = Cli(PaperRolloutArgs() + " --json " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json report = ReadJsonFile(out);
  for (const char* key : {"positions", "min_distance", "binding_pair", "binding_step",
                          "terminal_distances", "violations", "min_distance_grid",
                          "min_distance_continuous"}) {
    EXPECT_TRUE(report.contains(key)) << key;
  }
  // Recompute independently with the library.
  const Config config = LoadConfig(Example("paper_drones.yaml"));
  const InitialStates zeta =
      ParseInitialStates(ReadJsonFile(Example("paper_zeta.json")), *config.fleet, "z");
  const Eigen::VectorXd u = ParseControls(ReadJsonFile(Example("paper_controls.json")),
                                          *config.fleet, config.grid.steps(), "u");
  FleetTrajectory t(*config.fleet, config.grid);
  t.Compute(zeta.zeta, u);
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k <= 35; ++k) {
      for (int a = 0; a < 2; ++a) {
        EXPECT_DOUBLE_EQ(report["positions"][i][k][a].get<double>(), t.Position(i, k, a));
      }
    }
  }
  const SeparationSummary s = SummarizeSeparation(t, 35, SeparationKind::kGrid);
  EXPECT_DOUBLE_EQ(report["min_distance"].get<double>(), std::sqrt(s.distance_squared));
  EXPECT_EQ(report["binding_pair"][0].get<int>(), s.vehicle_i);
  EXPECT_EQ(report["binding_pair"][1].get<int>(), s.vehicle_j);
  EXPECT_EQ(report["binding_step"].get<int>(), s.step);
  EXPECT_TRUE(report["violations"].empty()) << report["violations"].dump();
  EXPECT_NE(r.out.find("violations: none"), std::string::npos) << r.out;
}

TEST_F(CliTest, ContinuousSeparationExposesTheGridsOverstatement) {
  // The demo manoeuvre keeps >= rho_min = 4 m at grid points but not between them.
  const std::string out = (dir_ / "report.json").string();
  const CliRun r = Cli(PaperRolloutArgs() + " --separation continuous --fail-on-violation --json " +
                    out);
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  const nlohmann::json report = ReadJsonFile(out);
  EXPECT_LT(report["min_distance"].get<double>(), 4.0);
  EXPECT_GE(report["min_distance_grid"].get<double>(), 4.0);
  ASSERT_FALSE(report["violations"].empty());
  EXPECT_EQ(report["violations"][0]["kind"], "min_separation");
}

TEST_F(CliTest, Phi3WritesTheContractAndItsControlsPassTheChecker) {
  const std::string out = (dir_ / "phi3.json").string();
  const CliRun r = Cli("phi3 " + Example("paper_drones.yaml") + " --zeta " +
                       Example("paper_zeta.json") + " --json " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = ReadJsonFile(out);
  for (const char* key : {"phi3", "min_distance", "min_distance_grid", "min_distance_continuous",
                          "status", "controls", "time_s", "starts", "iterations", "verified"}) {
    EXPECT_TRUE(doc.contains(key)) << key;
  }
  EXPECT_EQ(doc["status"], "optimal");
  EXPECT_NEAR(doc["min_distance"].get<double>(), std::sqrt(doc["phi3"].get<double>()), 1e-12);
  // The result's controls go straight back into the checker.
  const std::string check = (dir_ / "check.json").string();
  const CliRun c = Cli("rollout " + Example("paper_drones.yaml") + " --zeta " +
                       Example("paper_zeta.json") + " --controls " + out + " --json " + check);
  ASSERT_EQ(c.code, 0) << c.err;
  const nlohmann::json report = ReadJsonFile(check);
  EXPECT_TRUE(report["violations"].empty()) << report["violations"].dump();
  EXPECT_NEAR(report["min_distance"].get<double>(), doc["min_distance"].get<double>(), 1e-9);
}

TEST_F(CliTest, Phi3BadArgumentsExitTwo) {
  const std::string base =
      "phi3 " + Example("paper_drones.yaml") + " --zeta " + Example("paper_zeta.json");
  CliRun r = Cli(base + " --backend lssol");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--backend: found 'lssol': expected 'polak-he' or 'ipopt'"),
            std::string::npos)
      << r.err;
  r = Cli(base + " --starts 0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--starts: found 0"), std::string::npos) << r.err;
  r = Cli("phi3 " + Example("paper_drones.yaml"));
  EXPECT_EQ(r.code, 2);
  const std::string fast = Write("fast.json", R"({"states": [[0, 11.5, 16.05, 0], [0, -11.5, 16, 0],
      [-60, 10, 14, 0], [60, -10, 14, 3]]})");
  r = Cli("phi3 " + Example("paper_drones.yaml") + " --zeta " + fast);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(fast + ": vehicle 0 speed = 16.05: expected [13, 16]"), std::string::npos)
      << r.err;
}

// A small psi problem for the CLI: three of the paper's drones over Delta = 7 s.
std::string SmallPsiConfig() {
  return R"(name: small psi
fleet:
  - model: unicycle
    count: 3
    v_min: 13.0
    v_max: 16.0
    accel_max: 0.5
    yaw_rate_max_deg_s: 30
grid:
  horizon: 7.0
  steps: 35
  sample_time: 7.0
safety:
  rho_min: 4.0
  r: 23.0
  separation: grid
  terminal_set:
    center: [0.0, 0.0]
    radius: 150.0
)";
}

// The results of a psi document without what describes the run (wall times, threads, how
// much came from the store): what must be identical between runs.
nlohmann::json Results(nlohmann::json doc) {
  doc.erase("run");
  for (auto& r : doc["results"]) {
    r.erase("time_s");
    for (auto& stage : r["stages"]) stage.erase("time_s");
  }
  return doc["results"];
}

TEST_F(CliTest, PsiWritesTheContractTableAndFigures) {
  const std::string config = Write("small.yaml", SmallPsiConfig());
  const std::string out = (dir_ / "psi.json").string();
  const CliRun r = Cli("psi " + config + " --r 23,25 --samples 24 --threads 2 --no-verify --out " +
                       (dir_ / "figs").string() + " --json " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = ReadJsonFile(out);
  ASSERT_EQ(doc["results"].size(), 2u);
  for (const auto& res : doc["results"]) {
    for (const char* key : {"r", "psi", "psi_distance", "certified", "worst_zeta",
                            "worst_controls", "phi3_evaluations", "time_s",
                            "worst_min_distance_grid", "worst_min_distance_continuous"}) {
      EXPECT_TRUE(res.contains(key)) << key;
    }
    EXPECT_EQ(res["phi3_evaluations"], 24);
    const double psi = res["psi"].get<double>();
    EXPECT_NEAR(res["psi_distance"].get<double>(), std::sqrt(psi), 1e-12);
    EXPECT_EQ(res["certified"].get<bool>(), psi >= 16.0);
    // The worst case goes back through the checker: its controls are feasible and keep
    // exactly psi at grid points.
    const std::string zeta = Write("zeta.json", res["worst_zeta"].dump());
    const std::string controls =
        Write("u.json", nlohmann::json{{"controls", res["worst_controls"]}}.dump());
    const std::string check = (dir_ / "check.json").string();
    const CliRun c = Cli("rollout " + config + " --zeta " + zeta + " --controls " + controls +
                         " --json " + check);
    ASSERT_EQ(c.code, 0) << c.err;
    const nlohmann::json report = ReadJsonFile(check);
    EXPECT_NEAR(report["min_distance"].get<double>(), res["psi_distance"].get<double>(), 1e-9);
    for (const auto& v : report["violations"]) EXPECT_EQ(v["kind"], "min_separation") << v.dump();
    const char* stem = res["r"].get<double>() == 23.0 ? "psi_r23" : "psi_r25";
    EXPECT_GT(fs::file_size(dir_ / "figs" / (std::string(stem) + ".png")), 1000u);
    EXPECT_GT(fs::file_size(dir_ / "figs" / (std::string(stem) + ".svg")), 1000u);
    EXPECT_GT(fs::file_size(dir_ / "figs" / (std::string(stem) + "_closeup.png")), 1000u);
  }
  EXPECT_NE(r.out.find("certified"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("evaluations"), std::string::npos) << r.out;
}

// Verification on (the default): the worst case is re-solved by Polak-He from random starts
// (independent of the structured ones) and by IPOPT; the result says what they found.
TEST_F(CliTest, PsiReverifiesItsWorstCase) {
  const std::string config = Write("small.yaml", SmallPsiConfig());
  const std::string out = (dir_ / "psi.json").string();
  const CliRun r = Cli("psi " + config + " --r 23 --samples 16 --quiet --no-db --json " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json res = ReadJsonFile(out)["results"][0];
  const nlohmann::json& v = res["verification"];
  ASSERT_TRUE(v["performed"].get<bool>()) << v.dump();
  EXPECT_GE(v["checked"].get<int>(), 1);
  ASSERT_EQ(v["verifiers"].size(), 2u);
  EXPECT_NE(v["verifiers"][0].get<std::string>().find("random"), std::string::npos);
  EXPECT_NE(v["verifiers"][1].get<std::string>().find("ipopt"), std::string::npos);
  if (v["verified"].get<bool>()) {
    EXPECT_LE(v["verifier_phi3"].get<double>(), res["psi"].get<double>() * (1.0 + 1e-3) + 1e-9);
    EXPECT_GE(v["verifier_phi3"].get<double>(), res["psi"].get<double>() * (1.0 - 1e-6) - 1e-9)
        << "the verifiers' best cannot be below a verified feasible value";
  }
  EXPECT_NE(r.out.find("verified"), std::string::npos) << r.out;
}

// "-" is standard output: the JSON alone on it (the human summary goes to standard error), and
// each checkpoint of a multi-r run is not repeated there, so the stream parses as one document.
TEST_F(CliTest, DashWritesTheJsonAloneOnStandardOutput) {
  const CliRun phi3 = Cli("phi3 " + Example("paper_drones.yaml") + " --zeta " +
                          Example("paper_zeta.json") + " --json -",
                          "cd " + dir_.string() + " && ");  // a file named - would land here
  ASSERT_EQ(phi3.code, 0) << phi3.err;
  const nlohmann::json doc = nlohmann::json::parse(phi3.out);  // throws on anything extra
  EXPECT_TRUE(doc.contains("phi3")) << phi3.out;
  EXPECT_NE(phi3.err.find("min distance"), std::string::npos) << phi3.err;
  EXPECT_FALSE(fs::exists(dir_ / "-"));
  const std::string config = Write("small.yaml", SmallPsiConfig());
  const CliRun psi = Cli("psi " + config + " --r 23,25 --samples 8 --no-verify --no-db --quiet --out " +
                         dir_.string() + " --json -");
  ASSERT_EQ(psi.code, 0) << psi.err;
  EXPECT_EQ(nlohmann::json::parse(psi.out)["results"].size(), 2u) << psi.out;
  const CliRun aliased = Cli("phi3 " + Example("paper_drones.yaml") + " --zeta " +
                            Example("paper_zeta.json") + " --json /dev/stdout");
  ASSERT_EQ(aliased.code, 0) << aliased.err;
  EXPECT_EQ(nlohmann::json::parse(aliased.out)["phi3"], doc["phi3"]);  // /dev/stdout is "-" too
  const CliRun yaml = Cli("scenario --out -");
  ASSERT_EQ(yaml.code, 0) << yaml.err;
  EXPECT_EQ(yaml.out.rfind("# Generated by `fleetrhc scenario`", 0), 0u) << yaml.out;
  EXPECT_NO_THROW(ParseScenario(yaml.out, "stdout"));
}

// An output path that must not be written is exit 2 before any work, naming the option and
// the path; a write that fails (a file-size limit standing in for a full disk) is exit 1 with
// the system's reason, and the earlier result stays as it was.
TEST_F(CliTest, OutputPathsAreCheckedFirstAndAFailedWriteKeepsTheEarlierFile) {
  const std::string phi3 = "phi3 " + Example("paper_drones.yaml") + " --zeta " + Example("paper_zeta.json");
  fs::create_directories(dir_ / "adir");
  const CliRun to_dir = Cli(phi3 + " --json " + (dir_ / "adir").string());
  EXPECT_EQ(to_dir.code, 2);
  EXPECT_NE(to_dir.err.find("--json: " + (dir_ / "adir").string() + ": is a directory"),
            std::string::npos) << to_dir.err;
  EXPECT_EQ(to_dir.out.find("phi3(r"), std::string::npos) << "computed before checking: " << to_dir.out;
  const CliRun no_parent = Cli(phi3 + " --json " + (dir_ / "missing" / "x.json").string());
  EXPECT_EQ(no_parent.code, 2);
  EXPECT_NE(no_parent.err.find("does not exist"), std::string::npos) << no_parent.err;
  const std::string config = Write("small.yaml", SmallPsiConfig());
  const CliRun db = Cli("psi " + config + " --r 23 --samples 4 --db " + (dir_ / "adir").string());
  EXPECT_EQ(db.code, 2);
  EXPECT_NE(db.err.find("--db: "), std::string::npos) << db.err;
  const CliRun db_dash = Cli("psi " + config + " --r 23 --samples 4 --db -");
  EXPECT_EQ(db_dash.code, 2);
  EXPECT_NE(db_dash.err.find("--db: "), std::string::npos) << db_dash.err;

  const std::string good = Write("good.json", "{\"earlier\": true}\n");
  // ulimit -f counts 512-byte blocks: the JSON (several kB) cannot be written whole.
  const CliRun full = Cli(phi3 + " --json " + good, "ulimit -f 2; ");
  EXPECT_EQ(full.code, 1) << full.err;
  EXPECT_NE(full.err.find(good + ": cannot write: File too large"), std::string::npos) << full.err;
  EXPECT_EQ(Slurp(good), "{\"earlier\": true}\n");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++entries;
  EXPECT_EQ(entries, 5) << "stdout, stderr, adir, small.yaml and good.json; no staging file";
}

// The rules across fields are the library's (CheckProblemSpec) and hold for the problem as
// it will be solved: a flag that breaks one is exit 2 naming the flag, before any work.
TEST_F(CliTest, EveryCrossFieldRuleIsEnforcedAfterTheOverrides) {
  const std::string robust = Example("paper_drones_robust.yaml");
  const std::string nominal = Example("paper_drones.yaml");
  const std::string zeta = " --zeta " + Example("paper_zeta.json");
  const std::string controls = " --controls " + Example("paper_controls.json");
  const std::string grid_rule = "--separation: found 'grid' with a disturbance bound: expected continuous";
  const std::string r_rule = ": found 3 m: expected r >= rho_min = 4 m";
  const std::string low_r = Write("low_r.json", R"({"r": 3, "states": [[0, 0, 14, 0], [30, 0, 14, 3.14], [0, 30, 14, 0], [30, 30, 14, 0]]})");
  const struct {
    std::string args, says;
  } cases[] = {
      {"psi " + robust + " --separation grid --r 32 --samples 8", grid_rule},
      {"certify " + robust + " --separation grid", grid_rule},
      {"phi3 " + robust + " --separation grid" + zeta, grid_rule},
      {"rollout " + robust + " --separation grid" + zeta + controls, grid_rule},
      {"psi " + nominal + " --r 3 --samples 8", "--r" + r_rule},
      {"certify " + nominal + " --r-min 3 --r-max 30", "--r-min" + r_rule},
      {"phi3 " + nominal + " --r 3" + zeta, "--r" + r_rule},
      {"rollout " + nominal + " --r 3" + zeta + controls, "--r" + r_rule},
      {"phi3 " + nominal + " --zeta " + low_r, low_r + ": r" + r_rule},
  };
  for (const auto& c : cases) {
    const bool search = c.args.rfind("psi", 0) == 0 || c.args.rfind("certify", 0) == 0;
    const CliRun run = Cli(c.args + (search ? " --out " + (dir_ / "out").string() : ""));
    EXPECT_EQ(run.code, 2) << c.args << "\n" << run.err;
    EXPECT_NE(run.err.find("fleetrhc: error: " + c.says), std::string::npos) << c.args << "\n" << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  }
  // A certificate says which separation it certifies; the challenge holds it to the same rules.
  const std::string text = Slurp(robust);
  const nlohmann::json cert = {{"found", true},
                               {"r_star", 32.0},
                               {"config_text", text},
                               {"config_hash", HashHex(text)},
                               {"separation", "grid"}};
  const std::string cert_path = Write("cert.json", cert.dump());
  const CliRun challenge = Cli("challenge " + cert_path + zeta);
  EXPECT_EQ(challenge.code, 2) << challenge.err;
  EXPECT_NE(challenge.err.find(cert_path + ": separation: found 'grid' with a disturbance bound"),
            std::string::npos) << challenge.err;
}

TEST_F(CliTest, PsiIsIdenticalWithOneAndTwoThreadsAndAfterAKill) {
  const std::string config = Write("small.yaml", SmallPsiConfig());
  const std::string args = "psi " + config + " --r 23 --samples 80 --no-verify --quiet";
  const std::string a = (dir_ / "a.json").string(), b = (dir_ / "b.json").string();
  ASSERT_EQ(Cli(args + " --threads 1 --no-db --json " + a).code, 0);
  ASSERT_EQ(Cli(args + " --threads 2 --no-db --json " + b).code, 0);
  EXPECT_EQ(Results(ReadJsonFile(a)), Results(ReadJsonFile(b)));

  // Kill a run part way (SIGKILL: no chance to clean up), then restart it.
  const std::string db = (dir_ / "store.sqlite").string(), c = (dir_ / "c.json").string();
  const std::string full = args + " --threads 2 --db " + db + " --json " + c;
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // `exec`: the shell becomes fleetrhc, so the SIGKILL below reaches it.
    const std::string command = "exec " + std::string(FLEETRHC_CLI) + " " + full + " >/dev/null 2>&1";
    ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Until the store holds some finished evaluations (its WAL grows), then kill.
  for (int wait = 0; wait < 2400; ++wait) {  // up to 60 s on a loaded machine
    ::usleep(25000);
    std::error_code ec;
    if (fs::exists(db + "-wal") && fs::file_size(db + "-wal", ec) > 40000) break;
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it was killed";
  ASSERT_FALSE(fs::exists(c)) << "the run finished before it was killed: the test proves nothing";
  const CliRun resumed = Cli(full);
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  const nlohmann::json doc = ReadJsonFile(c);
  EXPECT_EQ(Results(doc), Results(ReadJsonFile(a)));
  EXPECT_GT(doc["run"]["reused_evaluations"][0].get<int>(), 0) << "nothing was reused";
  EXPECT_LT(doc["run"]["reused_evaluations"][0].get<int>(), 80);
}

TEST_F(CliTest, PsiBadInputExitsTwoAndKeepsTheStore) {
  const std::string config = Write("small.yaml", SmallPsiConfig());
  const std::string base = "psi " + config + " --no-verify --quiet";
  auto expect = [&](const std::string& args, const std::string& message) {
    const CliRun r = Cli(base + " " + args);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  };
  expect("--r 0 --no-db", "--r: found 0");
  expect("--r -3 --no-db", "--r: found -3");
  expect("--r 3 --no-db", "expected r >= rho_min = 4 m");
  expect("--r 23 --samples 0 --no-db", "--samples: found 0");
  expect("--r 23 --samples -5 --no-db", "--samples: found -5");
  expect("--r 23 --threads -1 --no-db", "--threads: found -1");
  expect("--r 23 --method random --no-db", "--method: found 'random'");
  expect("--r 600 --no-db", "I(r) is empty for r = 600 m");
  expect("--r 400 --no-db", "I(r) is nearly empty for r = 400 m");
  expect("--r 23 --samples 10 --edge-starts 11 --no-db", "--edge-starts: found 11");
  const std::string empty = Write("empty.json", "{\"results\": []}");
  expect("--r 23 --no-db --seeds " + empty, "--seeds: " + empty + ": found no configurations");
  // A file that is not a database is refused and left as it was.
  const std::string junk = Write("junk.sqlite", "this is not a database\n");
  expect("--r 23 --db " + junk, junk);
  EXPECT_EQ(Slurp(junk), "this is not a database\n");
  // A store made for another problem (here: continuous separation) is refused, and keeps
  // its evaluations.
  const std::string db = (dir_ / "grid.sqlite").string();
  const std::string four = base + " --samples 4 --r 23 --db " + db;
  ASSERT_EQ(Cli(four).code, 0);
  expect("--samples 4 --r 23 --separation continuous --db " + db, "another problem");
  const std::string again = (dir_ / "again.json").string();
  ASSERT_EQ(Cli(four + " --json " + again).code, 0);
  EXPECT_EQ(ReadJsonFile(again)["run"]["reused_evaluations"][0], 4);
}

TEST_F(CliTest, CertifyWritesACertificate) {
  const std::string config = Write("small.yaml", SmallPsiConfig());
  const std::string out = (dir_ / "cert.json").string();
  const CliRun r = Cli("certify " + config + " --r-min 4 --r-max 40 --resolution 4 --samples 8 "
                       "--no-verify --quiet --no-db --json " + out);
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const nlohmann::json doc = ReadJsonFile(out);
  EXPECT_TRUE(doc["found"].get<bool>());
  const double r_star = doc["r_star"].get<double>();
  EXPECT_GE(doc["at_r_star"]["psi"].get<double>(), 16.0);
  EXPECT_TRUE(doc["at_r_star"]["certified"].get<bool>());
  if (doc.contains("r_below")) {
    EXPECT_LE(r_star - doc["r_below"].get<double>(), 4.0);
    EXPECT_FALSE(doc["below_r_star"]["certified"].get<bool>());
  }
  for (const char* key : {"config", "config_hash", "config_text", "samples", "seed", "software",
                          "what_this_is", "monotonicity_note", "evaluated",
                          "monotonicity_violations", "attacks"}) {
    EXPECT_TRUE(doc.contains(key)) << key;
  }
  // r* was attacked (three drones: a triangle to attack) and survived; the attack's r is r*.
  ASSERT_FALSE(doc["attacks"].empty());
  EXPECT_EQ(doc["attacks"].back()["r"].get<double>(), r_star);
  EXPECT_EQ(doc["attacks"].back()["verdict"], "certified");
  // Every r evaluated with its verdict; r* among them, certified.
  bool listed = false;
  for (const auto& e : doc["evaluated"]) {
    const std::string verdict = e["verdict"].get<std::string>();
    EXPECT_TRUE(verdict == "certified" || verdict == "refuted" || verdict == "not certified")
        << verdict;
    EXPECT_EQ(verdict == "certified", e["certified"].get<bool>());
    if (e["r"].get<double>() == r_star) listed = verdict == "certified";
  }
  EXPECT_TRUE(listed);
  // A not-certified r stops at its first confirmed value below rho_min^2 unless --full-search.
  EXPECT_TRUE(doc["early_stop"].get<bool>());
  const CliRun both = Cli("certify " + config + " --full-search --early-stop --no-db");
  EXPECT_EQ(both.code, 2);
  EXPECT_NE(both.err.find("--full-search and --early-stop"), std::string::npos) << both.err;
  const CliRun bad = Cli("certify " + config + " --r-min 30 --r-max 20 --no-db");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--r-max: found 20"), std::string::npos) << bad.err;
  const CliRun fine = Cli("certify " + config + " --resolution 1e-16 --no-db");
  EXPECT_EQ(fine.code, 2);
  EXPECT_NE(fine.err.find("--resolution: found"), std::string::npos) << fine.err;
  // No certified r in range: exit 3, and the certificate says so.
  const std::string none = (dir_ / "none.json").string();
  const CliRun low = Cli("certify " + config + " --r-min 4 --r-max 4.5 --samples 16 --no-verify "
                         "--quiet --no-db --full-search --json " + none);
  EXPECT_EQ(low.code, 3) << low.err << low.out;
  EXPECT_FALSE(ReadJsonFile(none)["found"].get<bool>());
  EXPECT_FALSE(ReadJsonFile(none)["early_stop"].get<bool>());
}

// A config with a disturbance bound: psi is the robust one, and the JSON says what it was
// solved with (docs/robust.md).
TEST_F(CliTest, PsiWithADisturbanceBoundReportsTheRobustProblem) {
  std::string text = SmallPsiConfig();
  const std::string radius = "    radius: 150.0";
  ASSERT_NE(text.find(radius), std::string::npos);
  text.insert(text.find(radius) + radius.size(),
              "\n  disturbance: {position_error: 0.5, gust: 0.1, model_error: 0.0}");
  const std::string grid = "separation: grid", delta = "  sample_time: 7.0";
  text.replace(text.find(grid), grid.size(), "separation: continuous");
  text.replace(text.find(delta), delta.size(), delta + "\n  integrator: rk4");
  const std::string out = (dir_ / "robust.json").string();
  const CliRun r = Cli("psi " + Write("robust.yaml", text) +
                       " --r 30 --samples 6 --no-verify --quiet --no-db --json " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("rho_min + 2e = 6.4 m"), std::string::npos) << r.out;
  const nlohmann::json doc = ReadJsonFile(out);
  ASSERT_TRUE(doc.contains("disturbance"));
  EXPECT_NEAR(doc["disturbance"]["deviation"].get<double>(), 1.2, 1e-12);
  EXPECT_NEAR(doc["disturbance"]["rho_min_planned"].get<double>(), 6.4, 1e-12);
  EXPECT_NEAR(doc["disturbance"]["terminal_separation_added"].get<double>(), 2.4, 1e-12);
  EXPECT_NEAR(doc["disturbance"]["initial_region_radius"].get<double>(), 150.5, 1e-12);
  const nlohmann::json& result = doc["results"][0];
  EXPECT_EQ(result["certified"].get<bool>(), result["psi_distance"].get<double>() >= 6.4);
}

// The paper's joining scenario, four steps: the summary carries the contract, the log one
// row per step and vehicle, the snapshots exist, and the continuous minimum the summary
// reports is no larger than any member distance the log shows at a sampling time.
TEST_F(CliTest, SimulateWritesTheContractLogAndSnapshots) {
  const fs::path out = dir_ / "sim";
  std::string text = Slurp(Example("paper_join.yaml"));
  text.replace(text.find("  plant:"), 8, "  faults: [{step: 1, kind: fail}]\n  plant:");
  const CliRun r = Cli("simulate " + Write("join.yaml", text) +
                       " --duration 28 --animation none --quiet --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json s = ReadJsonFile((out / "summary.json").string());
  for (const char* key : {"min_separation", "violations", "steps", "solver_failures", "fallbacks",
                          "median_solve_s", "min_separation_members", "fallback_log", "events",
                          "complete"}) {
    EXPECT_TRUE(s.contains(key)) << key;
  }
  EXPECT_EQ(s["steps"], 4);
  EXPECT_EQ(s["violations"], 0);
  EXPECT_TRUE(s["complete"].get<bool>());
  EXPECT_GE(s["min_separation"].get<double>(), 4.0);
  EXPECT_EQ(s["events"][0]["event"], "admitted 3");
  // The injected failure: counted, engaged fallback (a), explained.
  EXPECT_EQ(s["solver_failures"], 1);
  EXPECT_EQ(s["fallbacks"], 1);
  ASSERT_EQ(s["fallback_log"].size(), 1u);
  EXPECT_EQ(s["fallback_log"][0]["step"], 1);
  EXPECT_EQ(s["fallback_log"][0]["injected"], "fail");
  EXPECT_EQ(s["fallback_log"][0]["source"], "phi3");
  EXPECT_TRUE(s["fallback_log"][0]["feasible"].get<bool>());
  std::ifstream csv(out / "steps.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("step,time_s,vehicle,role,px,py,v,theta,a,delta", 0), 0u) << header;
  std::map<int, std::vector<std::pair<double, double>>> members;  // step -> positions
  int rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    std::vector<std::string> f;
    std::stringstream in(line);
    for (std::string cell; std::getline(in, cell, ',');) f.push_back(cell);
    if (f[3] == "member") members[std::stoi(f[0])].push_back({std::stod(f[4]), std::stod(f[5])});
  }
  EXPECT_EQ(rows, 4 * 4);
  for (const auto& [step, p] : members) {
    for (size_t a = 0; a < p.size(); ++a) {
      for (size_t b = a + 1; b < p.size(); ++b) {
        const double d = std::hypot(p[a].first - p[b].first, p[a].second - p[b].second);
        EXPECT_LE(s["min_separation"].get<double>(), d + 1e-6) << "step " << step;
        EXPECT_GE(d, 26.0 - 0.05) << "step " << step;  // members in I(r) at every sample
      }
    }
  }
  for (const char* t : {"0000.0", "0007.0", "0014.0", "0021.0"}) {
    for (const char* ext : {".png", ".svg"}) {
      EXPECT_GT(fs::file_size(out / (std::string("snapshot_t") + t + ext)), 1000u) << t << ext;
    }
  }
}

// Seeded closed-loop runs from random vectors of I(r) inside the disturbance bound: none comes
// closer than rho_min, each row is a run, and the result does not depend on the threads.
TEST_F(CliTest, MonteCarloRunsAreSeededSafeAndIndependentOfThreads) {
  const std::string scenario = Example("robust_montecarlo.yaml");
  const CliRun one = Cli("montecarlo " + scenario + " --runs 4 --duration 14 --threads 1 --quiet --out " +
                         (dir_ / "one").string());
  ASSERT_EQ(one.code, 0) << one.err;
  const CliRun two = Cli("montecarlo " + scenario + " --runs 4 --duration 14 --threads 2 --quiet --out " +
                         (dir_ / "two").string());
  ASSERT_EQ(two.code, 0) << two.err;
  const nlohmann::json a = ReadJsonFile((dir_ / "one" / "montecarlo.json").string());
  const nlohmann::json b = ReadJsonFile((dir_ / "two" / "montecarlo.json").string());
  EXPECT_EQ(a["runs"], 4);
  EXPECT_EQ(a["violations"], 0);
  EXPECT_TRUE(a["inside_bound"].get<bool>());
  EXPECT_GE(a["min_separation"].get<double>(), 4.0);
  EXPECT_NEAR(a["bound"]["deviation"].get<double>(), 1.0, 1e-12);
  EXPECT_EQ(a["min_separation"], b["min_separation"]);
  EXPECT_EQ(a["worst_run"], b["worst_run"]);
  // The rows, in run order, are the same whatever the order the runs finished in.
  auto rows = [](const fs::path& p) {
    std::ifstream in(p);
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line.substr(0, line.rfind(',')));
    std::sort(lines.begin() + 1, lines.end());
    return lines;
  };
  const std::vector<std::string> ra = rows(dir_ / "one" / "montecarlo.csv");
  EXPECT_EQ(ra.size(), 5u);
  EXPECT_EQ(ra, rows(dir_ / "two" / "montecarlo.csv"));  // all but the solve times
  // Bad input: exit 2, naming what is wrong.
  const CliRun runs = Cli("montecarlo " + scenario + " --runs 0");
  EXPECT_EQ(runs.code, 2);
  EXPECT_NE(runs.err.find("--runs: found 0"), std::string::npos) << runs.err;
  std::string text = Slurp(scenario);
  const std::string last = "state: [0.0, -100.0, 14.0, 0.0]}";
  text.replace(text.find(last), last.size(),
               "state: [0.0, -100.0, 14.0, 0.0], member: false, path: [{at: 0, input: [0, 0]}]}");
  const CliRun outsider = Cli("montecarlo " + Write("outsider.yaml", text) + " --runs 1");
  EXPECT_EQ(outsider.code, 2) << outsider.err;
  EXPECT_NE(outsider.err.find("expected every vehicle a member"), std::string::npos) << outsider.err;
}

TEST_F(CliTest, SimulateBadInputExitsTwo) {
  const std::string base = Slurp(Example("paper_join.yaml"));
  int files = 0;
  auto with = [&](const std::string& from, const std::string& to) {
    std::string text = base;
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    return Write("bad" + std::to_string(files++) + ".yaml", text);
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {with("- name: drone_1", "- name: drone_9"), "expected a vehicle of the fleet"},
      {with("state: [-86.6025404, -50.0, 14.0, -1.04719755]", "state: [0.0, 90.0, 14.0, 0.0]"),
       "expected at least r = 26"},
      {with("state: [0.0, 100.0, 14.0, 3.14159265]", "state: [0.0, 100.0, 19.0, 3.14159265]"),
       "speed 19"},
      {with("  duration: 140.0", "  duration: -1"), "simulation.duration"},
      {with("    animation: gif", "    animation: avi"), "expected gif, mp4 or none"},
      {with("  plant:", "  plants:"), "plants"},
      {with("        - {at: 0.0, input: [0.0, 0.0]}", "        - {at: 0.0, input: [0.0, 3.0]}"),
       "simulation.vehicles[3].path[0].input[1]"},
      {with("    separation_margin: 0.1  # m", "    separation_margin: 1e300"),
       "expected 0 to 100 m"},
      {with("    separation_margin: 0.1  # m", "    feasibility_tolerance: 1e4"),
       "expected 0 to 1e-3"},
      {with("    separation_margin: 0.1  # m", "    time_budget_s: 1e-300"),
       "expected 0.001 to 3600 s"},
      {with("  plant:", "  disturbances: {gust_std: 1e300}\n  plant:"), "expected 0 to 100 m/s"},
      {with("  plant:", "  faults: [{step: 999, kind: fail}]\n  plant:"), "expected a step from 0 to 19"},
      {with("  plant:", "  events: [{type: hold, start: 10, end: 21}]\n  plant:"),
       "expected multiples of Delta = 7 s"},
  };
  for (const auto& [file, message] : cases) {
    const CliRun r = Cli("simulate " + file + " --out " + (dir_ / "o").string());
    EXPECT_EQ(r.code, 2) << message << ": " << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_EQ(Cli("simulate " + Example("paper_join.yaml") + " --duration 0").code, 2);
  EXPECT_EQ(Cli("simulate " + Example("paper_join.yaml") + " --duration nan").code, 2);
  EXPECT_EQ(Cli("simulate " + Example("paper_join.yaml") + " --snapshots 500 --duration 14").code, 2);
  EXPECT_EQ(Cli("simulate " + dir_.string() + "/missing.yaml").code, 2);
  EXPECT_EQ(Cli("scenario --vehicles 1 --out " + (dir_ / "x.yaml").string()).code, 2);
}

// The generator's scenarios read back and run.
TEST_F(CliTest, GeneratedScenarioRuns) {
  const std::string file = (dir_ / "gen.yaml").string();
  ASSERT_EQ(Cli("scenario --vehicles 5 --joins 2 --first-join 0 --join-interval 7 --duration 21 "
                "--seed 4 --out " + file).code, 0);
  const CliRun r = Cli("simulate " + file + " --no-figures --quiet --out " + (dir_ / "s").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json s = ReadJsonFile((dir_ / "s" / "summary.json").string());
  EXPECT_EQ(s["steps"], 3);
  EXPECT_EQ(s["violations"], 0);
  const CliRun bad = Cli("scenario --fault-rate 1.5 --out " + file);
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("fault_rate = 1.5: expected a fraction of steps in [0, 1]"),
            std::string::npos) << bad.err;
}

// Under mpirun the evaluations are spread over the ranks, and the result is identical to
// the threaded run's: the same psi, worst case, controls, history and evaluation count.
TEST_F(CliTest, PsiUnderMpirunEqualsTheThreadedRun) {
  if (std::system("command -v mpirun >/dev/null 2>&1") != 0) GTEST_SKIP() << "no mpirun";
  const std::string config = Write("small.yaml", SmallPsiConfig());
  const std::string threaded = (dir_ / "threaded.json").string();
  const std::string ranks = (dir_ / "ranks.json").string();
  const std::string common = " psi " + config + " --r 23 --samples 24 --no-verify --no-db --quiet ";
  ASSERT_EQ(Cli(common + "--threads 2 --json " + threaded).code, 0);
  const std::string mpirun = "mpirun --allow-run-as-root --oversubscribe -np 2 " +
                             std::string(FLEETRHC_CLI) + common + "--threads 1 --json " + ranks +
                             " >" + (dir_ / "mpi.out").string() + " 2>&1";
  ASSERT_EQ(std::system(mpirun.c_str()), 0) << Slurp(dir_ / "mpi.out");
  const nlohmann::json a = ReadJsonFile(threaded), b = ReadJsonFile(ranks);
  ASSERT_EQ(a["results"].size(), 1u);
  ASSERT_EQ(b["results"].size(), 1u);
  // The proven bounds too: a refutation proven on another rank must reach rank 0.
  for (const char* key : {"psi", "worst_zeta", "worst_controls", "phi3_evaluations", "history",
                          "certified", "worst_min_distance_continuous", "psi_upper_bound",
                          "refuted", "verdict", "worst_upper_bound"}) {
    EXPECT_EQ(a["results"][0][key], b["results"][0][key]) << key;
  }
}

// A sweep over the wind: one certified r per condition in the table, the JSON and the plot;
// under mpirun the same conditions give the same JSON.
TEST_F(CliTest, SweepCertifiesEachConditionAlsoUnderMpirun) {
  Write("small.yaml", SmallPsiConfig());
  const std::string sweep = Write("sweep.yaml",
                                  "config: small.yaml\naxes:\n  wind_speed: [0, 3]\n"
                                  "  wind_toward_deg: [90]\ncertify:\n  r_min: 22\n  r_max: 30\n"
                                  "  resolution: 8\n");
  const std::string common = " sweep " + sweep + " --samples 8 --no-verify --no-db --quiet ";
  const CliRun r = Cli(common + "--threads 2 --out " + (dir_ / "a").string() + " --json " +
                       (dir_ / "a.json").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json a = ReadJsonFile((dir_ / "a.json").string());
  ASSERT_EQ(a["conditions"].size(), 2u);
  EXPECT_EQ(a["conditions"][1]["values"], nlohmann::json({3.0, 90.0}));
  EXPECT_GT(fs::file_size(dir_ / "a" / "sweep.png"), 1000u);
  std::ifstream csv(dir_ / "a" / "sweep.csv");
  std::string line;
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 3);
  if (std::system("command -v mpirun >/dev/null 2>&1") != 0) GTEST_SKIP() << "no mpirun";
  const std::string mpirun = "mpirun --allow-run-as-root --oversubscribe -np 2 " +
                             std::string(FLEETRHC_CLI) + common + "--threads 1 --out " +
                             (dir_ / "b").string() + " --json " + (dir_ / "b.json").string() +
                             " >" + (dir_ / "mpi.out").string() + " 2>&1";
  ASSERT_EQ(std::system(mpirun.c_str()), 0) << Slurp(dir_ / "mpi.out");
  const nlohmann::json b = ReadJsonFile((dir_ / "b.json").string());
  ASSERT_EQ(b["conditions"].size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    for (const char* key : {"found", "r_star", "psi_distance_at_r_star", "phi3_evaluations"}) {
      EXPECT_EQ(a["conditions"][k].value(key, nlohmann::json()),
                b["conditions"][k].value(key, nlohmann::json()))
          << k << " " << key;
    }
  }
}

}  // namespace
}  // namespace fleetrhc
