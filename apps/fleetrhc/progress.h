// Progress of a long search on stderr: a redrawn bar with rate and ETA when stderr is a
// terminal; otherwise one quiet line per stage and per tenth of the budget (logs stay readable).
#ifndef FLEETRHC_APPS_FLEETRHC_PROGRESS_H_
#define FLEETRHC_APPS_FLEETRHC_PROGRESS_H_

#include <string>

#include "fleetrhc/safety/psi_search.h"

namespace fleetrhc::cli {

class ProgressReporter {
 public:
  explicit ProgressReporter(bool enabled);
  void Update(const PsiProgress& progress);
  void Finish();  // ends the bar's line

 private:
  bool enabled_, terminal_;
  double last_r_ = -1.0;
  int last_tenth_ = -1;
  std::string last_stage_;
  double last_draw_s_ = -1.0;
  bool drawn_ = false;
};

}  // namespace fleetrhc::cli

#endif  // FLEETRHC_APPS_FLEETRHC_PROGRESS_H_
