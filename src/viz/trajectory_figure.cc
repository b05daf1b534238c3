#include "fleetrhc/viz/trajectory_figure.h"

#include <cairo.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "viz/figure_common.h"

namespace fleetrhc {
namespace {

using viz_internal::AddPolyline;
using viz_internal::AppendSegmentSamples;
using viz_internal::Bounds;
using viz_internal::CenteredText;
using viz_internal::ChooseLegendOrigin;
using viz_internal::DrawArrow;
using viz_internal::DrawAxes;
using viz_internal::Finite;
using viz_internal::FitTransform;
using viz_internal::kDataMarginFraction;
using viz_internal::kMarginBottom;
using viz_internal::kMarginLeft;
using viz_internal::kMarginRight;
using viz_internal::kRed;
using viz_internal::MeasureText;
using viz_internal::Rgb;
using viz_internal::SetColour;
using viz_internal::SetFont;
using viz_internal::TextSize;
using viz_internal::VehicleColour;

constexpr double kHeaderWithTitle = 74.0, kHeaderWithoutTitle = 24.0;

bool HasBinding(const TrajectoryFigure& f) {
  return f.binding_i >= 0 && f.binding_j >= 0 && Finite(f.binding_point_i) &&
         Finite(f.binding_point_j);
}

double HeaderHeight(const TrajectoryFigure& f) {
  return f.title.empty() && f.subtitle.empty() ? kHeaderWithoutTitle : kHeaderWithTitle;
}

std::string FormatMetres(double value) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.2f m", value);
  return buf;
}

void DrawVehicles(cairo_t* cr, const TrajectoryFigure& f, const FigureTransform& t) {
  // r/2 circles first, underneath everything.
  if (f.initial_separation_r > 0.0 && std::isfinite(f.initial_separation_r)) {
    const double dash[] = {5.0, 4.0};
    cairo_save(cr);
    cairo_set_dash(cr, dash, 2, 0.0);
    cairo_set_line_width(cr, 1.0);
    for (size_t i = 0; i < f.vehicles.size(); ++i) {
      if (f.vehicles[i].path.empty() || !Finite(f.vehicles[i].path[0])) continue;
      const Eigen::Vector2d c = t.ToPixel(f.vehicles[i].path[0]);
      cairo_new_sub_path(cr);
      cairo_arc(cr, c.x(), c.y(), 0.5 * f.initial_separation_r * t.scale, 0.0,
                2.0 * std::numbers::pi);
      SetColour(cr, VehicleColour(static_cast<int>(i)), 0.6);
      cairo_stroke(cr);
    }
    cairo_restore(cr);
  }
  // Paths and dots.
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  for (size_t i = 0; i < f.vehicles.size(); ++i) {
    const Rgb colour = VehicleColour(static_cast<int>(i));
    const std::vector<Eigen::Vector2d>& path = f.vehicles[i].path;
    cairo_set_line_width(cr, 1.6);
    SetColour(cr, colour, 0.85);
    AddPolyline(cr, path, t);
    cairo_stroke(cr);
    SetColour(cr, colour);
    for (const Eigen::Vector2d& p : path) {
      if (!Finite(p)) continue;
      const Eigen::Vector2d q = t.ToPixel(p);
      cairo_new_sub_path(cr);
      cairo_arc(cr, q.x(), q.y(), 2.4, 0.0, 2.0 * std::numbers::pi);
    }
    cairo_fill(cr);
  }
}

void DrawBinding(cairo_t* cr, const TrajectoryFigure& f, const FigureTransform& t) {
  const Eigen::Vector2d a = t.ToPixel(f.binding_point_i), b = t.ToPixel(f.binding_point_j);
  SetColour(cr, kRed);
  cairo_set_line_width(cr, 2.0);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_move_to(cr, a.x(), a.y());
  cairo_line_to(cr, b.x(), b.y());
  cairo_stroke(cr);
  cairo_set_line_width(cr, 1.6);
  for (const Eigen::Vector2d& p : {a, b}) {
    cairo_new_sub_path(cr);
    cairo_arc(cr, p.x(), p.y(), 7.0, 0.0, 2.0 * std::numbers::pi);
    cairo_stroke(cr);
  }
}

void DrawBindingLabel(cairo_t* cr, const TrajectoryFigure& f, const FigureTransform& t) {
  const Eigen::Vector2d a = t.ToPixel(f.binding_point_i), b = t.ToPixel(f.binding_point_j);
  const std::string text = FormatMetres(f.binding_distance);
  SetFont(cr, 14.0, true);
  const TextSize s = MeasureText(cr, text);
  // Beside the segment's midpoint, off its normal (or to the right if the points coincide),
  // far enough that the text box clears the segment and the circles.
  Eigen::Vector2d normal(1.0, 0.0);
  if ((b - a).norm() > 1e-6) normal = Eigen::Vector2d(-(b - a).y(), (b - a).x()).normalized();
  if (normal.x() < 0.0 || (normal.x() == 0.0 && normal.y() < 0.0)) normal = -normal;
  const double half_w = 0.5 * s.width + 4.0, half_h = 0.5 * (s.ascent + s.descent) + 2.0;
  const double reach = std::abs(normal.x()) * half_w + std::abs(normal.y()) * half_h;
  const double clear = (b - a).norm() > 14.0 ? 6.0 : 10.0;
  const Eigen::Vector2d c = 0.5 * (a + b) + normal * (reach + clear);
  cairo_set_source_rgba(cr, 1.0, 1.0, 1.0, 0.85);
  cairo_rectangle(cr, c.x() - half_w, c.y() - half_h, 2.0 * half_w, 2.0 * half_h);
  cairo_fill(cr);
  SetColour(cr, kRed);
  CenteredText(cr, text, c.x(), c.y(), false);
}

void DrawStarts(cairo_t* cr, const TrajectoryFigure& f, const FigureTransform& t) {
  for (size_t i = 0; i < f.vehicles.size(); ++i) {
    const FigureVehicle& v = f.vehicles[i];
    if (v.path.empty() || !Finite(v.path[0])) continue;
    const double heading = std::isfinite(v.heading) ? v.heading : 0.0;
    DrawArrow(cr, t.ToPixel(v.path[0]), heading, VehicleColour(static_cast<int>(i)));
  }
  SetFont(cr, 13.0, true);
  for (size_t i = 0; i < f.vehicles.size(); ++i) {
    const FigureVehicle& v = f.vehicles[i];
    if (v.path.empty() || !Finite(v.path[0]) || v.label.empty()) continue;
    const double heading = std::isfinite(v.heading) ? v.heading : 0.0;
    // Behind the arrow, where the path does not go.
    const Eigen::Vector2d back(-std::cos(heading), std::sin(heading));
    const TextSize s = MeasureText(cr, v.label);
    const double half_w = 0.5 * s.width, half_h = 0.5 * (s.ascent + s.descent);
    const double reach = std::abs(back.x()) * half_w + std::abs(back.y()) * half_h;
    const Eigen::Vector2d c = t.ToPixel(v.path[0]) + back * (12.0 + reach);
    SetColour(cr, VehicleColour(static_cast<int>(i)));
    CenteredText(cr, v.label, c.x(), c.y(), true);
  }
}

void DrawLegend(cairo_t* cr, const TrajectoryFigure& f, const FigureTransform& t) {
  struct Entry {
    std::string text;
    int kind;  // 0: vehicle, 1: binding, 2: r/2 circle
    int vehicle;
  };
  std::vector<Entry> entries;
  for (size_t i = 0; i < f.vehicles.size(); ++i) {
    const std::string& label = f.vehicles[i].label;
    entries.push_back(
        {label.empty() ? "vehicle " + std::to_string(i) : label, 0, static_cast<int>(i)});
  }
  if (HasBinding(f)) {
    entries.push_back({"closest approach, " + FormatMetres(f.binding_distance), 1, -1});
  }
  if (f.initial_separation_r > 0.0 && std::isfinite(f.initial_separation_r)) {
    entries.push_back(
        {"r/2 = " + FormatMetres(0.5 * f.initial_separation_r) + " around start", 2, -1});
  }
  if (entries.empty()) return;
  SetFont(cr, 13.0);
  constexpr double kRow = 20.0, kPad = 8.0, kSwatch = 26.0, kGap = 8.0;
  double text_w = 0.0;
  for (const Entry& e : entries) text_w = std::max(text_w, MeasureText(cr, e.text).width);
  const double w = 2.0 * kPad + kSwatch + kGap + text_w;
  const double h = 2.0 * kPad + kRow * static_cast<double>(entries.size());
  // The place covering the least drawing: paths sampled every few pixels and the binding
  // segment.
  std::vector<Eigen::Vector2d> samples;
  for (const FigureVehicle& v : f.vehicles) {
    for (size_t k = 0; k < v.path.size(); ++k) {
      if (!Finite(v.path[k])) continue;
      if (k + 1 < v.path.size() && Finite(v.path[k + 1])) {
        AppendSegmentSamples(t, v.path[k], v.path[k + 1], &samples);
      } else {
        samples.push_back(t.ToPixel(v.path[k]));
      }
    }
  }
  if (HasBinding(f)) AppendSegmentSamples(t, f.binding_point_i, f.binding_point_j, &samples);
  const Eigen::Vector2d origin = ChooseLegendOrigin(t, w, h, samples);
  cairo_rectangle(cr, std::round(origin.x()) + 0.5, std::round(origin.y()) + 0.5, std::round(w),
                  std::round(h));
  cairo_set_source_rgba(cr, 1.0, 1.0, 1.0, 0.92);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
  cairo_set_line_width(cr, 1.0);
  cairo_stroke(cr);
  for (size_t r = 0; r < entries.size(); ++r) {
    const Entry& e = entries[r];
    const double cy = origin.y() + kPad + kRow * (static_cast<double>(r) + 0.5);
    const double x0 = origin.x() + kPad, x1 = x0 + kSwatch, xm = 0.5 * (x0 + x1);
    cairo_set_line_width(cr, e.kind == 1 ? 2.0 : 1.6);
    if (e.kind == 0) {
      const Rgb colour = VehicleColour(e.vehicle);
      SetColour(cr, colour, 0.85);
      cairo_move_to(cr, x0, cy);
      cairo_line_to(cr, x1, cy);
      cairo_stroke(cr);
      SetColour(cr, colour);
      for (double x : {x0 + 3.0, xm, x1 - 3.0}) {
        cairo_new_sub_path(cr);
        cairo_arc(cr, x, cy, 2.4, 0.0, 2.0 * std::numbers::pi);
      }
      cairo_fill(cr);
    } else if (e.kind == 1) {
      SetColour(cr, kRed);
      cairo_move_to(cr, x0 + 4.0, cy);
      cairo_line_to(cr, x1 - 4.0, cy);
      cairo_stroke(cr);
      cairo_set_line_width(cr, 1.4);
      for (double x : {x0 + 4.0, x1 - 4.0}) {
        cairo_new_sub_path(cr);
        cairo_arc(cr, x, cy, 4.0, 0.0, 2.0 * std::numbers::pi);
        cairo_stroke(cr);
      }
    } else {
      const double dash[] = {5.0, 4.0};
      cairo_save(cr);
      cairo_set_dash(cr, dash, 2, 0.0);
      cairo_set_line_width(cr, 1.0);
      cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
      cairo_move_to(cr, x0, cy);
      cairo_line_to(cr, x1, cy);
      cairo_stroke(cr);
      cairo_restore(cr);
    }
    cairo_set_source_rgb(cr, 0.0, 0.0, 0.0);
    const TextSize s = MeasureText(cr, e.text);
    cairo_move_to(cr, x1 + kGap, cy + 0.5 * (s.ascent - s.descent));
    cairo_show_text(cr, e.text.c_str());
  }
}

void DrawFigure(cairo_t* cr, const TrajectoryFigure& f, int width, int height) {
  const FigureTransform t = ComputeTransform(f, width, height);
  cairo_set_source_rgb(cr, 1.0, 1.0, 1.0);
  cairo_paint(cr);
  if (!f.title.empty()) {
    cairo_set_source_rgb(cr, 0.0, 0.0, 0.0);
    SetFont(cr, 20.0, true);
    CenteredText(cr, f.title, 0.5 * width, 26.0, false);
  }
  if (!f.subtitle.empty()) {
    cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
    SetFont(cr, 14.0);
    CenteredText(cr, f.subtitle, 0.5 * width, f.title.empty() ? 30.0 : 52.0, false);
  }
  DrawAxes(cr, t);
  cairo_save(cr);
  cairo_rectangle(cr, t.plot_left, t.plot_top, t.plot_width, t.plot_height);
  cairo_clip(cr);
  DrawVehicles(cr, f, t);
  const bool binding = HasBinding(f);
  if (binding) DrawBinding(cr, f, t);
  DrawStarts(cr, f, t);
  if (binding) DrawBindingLabel(cr, f, t);
  DrawLegend(cr, f, t);
  cairo_restore(cr);
}

// Heading at step 0: the model's angle state, else its velocity, else the first move.
double InitialHeading(const FleetTrajectory& t, int i, const std::vector<Eigen::Vector2d>& path) {
  const std::vector<std::string> names = t.fleet().model(i).StateNames();
  const Eigen::Map<const Eigen::VectorXd> x = t.State(i, 0);
  int vx = -1, vy = -1;
  for (size_t r = 0; r < names.size() && static_cast<Eigen::Index>(r) < x.size(); ++r) {
    if (names[r] == "theta" || names[r] == "psi") return x(static_cast<Eigen::Index>(r));
    if (names[r] == "vx") vx = static_cast<int>(r);
    if (names[r] == "vy") vy = static_cast<int>(r);
  }
  if (vx >= 0 && vy >= 0 && (x(vx) != 0.0 || x(vy) != 0.0)) return std::atan2(x(vy), x(vx));
  for (size_t k = 1; k < path.size(); ++k) {
    const Eigen::Vector2d d = path[k] - path[0];
    if (d.norm() > 0.0) return std::atan2(d.y(), d.x());
  }
  return 0.0;
}

Eigen::Vector2d Position2d(const FleetTrajectory& t, int i, int k) {
  return {t.Position(i, k, 0), t.Position(i, k, 1)};
}

}  // namespace

