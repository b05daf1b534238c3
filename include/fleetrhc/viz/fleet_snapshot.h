// Figures of a closed-loop run like the paper's Figs. 3-6: every vehicle at time t with its
// heading, its trajectory so far, the plan in force, the holding circle and the terminal set
// S; and an animation of the whole run. Plain data in (no controller types), SVG/PNG/GIF
// out; MP4 through an `ffmpeg` found on PATH.
#ifndef FLEETRHC_VIZ_FLEET_SNAPSHOT_H_
#define FLEETRHC_VIZ_FLEET_SNAPSHOT_H_

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "fleetrhc/viz/trajectory_figure.h"  // FigureTransform

namespace fleetrhc {

// What a vehicle is at a sample: under the centralized controller, flying its own path
// outside the fleet (a moving obstacle, e.g. before it joins), or under an operator's manual
// commands.
enum class VehicleRole { kMember = 0, kOutsider = 1, kManual = 2 };

// A recorded run, sampled finely (e.g. every 0.1 s) from the plant, not the controller's
// model. Positions are x-y (3-D fleets projected).
struct RunTrace {
  std::vector<std::string> names;  // one per vehicle
  std::vector<double> times;       // s, ascending, times[0] = 0
  // positions[i][s], headings[i][s] (rad, direction of travel), roles[i][s]; s indexes times.
  std::vector<std::vector<Eigen::Vector2d>> positions;
  std::vector<std::vector<double>> headings;
  std::vector<std::vector<VehicleRole>> roles;
  // The plan of each controller step: at plan_times[k], the predicted positions of every
  // vehicle over the horizon (plans[k][i], empty for a vehicle not in the plan).
  std::vector<double> plan_times;
  std::vector<std::vector<std::vector<Eigen::Vector2d>>> plans;
  // Circles to draw: the formation/holding circle (e.g. r_hat = 100 m of (55)) and S.
  std::optional<Eigen::Vector2d> circle_center;
  double circle_radius = 0.0;  // m; 0: none
  std::optional<Eigen::Vector2d> terminal_set_center;
  double terminal_set_radius = 0.0;  // m; 0: none
  double rho_min = 0.0;              // m, drawn as a disc of radius rho_min/2 per vehicle
  std::string title;                 // e.g. the scenario's name
};

struct SnapshotOptions {
  int width = 800, height = 800;  // px (PNG), pt (SVG)
  double trail_s = -1.0;          // trajectory drawn over [t - trail_s, t]; < 0: from 0
  bool show_plan = true;          // the plan in force at t, dashed
  // Fixed view (m) shared by every frame; empty: fitted to the whole run (all positions,
  // circles), so snapshots of one run are comparable.
  std::optional<Eigen::Vector4d> view;  // x_min, x_max, y_min, y_max
};

// The map from data (m) to pixels of a snapshot (and of every animation frame) at
// options.width x options.height: equal aspect, y up; options.view (when finite and
// non-empty) shown whole and centred, else every finite position of the run (with the
// rho_min/2 discs) and both circles fitted with a margin. Independent of t.
FigureTransform ComputeSnapshotTransform(const RunTrace& trace, const SnapshotOptions& options);

// Writes the snapshot at time t (interpolated between samples; t is clamped to the run) as
// SVG and/or PNG (an empty path skips that format). Deterministic bytes for the same input.
// Between samples a vehicle's position is interpolated linearly and its heading along the
// shorter way round; its role is the one of the last sample at or before t, and the plan
// drawn is the last one with plan_times[k] <= t. The legend (roles, plan, circles) goes
// where it covers least of the run and the circles, under the vehicles and their names; it
// is left out when it does not fit the plot. Sizes must be in [16, 4096]; non-finite
// positions are gaps. The trace must be consistent: at least one vehicle and one sample,
// strictly ascending finite times, names/positions/headings/roles with one entry per
// vehicle and times.size() samples each, plans.size() == plan_times.size() (ascending) with
// one entry per vehicle each, radii >= 0 with a centre when > 0. False with *error (if
// non-null) naming the path or the bad argument.
bool WriteSnapshot(const RunTrace& trace, double t, const SnapshotOptions& options,
                   const std::string& svg_path, const std::string& png_path, std::string* error);

struct AnimationOptions {
  double fps = 10.0;      // frames per second of the output
  double speedup = 10.0;  // simulated seconds per second of video
  int width = 640, height = 640;
  SnapshotOptions frame;  // width/height overridden by the above
};

// Writes the whole run as an animated GIF (path ending ".gif"), or as MP4 (".mp4") through
// an `ffmpeg` executable found on PATH. Frame k shows the snapshot at
// t_k = times.front() + k * speedup / fps for k = 0 .. floor(D * fps / speedup), with D the
// run's duration: floor(D * fps / speedup) + 1 frames, the first and (when D * fps /
// speedup is whole) the last instant included; at most 20000 frames. Every frame shares
// ComputeSnapshotTransform's axes. GIF: one fixed 256-colour palette, looping forever,
// round(100 / fps) centiseconds (at least 1) per frame. MP4: H.264, yuv420p, so width and
// height must be even. False with *error (if non-null) when an argument is bad (named), the
// extension is neither, ffmpeg is needed and missing, or on a write failure.
bool WriteAnimation(const RunTrace& trace, const AnimationOptions& options, const std::string& path,
                    std::string* error);

}  // namespace fleetrhc

#endif  // FLEETRHC_VIZ_FLEET_SNAPSHOT_H_
