#include "fleetrhc/viz/line_plot.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "viz/figure_common.h"

namespace fleetrhc {
namespace {

using viz_internal::AppendPixelSegmentSamples;
using viz_internal::CenteredText;
using viz_internal::ChooseLegendOrigin;
using viz_internal::DrawAxes;
using viz_internal::DrawLegendBox;
using viz_internal::Fail;
using viz_internal::kDataMarginFraction;
using viz_internal::kMarginBottom;
using viz_internal::kMarginLeft;
using viz_internal::kMarginRight;
using viz_internal::LegendBoxSize;
using viz_internal::MeasureText;
using viz_internal::Num;
using viz_internal::Rgb;
using viz_internal::SetColour;
using viz_internal::SetFont;
using viz_internal::TextSize;
using viz_internal::VehicleColour;

constexpr double kHeaderWithTitle = 48.0, kHeaderWithoutTitle = 20.0;
constexpr int kMinSize = 16, kMaxSize = 4096;
constexpr double kLineWidth = 2.0;
constexpr double kDotRadius = 3.5;
// The open triangle: kTriangleHeight tall, centroid on the point.
constexpr double kTriangleHeight = 12.0, kTriangleHalfWidth = 6.5, kTriangleLine = 1.6;
constexpr Rgb kReferenceGrey = {0.45, 0.45, 0.45};
constexpr Rgb kReferenceText = {0.3, 0.3, 0.3};
constexpr Rgb kSwatchGrey = {0.35, 0.35, 0.35};
constexpr char kLowerBoundText[] = "only a lower bound";

std::string SeriesLabel(const LinePlot& p, size_t i) {
  const std::string& label = p.series[i].label;
  return label.empty() ? "series " + std::to_string(i) : label;
}

std::string SeriesName(const LinePlot& p, size_t i) {
  return "series[" + std::to_string(i) + "] (\"" + SeriesLabel(p, i) + "\")";
}

bool IsLowerBound(const LineSeries& s, size_t k) {
  return k < s.lower_bound.size() && s.lower_bound[k];
}

// ---------------------------------------------------------------------------------------
// Layout.

double HeaderHeight(const LinePlot& p) {
  return p.title.empty() ? kHeaderWithoutTitle : kHeaderWithTitle;
}

struct Extent {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  void Include(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
};

// The visible window [*min, *max] of an axis `pixels` long and its scale (px per unit).
void FitAxis(Extent e, double pixels, double* min, double* max, double* scale) {
  if (!(e.lo <= e.hi)) {
    *min = 0.0;
    *max = 1.0;
  } else {
    if (e.hi == e.lo) {
      const double half = e.lo != 0.0 ? 0.1 * std::abs(e.lo) : 0.5;
      e.lo -= half;
      e.hi += half;
    }
    const double margin = kDataMarginFraction * (e.hi - e.lo);
    *min = e.lo - margin;
    *max = e.hi + margin;
  }
  *scale = pixels / (*max - *min);
}

bool Usable(const LinePlotTransform& t) {
  const double values[] = {t.x_scale, t.y_scale, t.x_min, t.x_max, t.y_min, t.y_max};
  return std::all_of(std::begin(values), std::end(values),
                     [](double v) { return std::isfinite(v); }) &&
         t.x_scale > 0.0 && t.y_scale > 0.0 && t.x_max > t.x_min && t.y_max > t.y_min;
}

// ---------------------------------------------------------------------------------------
// Arguments.

bool ValidateSize(const std::string& name, int value, std::string* error) {
  if (value < kMinSize || value > kMaxSize) {
    return Fail(error, name + " = " + std::to_string(value) + " is outside [" +
                           std::to_string(kMinSize) + ", " + std::to_string(kMaxSize) + "]");
  }
  return true;
}

bool ValidatePlot(const LinePlot& p, int width, int height, std::string* error) {
  if (!ValidateSize("width", width, error) || !ValidateSize("height", height, error)) return false;
  if (p.series.empty()) return Fail(error, "the line plot is empty: it has no series");
  for (size_t i = 0; i < p.series.size(); ++i) {
    const LineSeries& s = p.series[i];
    const std::string name = SeriesName(p, i);
    if (s.x.size() != s.y.size()) {
      return Fail(error, name + ": size mismatch, x has " + std::to_string(s.x.size()) +
                             " values but y has " + std::to_string(s.y.size()));
    }
    if (!s.lower_bound.empty() && s.lower_bound.size() != s.x.size()) {
      return Fail(error, name + ": size mismatch, lower_bound has " +
                             std::to_string(s.lower_bound.size()) + " values but x has " +
                             std::to_string(s.x.size()) + " (leave it empty for none)");
    }
    bool any_y = false;
    for (size_t k = 0; k < s.x.size(); ++k) {
      if (!std::isfinite(s.x[k])) {
        return Fail(error,
                    name + ": x[" + std::to_string(k) + "] = " + Num(s.x[k]) + " is not finite");
      }
      if (std::isinf(s.y[k])) {
        return Fail(error, name + ": y[" + std::to_string(k) + "] = " + Num(s.y[k]) +
                               " is not finite (NaN marks a missing point)");
      }
      any_y = any_y || std::isfinite(s.y[k]);
    }
    if (!any_y) {
      return Fail(error, name + ": no finite y (all " + std::to_string(s.y.size()) +
                             " points are NaN, i.e. missing)");
    }
  }
  for (size_t j = 0; j < p.horizontal_lines.size(); ++j) {
    const auto& [label, value] = p.horizontal_lines[j];
    if (!std::isfinite(value)) {
      return Fail(error, "horizontal_lines[" + std::to_string(j) + "] (\"" + label +
                             "\") = " + Num(value) + " is not finite");
    }
  }
  const LinePlotTransform t = ComputeLinePlotTransform(p, width, height);
  if (!Usable(t)) {
    return Fail(error, "the data are too wide to plot: x from " + Num(t.x_min) + " to " +
                           Num(t.x_max) + ", y from " + Num(t.y_min) + " to " + Num(t.y_max));
  }
  return true;
}

// ---------------------------------------------------------------------------------------
// Drawing.

void AddTriangle(cairo_t* cr, const Eigen::Vector2d& c, double scale) {
  const double h = scale * kTriangleHeight, half_w = scale * kTriangleHalfWidth;
  cairo_move_to(cr, c.x(), c.y() - 2.0 * h / 3.0);  // tip, up
  cairo_line_to(cr, c.x() + half_w, c.y() + h / 3.0);
  cairo_line_to(cr, c.x() - half_w, c.y() + h / 3.0);
  cairo_close_path(cr);
}

// The lower-bound marker: white inside (hiding the line under it), outlined in `colour`.
void DrawOpenTriangle(cairo_t* cr, const Eigen::Vector2d& c, const Rgb& colour) {
  cairo_new_path(cr);
  AddTriangle(cr, c, 1.0);
  cairo_set_source_rgb(cr, 1.0, 1.0, 1.0);
  cairo_fill_preserve(cr);
  SetColour(cr, colour);
  cairo_set_line_width(cr, kTriangleLine);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_MITER);
  cairo_stroke(cr);
}

void DrawDot(cairo_t* cr, const Eigen::Vector2d& c, const Rgb& colour) {
  cairo_new_path(cr);
  cairo_arc(cr, c.x(), c.y(), kDotRadius, 0.0, 2.0 * std::numbers::pi);
  SetColour(cr, colour);
  cairo_fill(cr);
}

// Where a reference line's label goes (its centre, font set): above the line's right end,
// else its left end, else below them (and not outside the plot), whichever covers the fewest
// `samples` of the data (px; the first wins ties).
Eigen::Vector2d ReferenceLabelCentre(cairo_t* cr, const std::string& label, double py,
                                     const LinePlotTransform& t,
                                     const std::vector<Eigen::Vector2d>& samples) {
  constexpr double kInset = 8.0, kClear = 4.0, kSlack = 6.0;
  SetFont(cr, 12.0);
  const TextSize s = MeasureText(cr, label);
  const double half_w = 0.5 * s.width, half_h = 0.5 * (s.ascent + s.descent);
  const double right = t.plot_left + t.plot_width - kInset - half_w;
  const double left = t.plot_left + kInset + half_w;
  const double above = py - kClear - half_h, below = py + kClear + half_h;
  const bool above_fits = above - half_h >= t.plot_top + 2.0;
  const bool below_fits = below + half_h <= t.plot_top + t.plot_height - 2.0;
  std::vector<Eigen::Vector2d> places;
  if (above_fits || !below_fits) places.insert(places.end(), {{right, above}, {left, above}});
  if (below_fits) places.insert(places.end(), {{right, below}, {left, below}});
  Eigen::Vector2d best = places.front();
  size_t fewest = std::numeric_limits<size_t>::max();
  for (const Eigen::Vector2d& c : places) {
    const size_t count = static_cast<size_t>(
        std::count_if(samples.begin(), samples.end(), [&](const Eigen::Vector2d& q) {
          return std::abs(q.x() - c.x()) < half_w + kSlack &&
                 std::abs(q.y() - c.y()) < half_h + kSlack;
        }));
    if (count < fewest) {
      fewest = count;
      best = c;
    }
  }
  return best;
}

struct LegendEntry {
  std::string text;
  int series;  // -1: the lower-bound marker
};

void DrawLegend(cairo_t* cr, const LinePlot& p, const LinePlotTransform& t,
                const std::vector<Eigen::Vector2d>& samples) {
  std::vector<LegendEntry> entries;
  bool any_bound = false;
  for (size_t i = 0; i < p.series.size(); ++i) {
    entries.push_back({SeriesLabel(p, i), static_cast<int>(i)});
    const LineSeries& s = p.series[i];
    for (size_t k = 0; k < s.y.size(); ++k) any_bound |= IsLowerBound(s, k) && !std::isnan(s.y[k]);
  }
  if (any_bound) entries.push_back({kLowerBoundText, -1});
  std::vector<std::string> texts;
  for (const LegendEntry& e : entries) texts.push_back(e.text);
  const Eigen::Vector2d size = LegendBoxSize(cr, texts);
  if (size.x() + 20.0 > t.plot_width || size.y() + 20.0 > t.plot_height) return;  // no room
  const Eigen::Vector2d origin = ChooseLegendOrigin(t, size.x(), size.y(), samples);
  DrawLegendBox(cr, origin, size, texts,
                [&entries](cairo_t* c, size_t row, double x0, double x1, double cy) {
                  const double xm = 0.5 * (x0 + x1);
                  if (entries[row].series < 0) {
                    DrawOpenTriangle(c, {xm, cy + 1.0}, kSwatchGrey);
                    return;
                  }
                  const Rgb colour = VehicleColour(entries[row].series);
                  SetColour(c, colour);
                  cairo_set_line_width(c, kLineWidth);
                  cairo_move_to(c, x0, cy);
                  cairo_line_to(c, x1, cy);
                  cairo_stroke(c);
                  DrawDot(c, {xm, cy}, colour);
                });
}

void DrawPlot(cairo_t* cr, const LinePlot& p, int width, int height) {
  const LinePlotTransform t = ComputeLinePlotTransform(p, width, height);
  cairo_set_source_rgb(cr, 1.0, 1.0, 1.0);
  cairo_paint(cr);
  if (!p.title.empty()) {
    cairo_set_source_rgb(cr, 0.0, 0.0, 0.0);
    SetFont(cr, 18.0, true);
    CenteredText(cr, p.title, 0.5 * width, 24.0, false);
  }
  DrawAxes(cr, t, p.x_label, p.y_label);

  cairo_save(cr);
  cairo_rectangle(cr, t.plot_left, t.plot_top, t.plot_width, t.plot_height);
  cairo_clip(cr);
  std::vector<Eigen::Vector2d> samples;  // what the legend should not cover, px
  std::vector<Eigen::Vector2d> data;     // of it, the series' lines and markers
  // Reference lines, underneath the data.
  std::vector<double> reference_py;
  {
    const double dash[] = {6.0, 4.0};
    cairo_save(cr);
    cairo_set_dash(cr, dash, 2, 0.0);
    cairo_set_line_width(cr, 1.5);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
    SetColour(cr, kReferenceGrey);
    const double left = t.plot_left, right = t.plot_left + t.plot_width;
    for (const auto& line : p.horizontal_lines) {
      const double py = t.ToPixel({t.x_min, line.second}).y();
      reference_py.push_back(py);
      cairo_new_path(cr);
      cairo_move_to(cr, left, py);
      cairo_line_to(cr, right, py);
      cairo_stroke(cr);
      AppendPixelSegmentSamples({left, py}, {right, py}, &samples);
    }
    cairo_restore(cr);
  }
  // Lines, lifting the pen at missing points.
  cairo_set_line_width(cr, kLineWidth);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  for (size_t i = 0; i < p.series.size(); ++i) {
    const LineSeries& s = p.series[i];
    cairo_new_path(cr);
    bool pen_down = false;
    Eigen::Vector2d last = Eigen::Vector2d::Zero();
    for (size_t k = 0; k < s.x.size(); ++k) {
      if (std::isnan(s.y[k])) {
        pen_down = false;
        continue;
      }
      const Eigen::Vector2d q = t.ToPixel({s.x[k], s.y[k]});
      if (pen_down) {
        cairo_line_to(cr, q.x(), q.y());
        AppendPixelSegmentSamples(last, q, &data);
      } else {
        cairo_move_to(cr, q.x(), q.y());
        data.push_back(q);
        pen_down = true;
      }
      last = q;
    }
    SetColour(cr, VehicleColour(static_cast<int>(i)));
    cairo_stroke(cr);
  }
  // Markers over every line.
  for (size_t i = 0; i < p.series.size(); ++i) {
    const LineSeries& s = p.series[i];
    const Rgb colour = VehicleColour(static_cast<int>(i));
    for (size_t k = 0; k < s.x.size(); ++k) {
      if (std::isnan(s.y[k])) continue;
      const Eigen::Vector2d q = t.ToPixel({s.x[k], s.y[k]});
      if (IsLowerBound(s, k)) {
        DrawOpenTriangle(cr, q, colour);
      } else {
        DrawDot(cr, q, colour);
      }
    }
  }
  samples.insert(samples.end(), data.begin(), data.end());
  // Reference labels, over the data with a halo.
  for (size_t j = 0; j < p.horizontal_lines.size(); ++j) {
    const std::string& label = p.horizontal_lines[j].first;
    if (label.empty()) continue;
    const Eigen::Vector2d c = ReferenceLabelCentre(cr, label, reference_py[j], t, data);
    SetColour(cr, kReferenceText);
    CenteredText(cr, label, c.x(), c.y(), true);
    const TextSize s = MeasureText(cr, label);
    for (double dx : {-0.5, -0.25, 0.0, 0.25, 0.5}) {
      for (double dy : {-0.5, 0.0, 0.5}) {
        samples.emplace_back(c.x() + dx * s.width, c.y() + dy * (s.ascent + s.descent));
      }
    }
  }
  DrawLegend(cr, p, t, samples);
  cairo_restore(cr);
}

}  // namespace

LinePlotTransform ComputeLinePlotTransform(const LinePlot& plot, int width, int height) {
  LinePlotTransform t;
  const double header = HeaderHeight(plot);
  t.plot_left = kMarginLeft;
  t.plot_top = header;
  t.plot_width = std::max(1.0, width - kMarginLeft - kMarginRight);
  t.plot_height = std::max(1.0, height - header - kMarginBottom);
  Extent x, y;
  for (const LineSeries& s : plot.series) {
    const size_t n = std::min(s.x.size(), s.y.size());
    for (size_t k = 0; k < n; ++k) {
      if (!std::isfinite(s.x[k]) || !std::isfinite(s.y[k])) continue;
      x.Include(s.x[k]);
      y.Include(s.y[k]);
    }
  }
  for (const auto& line : plot.horizontal_lines) y.Include(line.second);
  FitAxis(x, t.plot_width, &t.x_min, &t.x_max, &t.x_scale);
  FitAxis(y, t.plot_height, &t.y_min, &t.y_max, &t.y_scale);
  return t;
}

bool WriteLinePlot(const LinePlot& plot, const std::string& svg_path, const std::string& png_path,
                   std::string* error, int width, int height) {
  if (!ValidatePlot(plot, width, height, error)) return false;
  return viz_internal::WriteSvgAndPng(
      width, height, [&](cairo_t* cr) { DrawPlot(cr, plot, width, height); }, svg_path, png_path,
      error);
}

}  // namespace fleetrhc