TrajectoryFigure MakeTrajectoryFigure(const FleetTrajectory& trajectory, int last_step,
                                      const SeparationSummary& binding, SeparationKind kind) {
  if (last_step < 0 || last_step > trajectory.steps()) {
    throw std::invalid_argument("MakeTrajectoryFigure: last_step " + std::to_string(last_step) +
                                " outside 0.." + std::to_string(trajectory.steps()));
  }
  const int nv = trajectory.fleet().size();
  TrajectoryFigure figure;
  for (int i = 0; i < nv; ++i) {
    FigureVehicle v;
    v.label = "vehicle " + std::to_string(i);
    for (int k = 0; k <= last_step; ++k) v.path.push_back(Position2d(trajectory, i, k));
    v.heading = InitialHeading(trajectory, i, v.path);
    figure.vehicles.push_back(std::move(v));
  }
  const int bi = binding.vehicle_i, bj = binding.vehicle_j, k = binding.step;
  if (bi < 0 || bj < 0 || k < 0) return figure;  // no pair (e.g. a single vehicle)
  const int last_binding_step = kind == SeparationKind::kGrid ? last_step : last_step - 1;
  if (bi >= nv || bj >= nv || k > last_binding_step) {
    throw std::invalid_argument("MakeTrajectoryFigure: binding pair (" + std::to_string(bi) + ", " +
                                std::to_string(bj) + ") at step " + std::to_string(k) +
                                " outside the fleet or steps");
  }
  figure.binding_i = bi;
  figure.binding_j = bj;
  if (kind == SeparationKind::kGrid) {
    figure.binding_point_i = Position2d(trajectory, bi, k);
    figure.binding_point_j = Position2d(trajectory, bj, k);
  } else {
    const double s = binding.segment_parameter;
    figure.binding_point_i =
        (1.0 - s) * Position2d(trajectory, bi, k) + s * Position2d(trajectory, bi, k + 1);
    figure.binding_point_j =
        (1.0 - s) * Position2d(trajectory, bj, k) + s * Position2d(trajectory, bj, k + 1);
  }
  figure.binding_distance = std::sqrt(binding.distance_squared);
  const double step_s = trajectory.grid().step();
  const double when = kind == SeparationKind::kGrid ? k : k + binding.segment_parameter;
  char buf[160];
  std::snprintf(buf, sizeof(buf), "min distance %.2f m (%s) at t = %.2f s", figure.binding_distance,
                ToString(kind).c_str(), when * step_s);
  figure.subtitle = buf;
  return figure;
}

