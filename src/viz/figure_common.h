// Drawing helpers shared by the figures of src/viz: palette, fonts, axes with NiceStep ticks,
// the vehicle arrow, fitting data into a plot, legend placement, and SVG/PNG output with
// deterministic bytes. Internal to fleetrhc_viz.
#ifndef FLEETRHC_SRC_VIZ_FIGURE_COMMON_H_
#define FLEETRHC_SRC_VIZ_FIGURE_COMMON_H_

#include <cairo.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "fleetrhc/viz/line_plot.h"
#include "fleetrhc/viz/trajectory_figure.h"

namespace fleetrhc::viz_internal {

// Layout, px.
inline constexpr double kMarginLeft = 78.0, kMarginRight = 24.0, kMarginBottom = 58.0;
inline constexpr double kDataMarginFraction = 0.07;  // of the larger data span, each side
inline constexpr double kMinSpan = 1.0;              // m, for a single point
inline constexpr char kFont[] = "DejaVu Sans";

struct Rgb {
  double r, g, b;
};
// Tableau-like palette without red (red marks the binding pair).
inline constexpr std::array<Rgb, 9> kPalette = {{{0.122, 0.467, 0.706},
                                                 {1.000, 0.498, 0.055},
                                                 {0.173, 0.627, 0.173},
                                                 {0.580, 0.404, 0.741},
                                                 {0.549, 0.337, 0.294},
                                                 {0.890, 0.467, 0.761},
                                                 {0.498, 0.498, 0.498},
                                                 {0.737, 0.741, 0.133},
                                                 {0.090, 0.745, 0.812}}};
inline constexpr Rgb kRed = {0.84, 0.0, 0.0};

inline Rgb VehicleColour(int i) { return kPalette[static_cast<size_t>(i) % kPalette.size()]; }
inline void SetColour(cairo_t* cr, const Rgb& c, double alpha = 1.0) {
  cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha);
}
inline bool Finite(const Eigen::Vector2d& p) {
  return std::isfinite(p.x()) && std::isfinite(p.y());
}

// 1, 2 or 5 times a power of ten, close to range / target.
double NiceStep(double range, int target);
// `value` with as many decimals as `step` needs; never "-0".
std::string FormatTick(double value, double step);

// Adds to the current path a polyline through the finite points (data units, drawn by t),
// lifting the pen at non-finite ones.
void AddPolyline(cairo_t* cr, const std::vector<Eigen::Vector2d>& points,
                 const FigureTransform& t);

// A number for messages ("%g"), and the failure of a Write* function: *error = message.
std::string Num(double v);
bool Fail(std::string* error, const std::string& message);

void SetFont(cairo_t* cr, double size, bool bold = false);
struct TextSize {
  double width, ascent, descent;
};
TextSize MeasureText(cairo_t* cr, const std::string& text);
// Draws `text` with its centre at (cx, cy); with a white halo if `halo`.
void CenteredText(cairo_t* cr, const std::string& text, double cx, double cy, bool halo);

// Independent linear x and y axes on a plot area, y up: the line plot's transform, of which
// FigureTransform is the equal-aspect case (AxesOf).
using LinearAxes = LinePlotTransform;
// t with x_scale = y_scale = t.scale: the same pixels as t.ToPixel.
LinearAxes AxesOf(const FigureTransform& t);

// Grid, ticks every NiceStep (at most 1000 per axis), frame and the axis labels around a's
// plot area.
void DrawAxes(cairo_t* cr, const LinearAxes& a, const std::string& x_label,
              const std::string& y_label);
// The same with "x [m]", "y [m]".
void DrawAxes(cairo_t* cr, const FigureTransform& t);

// A filled triangle pointing along `heading` (rad, data frame) with its centroid at `p`
// (pixels, y down): 18 px long, 15 px wide at the base, outlined in near-black.
void DrawArrow(cairo_t* cr, const Eigen::Vector2d& p, double heading, const Rgb& colour);

// The data extent (m) a figure must show.
struct Bounds {
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo;
  double y_lo = x_lo, y_hi = x_hi;
  // Grows to hold the disc of `radius` around p; non-finite points are ignored.
  void Include(const Eigen::Vector2d& p, double radius = 0.0);
};

// Sets t's scale and data window (t's plot area already set): equal aspect, `b` (empty: the
// origin) centred with margin_fraction of its larger span on each side, at least kMinSpan.
void FitTransform(const Bounds& b, double margin_fraction, FigureTransform* t);

// Samples every ~4 px of the segment a-b (data) in pixels, for ChooseLegendOrigin.
void AppendSegmentSamples(const FigureTransform& t, const Eigen::Vector2d& a,
                          const Eigen::Vector2d& b, std::vector<Eigen::Vector2d>* samples);
// The same for the segment pa-pb already in pixels.
void AppendPixelSegmentSamples(const Eigen::Vector2d& pa, const Eigen::Vector2d& pb,
                               std::vector<Eigen::Vector2d>* samples);

// Top-left corner of a w x h legend box inside t's plot area covering the fewest `samples`
// (pixels, with slack for arrows and labels): the corners, then the edges' middles (first
// wins ties).
Eigen::Vector2d ChooseLegendOrigin(const FigureTransform& t, double w, double h,
                                   const std::vector<Eigen::Vector2d>& samples);
Eigen::Vector2d ChooseLegendOrigin(const LinearAxes& a, double w, double h,
                                   const std::vector<Eigen::Vector2d>& samples);

// A legend box: one row per text, each a swatch kLegendSwatch px wide then the text, in
// kLegendFont; white at 92% over what it covers, in a grey frame.
inline constexpr double kLegendFont = 13.0, kLegendRow = 20.0, kLegendPad = 8.0,
                        kLegendSwatch = 26.0, kLegendGap = 8.0;
// Width and height (px) of the box for `texts`.
Eigen::Vector2d LegendBoxSize(cairo_t* cr, const std::vector<std::string>& texts);
// Draws the box of `size` at `origin` (top-left, px) and its rows; swatch(cr, row, x0, x1, cy)
// draws row's swatch between x0 and x1 on the row's centre line cy (inside cairo_save/restore).
void DrawLegendBox(cairo_t* cr, const Eigen::Vector2d& origin, const Eigen::Vector2d& size,
                   const std::vector<std::string>& texts,
                   const std::function<void(cairo_t*, size_t, double, double, double)>& swatch);

// Runs `draw` on a width x height SVG surface (pt) and/or RGB24 image surface (PNG, px) and
// writes the files; an empty path skips that format. SVG surface ids are renumbered so the
// same drawing gives the same bytes. False with *error (if non-null) naming the path.
bool WriteSvgAndPng(int width, int height, const std::function<void(cairo_t*)>& draw,
                    const std::string& svg_path, const std::string& png_path, std::string* error);

}  // namespace fleetrhc::viz_internal

#endif  // FLEETRHC_SRC_VIZ_FIGURE_COMMON_H_
