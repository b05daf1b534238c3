// Line plots for parameter sweeps, e.g. the certified separation r* against wind speed, one
// line per wind direction: y against x, one line per series, with optional dashed reference
// lines. Plain data in, SVG and PNG out (Cairo), like the other figures of the viz layer.
#ifndef FLEETRHC_VIZ_LINE_PLOT_H_
#define FLEETRHC_VIZ_LINE_PLOT_H_

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

namespace fleetrhc {

struct LineSeries {
  std::string label;  // e.g. "wind from 90 deg"; empty: "series <index>"
  // Same size; x finite. A NaN y is a missing point: no marker, and a gap in the line.
  std::vector<double> x, y;
  // Empty or the size of x. true marks a point that is only a lower bound (e.g. "r* > r_max":
  // not certified in range), drawn as an open upward triangle instead of a filled circle (the
  // line still runs through it).
  std::vector<bool> lower_bound;
};

struct LinePlot {
  std::string title, x_label, y_label;  // e.g. "", "wind speed [m/s]", "r* [m]"
  std::vector<LineSeries> series;       // at least one; drawn in palette colours, in order
  // Labelled reference lines y = value across the plot, dashed grey, the label above the
  // line's right end (or its left end, or below, where that covers less of the data); e.g.
  // {"wind-free r* = 25.5 m", 25.5}.
  std::vector<std::pair<std::string, double>> horizontal_lines;
};

// Default size, px (PNG) and pt (SVG).
inline constexpr int kLinePlotWidth = 800;
inline constexpr int kLinePlotHeight = 560;

// The map from data to pixels of WriteLinePlot at width x height: linear axes with their own
// scales, y up; the finite points of every series and the reference lines' values with a
// margin of 7% of each axis' span on each side (a span of 0 is widened to 20% of the value,
// or 1 around 0). For a plot without finite data the window is [0, 1] x [0, 1].
struct LinePlotTransform {
  double x_scale = 1.0, y_scale = 1.0;  // px per unit of x, of y
  double x_min = 0.0, x_max = 1.0;      // visible data window
  double y_min = 0.0, y_max = 1.0;
  double plot_left = 0.0, plot_top = 0.0, plot_width = 1.0, plot_height = 1.0;  // px
  Eigen::Vector2d ToPixel(const Eigen::Vector2d& p) const {
    return {plot_left + x_scale * (p.x() - x_min), plot_top + y_scale * (y_max - p.y())};
  }
};
LinePlotTransform ComputeLinePlotTransform(const LinePlot& plot, int width = kLinePlotWidth,
                                           int height = kLinePlotHeight);

// Writes the plot as SVG and/or PNG (an empty path skips that format), width x height (each
// in [16, 4096]), with axes ticked at 1, 2 or 5 times a power of ten, a legend of the series
// (and of the lower-bound marker when one is used) where it covers least of the data, and
// the same bytes for the same input. False with *error (if non-null) naming the path or the
// bad input: no series, a series without a finite y, x and y (or lower_bound) of different
// sizes, a non-finite x, an infinite y, a non-finite reference value, a bad size, or data
// too wide to plot.
bool WriteLinePlot(const LinePlot& plot, const std::string& svg_path, const std::string& png_path,
                   std::string* error, int width = kLinePlotWidth, int height = kLinePlotHeight);

}  // namespace fleetrhc

#endif  // FLEETRHC_VIZ_LINE_PLOT_H_