FigureTransform ComputeTransform(const TrajectoryFigure& f, int width, int height) {
  FigureTransform t;
  const double header = HeaderHeight(f);
  t.plot_left = kMarginLeft;
  t.plot_top = header;
  t.plot_width = std::max(1.0, width - kMarginLeft - kMarginRight);
  t.plot_height = std::max(1.0, height - header - kMarginBottom);
  Bounds b;
  const double half_r = f.initial_separation_r > 0.0 && std::isfinite(f.initial_separation_r)
                            ? 0.5 * f.initial_separation_r
                            : 0.0;
  for (const FigureVehicle& v : f.vehicles) {
    for (size_t k = 0; k < v.path.size(); ++k) b.Include(v.path[k], k == 0 ? half_r : 0.0);
  }
  if (HasBinding(f)) {
    b.Include(f.binding_point_i);
    b.Include(f.binding_point_j);
  }
  FitTransform(b, kDataMarginFraction, &t);
  return t;
}

bool WriteFigure(const TrajectoryFigure& figure, const std::string& svg_path,
                 const std::string& png_path, std::string* error) {
  return viz_internal::WriteSvgAndPng(
      kFigureWidth, kFigureHeight,
      [&figure](cairo_t* cr) { DrawFigure(cr, figure, kFigureWidth, kFigureHeight); }, svg_path,
      png_path, error);
}

}  // namespace fleetrhc
