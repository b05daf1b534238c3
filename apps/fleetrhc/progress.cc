#include "progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace fleetrhc::cli {

ProgressReporter::ProgressReporter(bool enabled)
    : enabled_(enabled), terminal_(isatty(STDERR_FILENO) != 0) {}

void ProgressReporter::Update(const PsiProgress& p) {
  if (!enabled_ || p.budget <= 0) return;
  const double rate = p.elapsed_s > 0.0 ? (p.done - p.reused) / p.elapsed_s : 0.0;
  const double eta = rate > 0.0 ? (p.budget - p.done) / rate : 0.0;
  char best[32];
  if (std::isfinite(p.best)) {
    std::snprintf(best, sizeof(best), "%.4f m", std::sqrt(std::max(0.0, p.best)));
  } else {
    std::snprintf(best, sizeof(best), "-");
  }
  if (terminal_) {
    // Redraw at most 10 times a second, and always at the end.
    if (p.done < p.budget && last_draw_s_ >= 0.0 && p.r == last_r_ &&
        p.elapsed_s - last_draw_s_ < 0.1) {
      return;
    }
    last_draw_s_ = p.elapsed_s;
    last_r_ = p.r;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(kWidth * static_cast<double>(p.done) / p.budget);
    std::string bar(filled, '#');
    bar.resize(kWidth, '.');
    std::fprintf(stderr, "\r\033[Kr = %g m [%s] %d/%d phi3  %.1f/s  ETA %.0f s  best %s", p.r,
                 bar.c_str(), p.done, p.budget, rate, eta, best);
    if (p.reused > 0) std::fprintf(stderr, "  (%d from the store)", p.reused);
    if (p.subfleet > 0) std::fprintf(stderr, "  %s: %d sub-fleet", p.stage.c_str(), p.subfleet);
    std::fflush(stderr);
    drawn_ = true;
    if (p.done >= p.budget) Finish();
    return;
  }
  const int tenth = static_cast<int>(10.0 * p.done / p.budget);
  if (p.r != last_r_) {
    last_r_ = p.r;
    last_tenth_ = -1;
    last_stage_.clear();
  }
  if (p.stage != last_stage_) {
    last_stage_ = p.stage;
    std::fprintf(stderr, "psi r = %g m: stage %s (%d fleet, %d sub-fleet evaluations so far)\n",
                 p.r, p.stage.c_str(), p.done, p.subfleet);
  }
  if (tenth == last_tenth_) return;
  last_tenth_ = tenth;
  std::fprintf(stderr, "psi r = %g m: %d/%d phi3 evaluations (%d from the store), %.1f/s, "
               "ETA %.0f s, best %s\n", p.r, p.done, p.budget, p.reused, rate, eta, best);
}

void ProgressReporter::Finish() {
  if (drawn_) std::fprintf(stderr, "\n");
  drawn_ = false;
}

}  // namespace fleetrhc::cli
