// An interactive replay of a closed-loop run: one self-contained HTML file (no network at view
// time) with the fleet on a canvas (S, the holding circle, trails, the plan in force), a time
// slider with play/pause, a toggle per vehicle, the minimum separation against time with
// rho_min marked, and the state under the pointer. `numbers_json`, a JSON object (e.g. the
// headline fields of summary.json, or of a psi result), is shown field by field as it is.
#ifndef FLEETRHC_VIZ_REPLAY_H_
#define FLEETRHC_VIZ_REPLAY_H_

#include <string>

#include "fleetrhc/viz/fleet_snapshot.h"

namespace fleetrhc {

std::string ReplayHtml(const RunTrace& trace, const std::string& numbers_json);

}  // namespace fleetrhc

#endif  // FLEETRHC_VIZ_REPLAY_H_
