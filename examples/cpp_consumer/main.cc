// phi3 (42) of one initial configuration, through the installed fleetrhc libraries: reads a
// config and a zeta file (as `fleetrhc phi3 CONFIG --zeta ZETA` does) and prints the result as
// the same JSON document as `fleetrhc phi3 --json -`.
#include <cstdio>
#include <exception>

#include "fleetrhc/io/config.h"
#include "fleetrhc/io/input_error.h"
#include "fleetrhc/io/json_io.h"
#include "fleetrhc/safety/phi3.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s CONFIG.yaml ZETA.json\n", argv[0]);
    return 2;
  }
  try {
    fleetrhc::Config config = fleetrhc::LoadConfig(argv[1]);
    const fleetrhc::InitialStates zeta =
        fleetrhc::ParseInitialStates(fleetrhc::ReadJsonFile(argv[2]), *config.fleet, argv[2]);
    if (zeta.r) config.problem.safety.r = *zeta.r;  // the zeta file's r, as the CLI takes it
    // With a disturbance bound, this is the robust phi3 (PlanningSpec).
    const fleetrhc::Phi3Options options;  // the CLI's defaults
    fleetrhc::Phi3Solver solver(*config.fleet, config.grid, config.problem, options);
    const fleetrhc::Phi3Result result = solver.Solve(zeta.zeta);
    const nlohmann::json doc =
        fleetrhc::Phi3ResultToJson(*config.fleet, config.grid.steps(), result, options.backend,
                                   config.problem.safety.separation);
    std::printf("%s\n", doc.dump(2).c_str());
    return result.status == fleetrhc::Phi3Status::kFailed ? 1 : 0;
  } catch (const fleetrhc::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
