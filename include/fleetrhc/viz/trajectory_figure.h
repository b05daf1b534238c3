// Figures of fleet trajectories like Fig. 2 of the paper (the worst case): each vehicle's
// path with a dot per step, its initial position and heading as an arrow, and the binding
// pair's closest approach in red. Plain data in, SVG and PNG out (Cairo); the core layers
// stay free of I/O.
#ifndef FLEETRHC_VIZ_TRAJECTORY_FIGURE_H_
#define FLEETRHC_VIZ_TRAJECTORY_FIGURE_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "fleetrhc/discretization/rollout.h"
#include "fleetrhc/problem/separation.h"

namespace fleetrhc {

struct FigureVehicle {
  std::vector<Eigen::Vector2d> path;  // positions k = 0..last (x-y; 3-D fleets projected)
  double heading = 0.0;               // rad, at k = 0, for the arrow
  std::string label;
};

struct TrajectoryFigure {
  std::string title, subtitle;  // e.g. "worst case, r = 23 m", "min distance 3.63 m (grid)"
  std::vector<FigureVehicle> vehicles;
  int binding_i = -1, binding_j = -1;  // the binding pair (-1: none)
  // Where the binding pair is closest (a grid point, or between samples).
  Eigen::Vector2d binding_point_i = Eigen::Vector2d::Zero();
  Eigen::Vector2d binding_point_j = Eigen::Vector2d::Zero();
  double binding_distance = 0.0;  // m
  // r of I(r) (25), m: if > 0, a faint dashed circle of radius r/2 around each initial
  // position (two starts exactly r apart touch). 0: nothing drawn.
  double initial_separation_r = 0.0;
};

// Default figure size, px (PNG) and pt (SVG).
inline constexpr int kFigureWidth = 800;
inline constexpr int kFigureHeight = 800;

// Builds the figure from a rollout over steps 0..last_step, with the binding pair of
// `binding` (kGrid: its grid point; kContinuous: positions interpolated at
// segment_parameter within binding.step). Labels are "vehicle 0", "vehicle 1", ... (the
// fleet's indices); the title is empty and the subtitle states the minimum distance, its
// separation kind and when it occurs. The heading is the model's "theta" or
// "psi" state, else the direction of its "vx", "vy" velocity, else of the first move.
// binding_distance is sqrt(binding.distance_squared) (in 3-D, not the projected distance).
TrajectoryFigure MakeTrajectoryFigure(const FleetTrajectory& trajectory, int last_step,
                                      const SeparationSummary& binding, SeparationKind kind);

// The map from data (m) to pixels used by WriteFigure: equal aspect ratio, the data (paths,
// binding points and r/2 circles) fitted with a margin inside the plot area, y up.
struct FigureTransform {
  double scale = 1.0;               // px per m
  double x_min = 0.0, x_max = 1.0;  // visible data window, m
  double y_min = 0.0, y_max = 1.0;
  double plot_left = 0.0, plot_top = 0.0, plot_width = 1.0, plot_height = 1.0;  // px
  Eigen::Vector2d ToPixel(const Eigen::Vector2d& p) const {
    return {plot_left + scale * (p.x() - x_min), plot_top + scale * (y_max - p.y())};
  }
};
FigureTransform ComputeTransform(const TrajectoryFigure& figure, int width = kFigureWidth,
                                 int height = kFigureHeight);

// Writes the figure as SVG and/or PNG (an empty path skips that format), kFigureWidth x
// kFigureHeight. The same figure gives the same bytes. Returns false with *error (if
// non-null) naming the path on failure.
bool WriteFigure(const TrajectoryFigure& figure, const std::string& svg_path,
                 const std::string& png_path, std::string* error);

}  // namespace fleetrhc

#endif  // FLEETRHC_VIZ_TRAJECTORY_FIGURE_H_
