#include "fleetrhc/viz/fleet_snapshot.h"

#include <cairo.h>
#include <fcntl.h>
#include <gif_lib.h>
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "fleetrhc/common/output_file.h"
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
using viz_internal::Fail;
using viz_internal::Finite;
using viz_internal::FitTransform;
using viz_internal::kDataMarginFraction;
using viz_internal::kMarginBottom;
using viz_internal::kMarginLeft;
using viz_internal::kMarginRight;
using viz_internal::MeasureText;
using viz_internal::Num;
using viz_internal::Rgb;
using viz_internal::SetColour;
using viz_internal::SetFont;
using viz_internal::TextSize;
using viz_internal::VehicleColour;

constexpr double kPi = std::numbers::pi;
constexpr double kHeader = 48.0;  // px: one line, "title — t = 14.0 s"
constexpr int kMinSize = 16, kMaxSize = 4096;
constexpr double kMaxFrames = 20000;
constexpr Rgb kSwatchGrey = {0.35, 0.35, 0.35};

// ---------------------------------------------------------------------------------------
// Arguments.

bool ValidateTrace(const RunTrace& tr, std::string* error) {
  const size_t n = tr.names.size(), m = tr.times.size();
  if (n == 0) return Fail(error, "trace.names is empty: the run needs at least one vehicle");
  if (m == 0) return Fail(error, "trace.times is empty: the run needs at least one sample");
  for (size_t s = 0; s < m; ++s) {
    if (!std::isfinite(tr.times[s])) {
      return Fail(
          error, "trace.times[" + std::to_string(s) + "] = " + Num(tr.times[s]) + " is not finite");
    }
    if (s > 0 && !(tr.times[s] > tr.times[s - 1])) {
      return Fail(error, "trace.times must be strictly ascending: times[" + std::to_string(s) +
                             "] = " + Num(tr.times[s]) + " after " + Num(tr.times[s - 1]));
    }
  }
  const auto per_vehicle = [&](const char* field, size_t vehicles, auto samples_of) {
    if (vehicles != n) {
      return Fail(error, std::string("trace.") + field + " has " + std::to_string(vehicles) +
                             " vehicles but trace.names has " + std::to_string(n));
    }
    for (size_t i = 0; i < n; ++i) {
      if (samples_of(i) != m) {
        return Fail(error, std::string("trace.") + field + "[" + std::to_string(i) + "] has " +
                               std::to_string(samples_of(i)) + " samples but trace.times has " +
                               std::to_string(m));
      }
    }
    return true;
  };
  if (!per_vehicle("positions", tr.positions.size(),
                   [&](size_t i) { return tr.positions[i].size(); }) ||
      !per_vehicle("headings", tr.headings.size(),
                   [&](size_t i) { return tr.headings[i].size(); }) ||
      !per_vehicle("roles", tr.roles.size(), [&](size_t i) { return tr.roles[i].size(); })) {
    return false;
  }
  for (size_t i = 0; i < n; ++i) {
    for (size_t s = 0; s < m; ++s) {
      const int role = static_cast<int>(tr.roles[i][s]);
      if (role < 0 || role > static_cast<int>(VehicleRole::kManual)) {
        return Fail(error, "trace.roles[" + std::to_string(i) + "][" + std::to_string(s) +
                               "] = " + std::to_string(role) + " is not a VehicleRole");
      }
    }
  }
  if (tr.plans.size() != tr.plan_times.size()) {
    return Fail(error, "trace.plans has " + std::to_string(tr.plans.size()) +
                           " entries but trace.plan_times has " +
                           std::to_string(tr.plan_times.size()));
  }
  for (size_t k = 0; k < tr.plans.size(); ++k) {
    if (!std::isfinite(tr.plan_times[k]) || (k > 0 && tr.plan_times[k] < tr.plan_times[k - 1])) {
      return Fail(error, "trace.plan_times must be finite and ascending: plan_times[" +
                             std::to_string(k) + "] = " + Num(tr.plan_times[k]));
    }
    if (tr.plans[k].size() != n) {
      return Fail(error, "trace.plans[" + std::to_string(k) + "] has " +
                             std::to_string(tr.plans[k].size()) + " vehicles but trace.names has " +
                             std::to_string(n) + " (leave a vehicle's plan empty instead)");
    }
  }
  const auto circle = [&](const char* name, const std::optional<Eigen::Vector2d>& centre,
                          double radius) {
    const std::string field = std::string("trace.") + name;
    if (!std::isfinite(radius) || radius < 0.0) {
      return Fail(error, field + "_radius = " + Num(radius) + " must be finite and >= 0");
    }
    if (radius > 0.0 && !centre.has_value()) {
      return Fail(error, field + "_radius > 0 needs " + field + "_center");
    }
    if (centre.has_value() && !Finite(*centre)) {
      return Fail(error, field + "_center is not finite");
    }
    return true;
  };
  if (!circle("circle", tr.circle_center, tr.circle_radius) ||
      !circle("terminal_set", tr.terminal_set_center, tr.terminal_set_radius)) {
    return false;
  }
  if (!std::isfinite(tr.rho_min) || tr.rho_min < 0.0) {
    return Fail(error, "trace.rho_min = " + Num(tr.rho_min) + " must be finite and >= 0");
  }
  return true;
}

bool ValidateSize(const std::string& name, int value, std::string* error) {
  if (value < kMinSize || value > kMaxSize) {
    return Fail(error, name + " = " + std::to_string(value) + " is outside [" +
                           std::to_string(kMinSize) + ", " + std::to_string(kMaxSize) + "]");
  }
  return true;
}

bool ValidView(const std::optional<Eigen::Vector4d>& view) {
  return view.has_value() && view->allFinite() && (*view)(0) < (*view)(1) &&
         (*view)(2) < (*view)(3);
}

// trail_s and view of `o`, whose fields are called prefix + name in messages.
bool ValidateFrameOptions(const SnapshotOptions& o, const std::string& prefix, std::string* error) {
  if (std::isnan(o.trail_s)) return Fail(error, prefix + "trail_s is NaN");
  if (o.view.has_value() && !ValidView(o.view)) {
    return Fail(error, prefix + "view must be finite with x_min < x_max and y_min < y_max (got " +
                           Num((*o.view)(0)) + ", " + Num((*o.view)(1)) + ", " + Num((*o.view)(2)) +
                           ", " + Num((*o.view)(3)) + ")");
  }
  return true;
}

// ---------------------------------------------------------------------------------------
// The run at time t.

// Index of the last sample at or before t (0 before the run).
size_t SampleIndex(const std::vector<double>& times, double t) {
  const auto it = std::upper_bound(times.begin(), times.end(), t);
  return it == times.begin() ? 0 : static_cast<size_t>(it - times.begin()) - 1;
}

struct VehicleAt {
  Eigen::Vector2d position;  // non-finite: not drawn
  double heading;
  VehicleRole role;
};

// Vehicle i at time t (inside the run): position linear between samples, heading along the
// shorter way round, role of the last sample at or before t.
VehicleAt At(const RunTrace& tr, size_t i, double t) {
  const size_t s = SampleIndex(tr.times, t);
  const std::vector<Eigen::Vector2d>& p = tr.positions[i];
  const std::vector<double>& h = tr.headings[i];
  VehicleAt v{p[s], h[s], tr.roles[i][s]};
  if (s + 1 < tr.times.size() && t > tr.times[s]) {
    const double u = (t - tr.times[s]) / (tr.times[s + 1] - tr.times[s]);
    v.position = p[s] + u * (p[s + 1] - p[s]);
    if (std::isfinite(h[s]) && std::isfinite(h[s + 1])) {
      v.heading = h[s] + u * std::remainder(h[s + 1] - h[s], 2.0 * kPi);
    } else if (!std::isfinite(h[s])) {
      v.heading = h[s + 1];
    }
  }
  if (!std::isfinite(v.heading)) v.heading = 0.0;
  return v;
}

// ---------------------------------------------------------------------------------------
// Drawing.

// Dashes {on, off, ...} of a trail by role: solid, dotted (lighter), dash-dot.
void SetTrailStyle(cairo_t* cr, VehicleRole role, const Rgb& colour) {
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  switch (role) {
    case VehicleRole::kMember:
      cairo_set_dash(cr, nullptr, 0, 0.0);
      cairo_set_line_width(cr, 2.0);
      SetColour(cr, colour, 0.9);
      break;
    case VehicleRole::kOutsider: {
      const double dots[] = {0.1, 5.5};
      cairo_set_dash(cr, dots, 2, 0.0);
      cairo_set_line_width(cr, 2.4);
      SetColour(cr, colour, 0.6);
      break;
    }
    case VehicleRole::kManual: {
      const double dash_dot[] = {8.0, 5.0, 0.1, 5.0};
      cairo_set_dash(cr, dash_dot, 4, 0.0);
      cairo_set_line_width(cr, 2.0);
      SetColour(cr, colour, 0.9);
      break;
    }
  }
}

// Short dashes for plans, long ones for the holding circle.
void SetPlanStyle(cairo_t* cr, const Rgb& colour) {
  const double dash[] = {4.0, 3.0};
  cairo_set_dash(cr, dash, 2, 0.0);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  cairo_set_line_width(cr, 1.3);
  SetColour(cr, colour, 0.55);
}

void SetHoldingCircleStyle(cairo_t* cr) {
  const double dash[] = {10.0, 5.0};
  cairo_set_dash(cr, dash, 2, 0.0);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  cairo_set_line_width(cr, 1.0);
  cairo_set_source_rgb(cr, 0.5, 0.5, 0.5);
}

void SetTerminalSetStyle(cairo_t* cr) {
  cairo_set_dash(cr, nullptr, 0, 0.0);
  cairo_set_line_width(cr, 1.0);
  cairo_set_source_rgb(cr, 0.72, 0.72, 0.72);
}

// The faint rho_min/2 disc (centre and radius in pixels).
void DrawDisc(cairo_t* cr, const Eigen::Vector2d& c, double radius, const Rgb& colour) {
  cairo_new_path(cr);
  cairo_arc(cr, c.x(), c.y(), radius, 0.0, 2.0 * kPi);
  SetColour(cr, colour, 0.10);
  cairo_fill_preserve(cr);
  cairo_set_dash(cr, nullptr, 0, 0.0);
  cairo_set_line_width(cr, 0.8);
  SetColour(cr, colour, 0.45);
  cairo_stroke(cr);
}

// Vehicle i's path over [t0, t]: the interpolated ends and the samples between, each segment
// styled by the role at its start; a run of equal roles is one stroke, so dashes flow.
void DrawTrail(cairo_t* cr, const RunTrace& tr, size_t i, double t0, double t,
               const FigureTransform& ft) {
  std::vector<Eigen::Vector2d> points;
  std::vector<VehicleRole> roles;
  const VehicleAt start = At(tr, i, t0), end = At(tr, i, t);
  points.push_back(start.position);
  roles.push_back(start.role);
  for (size_t s = SampleIndex(tr.times, t0) + 1; s < tr.times.size() && tr.times[s] < t; ++s) {
    points.push_back(tr.positions[i][s]);
    roles.push_back(tr.roles[i][s]);
  }
  points.push_back(end.position);
  const Rgb colour = VehicleColour(static_cast<int>(i));
  size_t first = 0;
  while (first + 1 < points.size()) {
    size_t last = first + 1;  // segments first .. last-1 share roles[first]
    while (last + 1 < points.size() && roles[last] == roles[first]) ++last;
    const std::vector<Eigen::Vector2d> run(points.begin() + static_cast<std::ptrdiff_t>(first),
                                           points.begin() + static_cast<std::ptrdiff_t>(last) + 1);
    cairo_new_path(cr);
    AddPolyline(cr, run, ft);
    SetTrailStyle(cr, roles[first], colour);
    cairo_stroke(cr);
    first = last;
  }
}

std::string RoleSuffix(VehicleRole role) {
  switch (role) {
    case VehicleRole::kMember:
      return "";
    case VehicleRole::kOutsider:
      return " (outsider)";
    case VehicleRole::kManual:
      return " (manual)";
  }
  return "";
}

enum class LegendKind { kMember, kOutsider, kManual, kPlan, kHoldingCircle, kTerminalSet, kDisc };
struct LegendEntry {
  std::string text;
  LegendKind kind;
};

// What depends on the run and the surface but not on t: computed once per surface, so every
// frame of an animation shares axes and legend.
struct Layout {
  FigureTransform transform;
  std::vector<LegendEntry> legend;
  Eigen::Vector2d legend_origin = Eigen::Vector2d::Zero();
  double legend_w = 0.0, legend_h = 0.0;
  double legend_scale = 1.0;  // of the sizes below, smaller in small plots
};
constexpr double kLegendFont = 13.0, kLegendRow = 20.0, kLegendPad = 8.0, kLegendSwatch = 26.0,
                 kLegendGap = 8.0;

bool HasCircle(const std::optional<Eigen::Vector2d>& centre, double radius) {
  return centre.has_value() && radius > 0.0;
}

Layout MakeLayout(cairo_t* cr, const RunTrace& tr, const SnapshotOptions& o) {
  Layout l;
  l.transform = ComputeSnapshotTransform(tr, o);
  const FigureTransform& t = l.transform;
  bool has[3] = {false, false, false};
  for (const std::vector<VehicleRole>& roles : tr.roles) {
    for (VehicleRole r : roles) has[static_cast<int>(r)] = true;
  }
  if (has[0]) l.legend.push_back({"member of the fleet", LegendKind::kMember});
  if (has[1]) l.legend.push_back({"outsider (own path)", LegendKind::kOutsider});
  if (has[2]) l.legend.push_back({"manual control", LegendKind::kManual});
  if (o.show_plan && !tr.plans.empty()) l.legend.push_back({"plan in force", LegendKind::kPlan});
  if (HasCircle(tr.circle_center, tr.circle_radius)) {
    l.legend.push_back(
        {"holding circle, r = " + Num(tr.circle_radius) + " m", LegendKind::kHoldingCircle});
  }
  if (HasCircle(tr.terminal_set_center, tr.terminal_set_radius)) {
    l.legend.push_back(
        {"terminal set S, r = " + Num(tr.terminal_set_radius) + " m", LegendKind::kTerminalSet});
  }
  if (tr.rho_min > 0.0) {
    l.legend.push_back({"\u03c1_min/2 = " + Num(0.5 * tr.rho_min) + " m", LegendKind::kDisc});
  }
  const double k = l.legend_scale =
      std::clamp(std::min(t.plot_width, t.plot_height) / 700.0, 0.75, 1.0);
  SetFont(cr, k * kLegendFont);
  double text_w = 0.0;
  for (const LegendEntry& e : l.legend) text_w = std::max(text_w, MeasureText(cr, e.text).width);
  l.legend_w = k * (2.0 * kLegendPad + kLegendSwatch + kLegendGap) + text_w;
  l.legend_h = k * (2.0 * kLegendPad + kLegendRow * static_cast<double>(l.legend.size()));
  if (l.legend_w + 20.0 > t.plot_width || l.legend_h + 20.0 > t.plot_height) {
    l.legend.clear();  // does not fit
    return l;
  }
  // Away from everywhere any vehicle goes during the run, and from the circles.
  std::vector<Eigen::Vector2d> samples;
  for (const std::vector<Eigen::Vector2d>& path : tr.positions) {
    for (size_t s = 0; s < path.size(); ++s) {
      if (!Finite(path[s])) continue;
      if (s + 1 < path.size() && Finite(path[s + 1])) {
        AppendSegmentSamples(t, path[s], path[s + 1], &samples);
      } else {
        samples.push_back(t.ToPixel(path[s]));
      }
    }
  }
  for (const auto& [centre, radius] : {std::pair{tr.circle_center, tr.circle_radius},
                                       std::pair{tr.terminal_set_center, tr.terminal_set_radius}}) {
    if (!HasCircle(centre, radius)) continue;
    for (int degree = 0; degree < 360; ++degree) {
      const double a = 2.0 * kPi * degree / 360.0;
      samples.push_back(t.ToPixel(*centre + radius * Eigen::Vector2d(std::cos(a), std::sin(a))));
    }
  }
  l.legend_origin = ChooseLegendOrigin(t, l.legend_w, l.legend_h, samples);
  return l;
}

void DrawLegend(cairo_t* cr, const Layout& l) {
  if (l.legend.empty()) return;
  const Eigen::Vector2d& o = l.legend_origin;
  cairo_set_dash(cr, nullptr, 0, 0.0);
  cairo_rectangle(cr, std::round(o.x()) + 0.5, std::round(o.y()) + 0.5, std::round(l.legend_w),
                  std::round(l.legend_h));
  cairo_set_source_rgba(cr, 1.0, 1.0, 1.0, 0.92);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
  cairo_set_line_width(cr, 1.0);
  cairo_stroke(cr);
  const double k = l.legend_scale;
  SetFont(cr, k * kLegendFont);
  for (size_t r = 0; r < l.legend.size(); ++r) {
    const LegendEntry& e = l.legend[r];
    const double cy = o.y() + k * (kLegendPad + kLegendRow * (static_cast<double>(r) + 0.5));
    const double x0 = o.x() + k * kLegendPad, x1 = x0 + k * kLegendSwatch;
    cairo_save(cr);
    cairo_new_path(cr);
    switch (e.kind) {
      case LegendKind::kMember:
        SetTrailStyle(cr, VehicleRole::kMember, kSwatchGrey);
        break;
      case LegendKind::kOutsider:
        SetTrailStyle(cr, VehicleRole::kOutsider, kSwatchGrey);
        break;
      case LegendKind::kManual:
        SetTrailStyle(cr, VehicleRole::kManual, kSwatchGrey);
        break;
      case LegendKind::kPlan:
        SetPlanStyle(cr, kSwatchGrey);
        break;
      case LegendKind::kHoldingCircle:
        SetHoldingCircleStyle(cr);
        break;
      case LegendKind::kTerminalSet:
        SetTerminalSetStyle(cr);
        break;
      case LegendKind::kDisc:
        DrawDisc(cr, {0.5 * (x0 + x1), cy}, k * 7.0, kSwatchGrey);
        break;
    }
    if (e.kind != LegendKind::kDisc) {
      cairo_move_to(cr, x0, cy);
      cairo_line_to(cr, x1, cy);
      cairo_stroke(cr);
    }
    cairo_restore(cr);
    cairo_set_source_rgb(cr, 0.0, 0.0, 0.0);
    const TextSize s = MeasureText(cr, e.text);
    cairo_move_to(cr, x1 + k * kLegendGap, cy + 0.5 * (s.ascent - s.descent));
    cairo_show_text(cr, e.text.c_str());
  }
}

// The one drawing routine of snapshots and animation frames: the run at time t (inside the
// run), onto a surface of options.width x options.height.
void DrawSnapshot(cairo_t* cr, const RunTrace& tr, double t, const SnapshotOptions& o,
                  const Layout& l) {
  const FigureTransform& ft = l.transform;
  cairo_save(cr);
  cairo_set_source_rgb(cr, 1.0, 1.0, 1.0);
  cairo_paint(cr);
  char when[64];
  std::snprintf(when, sizeof(when), "t = %.1f s", t);
  const std::string header = tr.title.empty() ? when : tr.title + " \u2014 " + when;
  cairo_set_source_rgb(cr, 0.0, 0.0, 0.0);
  SetFont(cr, 18.0, true);
  CenteredText(cr, header, 0.5 * o.width, 24.0, false);
  DrawAxes(cr, ft);

  cairo_save(cr);
  cairo_rectangle(cr, ft.plot_left, ft.plot_top, ft.plot_width, ft.plot_height);
  cairo_clip(cr);
  // Circles underneath everything.
  auto circle = [&](const std::optional<Eigen::Vector2d>& center, double radius,
                    void (*style)(cairo_t*)) {
    if (!HasCircle(center, radius)) return;
    const Eigen::Vector2d c = ft.ToPixel(*center);
    cairo_new_path(cr);
    cairo_arc(cr, c.x(), c.y(), radius * ft.scale, 0.0, 2.0 * kPi);
    style(cr);
    cairo_stroke(cr);
  };
  circle(tr.terminal_set_center, tr.terminal_set_radius, SetTerminalSetStyle);
  circle(tr.circle_center, tr.circle_radius, SetHoldingCircleStyle);
  const size_t n = tr.names.size();
  std::vector<VehicleAt> now;
  for (size_t i = 0; i < n; ++i) now.push_back(At(tr, i, t));
  if (tr.rho_min > 0.0) {
    for (size_t i = 0; i < n; ++i) {
      if (!Finite(now[i].position)) continue;
      DrawDisc(cr, ft.ToPixel(now[i].position), 0.5 * tr.rho_min * ft.scale,
               VehicleColour(static_cast<int>(i)));
    }
  }
  const auto plan = std::upper_bound(tr.plan_times.begin(), tr.plan_times.end(), t);
  if (o.show_plan && plan != tr.plan_times.begin()) {
    const auto& plans = tr.plans[static_cast<size_t>(plan - tr.plan_times.begin()) - 1];
    for (size_t i = 0; i < n; ++i) {
      cairo_new_path(cr);
      AddPolyline(cr, plans[i], ft);
      SetPlanStyle(cr, VehicleColour(static_cast<int>(i)));
      cairo_stroke(cr);
    }
  }
  const double t0 = o.trail_s < 0.0 ? tr.times.front() : std::max(tr.times.front(), t - o.trail_s);
  for (size_t i = 0; i < n; ++i) DrawTrail(cr, tr, i, t0, t, ft);
  // Over what it may cover of circles, plans and trails, under the vehicles and their names.
  DrawLegend(cr, l);
  cairo_set_dash(cr, nullptr, 0, 0.0);
  for (size_t i = 0; i < n; ++i) {
    if (!Finite(now[i].position)) continue;
    DrawArrow(cr, ft.ToPixel(now[i].position), now[i].heading, VehicleColour(static_cast<int>(i)));
  }
  // Names on each vehicle's right-hand side: outside a counter-clockwise holding circle, and
  // off the trail behind and the plan ahead.
  SetFont(cr, 12.0, true);
  for (size_t i = 0; i < n; ++i) {
    if (!Finite(now[i].position)) continue;
    const std::string label = tr.names[i] + RoleSuffix(now[i].role);
    if (label.empty()) continue;
    const Eigen::Vector2d right(std::sin(now[i].heading), std::cos(now[i].heading));  // pixels
    const TextSize s = MeasureText(cr, label);
    const double half_w = 0.5 * s.width, half_h = 0.5 * (s.ascent + s.descent);
    const double reach = std::abs(right.x()) * half_w + std::abs(right.y()) * half_h;
    const Eigen::Vector2d c = ft.ToPixel(now[i].position) + right * (reach + 12.0);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    CenteredText(cr, label, c.x(), c.y(), true);
  }
  cairo_restore(cr);
  cairo_restore(cr);
}

// ---------------------------------------------------------------------------------------
// Animation output.

// One fixed GIF palette for the figures: a 6x6x6 colour cube (0..215), the vehicle palette
// exactly (216..224), and a grey ramp (225..255); with the nearest entry to the centre of
// each 32x32x32 bin of RGB.
struct GifPalette {
  std::array<GifColorType, 256> colours;
  std::vector<uint8_t> nearest;  // [(r >> 3) << 10 | (g >> 3) << 5 | (b >> 3)]
};

const GifPalette& FigurePalette() {
  static const GifPalette palette = [] {
    GifPalette p;
    size_t k = 0;
    const auto add = [&](int r, int g, int b) {
      p.colours[k++] = {static_cast<GifByteType>(r), static_cast<GifByteType>(g),
                        static_cast<GifByteType>(b)};
    };
    for (int r = 0; r < 6; ++r) {
      for (int g = 0; g < 6; ++g) {
        for (int b = 0; b < 6; ++b) add(51 * r, 51 * g, 51 * b);
      }
    }
    const auto byte = [](double c) { return static_cast<int>(std::lround(255.0 * c)); };
    for (const Rgb& c : viz_internal::kPalette) add(byte(c.r), byte(c.g), byte(c.b));
    while (k < p.colours.size()) {
      const int v = static_cast<int>(std::lround(255.0 * static_cast<double>(k - 224) / 33.0));
      add(v, v, v);
    }
    p.nearest.resize(32 * 32 * 32);
    for (int bin = 0; bin < 32 * 32 * 32; ++bin) {
      const int r = ((bin >> 10) & 31) * 8 + 4, g = ((bin >> 5) & 31) * 8 + 4,
                b = (bin & 31) * 8 + 4;
      int best = 0, best_d = 1 << 30;
      for (int e = 0; e < 256; ++e) {
        const GifColorType& c = p.colours[static_cast<size_t>(e)];
        const int dr = r - c.Red, dg = g - c.Green, db = b - c.Blue;
        const int d = dr * dr + dg * dg + db * db;
        if (d < best_d) {
          best_d = d;
          best = e;
        }
      }
      p.nearest[static_cast<size_t>(bin)] = static_cast<uint8_t>(best);
    }
    return p;
  }();
  return palette;
}

// Receives the frames of an animation, ARGB32 (opaque: every frame paints its background).
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual bool Add(const unsigned char* data, int stride, std::string* error) = 0;
  virtual bool Close(std::string* error) = 0;
};

uint32_t Pixel(const unsigned char* row, int x) {
  uint32_t p;
  std::memcpy(&p, row + 4 * x, 4);
  return p;
}

class GifSink : public FrameSink {
 public:
  // Writes `file`; messages name `path` (the user's output, which `file` is staged for).
  GifSink(std::string file, std::string path, int width, int height)
      : file_(std::move(file)), path_(std::move(path)), w_(width), h_(height) {}
  ~GifSink() override {
    if (gif_ != nullptr) EGifCloseFile(gif_, nullptr);
  }
  GifSink(const GifSink&) = delete;
  GifSink& operator=(const GifSink&) = delete;

  bool Open(int delay_cs, std::string* error) {
    delay_cs_ = delay_cs;
    // Our own open(2): EGifOpenFileName would create the file with mode 0600.
    const int fd = open(file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd < 0) return Fail(error, path_ + ": cannot write the GIF: " + std::strerror(errno));
    int code = 0;
    gif_ = EGifOpenFileHandle(fd, &code);  // owns fd from here on
    if (gif_ == nullptr) {
      close(fd);
      return Failed(code, error);
    }
    EGifSetGifVersion(gif_, true);
    const GifPalette& palette = FigurePalette();
    ColorMapObject* map = GifMakeMapObject(256, palette.colours.data());
    if (map == nullptr) return Fail(error, path_ + ": cannot write the GIF: out of memory");
    const int status = EGifPutScreenDesc(gif_, w_, h_, 8, 0, map);  // copies the map
    GifFreeMapObject(map);
    if (status != GIF_OK) return Failed(gif_->Error, error);
    // NETSCAPE2.0 application block: loop forever.
    static constexpr char kNetscape[] = "NETSCAPE2.0";
    static constexpr GifByteType kLoopForever[3] = {1, 0, 0};
    if (EGifPutExtensionLeader(gif_, APPLICATION_EXT_FUNC_CODE) != GIF_OK ||
        EGifPutExtensionBlock(gif_, 11, kNetscape) != GIF_OK ||
        EGifPutExtensionBlock(gif_, 3, kLoopForever) != GIF_OK ||
        EGifPutExtensionTrailer(gif_) != GIF_OK) {
      return Failed(gif_->Error, error);
    }
    line_.resize(static_cast<size_t>(w_));
    return true;
  }

  bool Add(const unsigned char* data, int stride, std::string* error) override {
    GraphicsControlBlock gcb;
    gcb.DisposalMode = DISPOSAL_UNSPECIFIED;
    gcb.UserInputFlag = false;
    gcb.DelayTime = delay_cs_;
    gcb.TransparentColor = NO_TRANSPARENT_COLOR;
    GifByteType extension[4];
    const size_t length = EGifGCBToExtension(&gcb, extension);
    if (EGifPutExtension(gif_, GRAPHICS_EXT_FUNC_CODE, static_cast<int>(length), extension) !=
            GIF_OK ||
        EGifPutImageDesc(gif_, 0, 0, w_, h_, false, nullptr) != GIF_OK) {
      return Failed(gif_->Error, error);
    }
    const std::vector<uint8_t>& nearest = FigurePalette().nearest;
    for (int y = 0; y < h_; ++y) {
      const unsigned char* row = data + static_cast<ptrdiff_t>(y) * stride;
      for (int x = 0; x < w_; ++x) {
        const uint32_t p = Pixel(row, x);
        const uint32_t bin = ((p >> 19) & 31u) << 10 | ((p >> 11) & 31u) << 5 | ((p >> 3) & 31u);
        line_[static_cast<size_t>(x)] = nearest[bin];
      }
      if (EGifPutLine(gif_, line_.data(), w_) != GIF_OK) return Failed(gif_->Error, error);
    }
    return true;
  }

  bool Close(std::string* error) override {
    int code = 0;
    const int status = EGifCloseFile(gif_, &code);
    gif_ = nullptr;  // freed either way
    return status == GIF_OK || Failed(code, error);
  }

 private:
  bool Failed(int code, std::string* error) const {
    const char* why = GifErrorString(code);
    return Fail(error, path_ + ": cannot write the GIF: " +
                           (why != nullptr ? why : "giflib error " + std::to_string(code)));
  }

  std::string file_;
  std::string path_;
  int w_, h_;
  int delay_cs_ = 0;
  GifFileType* gif_ = nullptr;
  std::vector<GifPixelType> line_;
};

// The executable `name` in a directory of $PATH, or "".
std::string FindOnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return "";
  const std::string dirs = path;
  size_t begin = 0;
  while (begin <= dirs.size()) {
    size_t end = dirs.find(':', begin);
    if (end == std::string::npos) end = dirs.size();
    const std::string dir = end == begin ? "." : dirs.substr(begin, end - begin);
    const std::string candidate = dir + "/" + name;
    struct stat st;
    if (stat(candidate.c_str(), &st) == 0 && S_ISREG(st.st_mode) &&
        access(candidate.c_str(), X_OK) == 0) {
      return candidate;
    }
    begin = end + 1;
  }
  return "";
}

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// Raw RGB24 frames into `ffmpeg ... PATH` through a pipe. SIGPIPE is blocked in this thread
// while the pipe is open, so an ffmpeg that dies early is a write error, not the end of the
// process; a SIGPIPE raised meanwhile is discarded before the mask is restored.
class FfmpegSink : public FrameSink {
 public:
  // Writes `file`; messages name `path` (the user's output, which `file` is staged for).
  FfmpegSink(std::string file, std::string path, int width, int height)
      : file_(std::move(file)), path_(std::move(path)), w_(width), h_(height) {}
  ~FfmpegSink() override { ClosePipe(); }
  FfmpegSink(const FfmpegSink&) = delete;
  FfmpegSink& operator=(const FfmpegSink&) = delete;

  bool Open(const std::string& ffmpeg, double fps, std::string* error) {
    char geometry[128];
    std::snprintf(geometry, sizeof(geometry), "-s %dx%d -r %.10g", w_, h_, fps);
    const std::string command = ShellQuote(ffmpeg) +
                                " -y -loglevel error -f rawvideo -pix_fmt rgb24 " + geometry +
                                " -i - -pix_fmt yuv420p -vcodec libx264 " + ShellQuote(file_);
    std::fflush(nullptr);  // the child must not repeat our buffered output
    pipe_ = popen(command.c_str(), "w");
    if (pipe_ == nullptr) {
      return Fail(error, path_ + ": cannot start " + ffmpeg + ": " + std::strerror(errno));
    }
    sigset_t pipe_signal;
    sigemptyset(&pipe_signal);
    sigaddset(&pipe_signal, SIGPIPE);
    sigset_t pending;
    sigpending(&pending);
    sigpipe_was_pending_ = sigismember(&pending, SIGPIPE) == 1;
    pthread_sigmask(SIG_BLOCK, &pipe_signal, &old_mask_);
    masked_ = true;
    rgb_.resize(static_cast<size_t>(w_) * static_cast<size_t>(h_) * 3);
    return true;
  }

  bool Add(const unsigned char* data, int stride, std::string* error) override {
    size_t k = 0;
    for (int y = 0; y < h_; ++y) {
      const unsigned char* row = data + static_cast<ptrdiff_t>(y) * stride;
      for (int x = 0; x < w_; ++x) {
        const uint32_t p = Pixel(row, x);
        rgb_[k++] = static_cast<unsigned char>(p >> 16);
        rgb_[k++] = static_cast<unsigned char>(p >> 8);
        rgb_[k++] = static_cast<unsigned char>(p);
      }
    }
    if (std::fwrite(rgb_.data(), 1, rgb_.size(), pipe_) != rgb_.size()) {
      ClosePipe();
      return Fail(error, path_ + ": ffmpeg stopped reading frames (see its messages)");
    }
    return true;
  }

  bool Close(std::string* error) override {
    const int status = ClosePipe();
    if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      return Fail(error, path_ + ": ffmpeg failed (" +
                             (status != -1 && WIFEXITED(status)
                                  ? "exit status " + std::to_string(WEXITSTATUS(status))
                                  : std::string("killed or not run")) +
                             "; see its messages)");
    }
    return true;
  }

 private:
  // pclose's status (-1 if nothing was open); restores the signal mask.
  int ClosePipe() {
    int status = -1;
    if (pipe_ != nullptr) {
      status = pclose(pipe_);
      pipe_ = nullptr;
    }
    if (masked_) {
      if (!sigpipe_was_pending_) {
        sigset_t pipe_signal;
        sigemptyset(&pipe_signal);
        sigaddset(&pipe_signal, SIGPIPE);
        const timespec zero = {0, 0};
        while (sigtimedwait(&pipe_signal, nullptr, &zero) == SIGPIPE) {
        }
      }
      pthread_sigmask(SIG_SETMASK, &old_mask_, nullptr);
      masked_ = false;
    }
    return status;
  }

  std::string file_;
  std::string path_;
  int w_, h_;
  FILE* pipe_ = nullptr;
  bool masked_ = false, sigpipe_was_pending_ = false;
  sigset_t old_mask_;
  std::vector<unsigned char> rgb_;
};

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace

FigureTransform ComputeSnapshotTransform(const RunTrace& tr, const SnapshotOptions& o) {
  FigureTransform t;
  t.plot_left = kMarginLeft;
  t.plot_top = kHeader;
  t.plot_width = std::max(1.0, o.width - kMarginLeft - kMarginRight);
  t.plot_height = std::max(1.0, o.height - kHeader - kMarginBottom);
  Bounds b;
  if (ValidView(o.view)) {
    b.Include({(*o.view)(0), (*o.view)(2)});
    b.Include({(*o.view)(1), (*o.view)(3)});
    FitTransform(b, 0.0, &t);
    return t;
  }
  const double half_rho = std::isfinite(tr.rho_min) && tr.rho_min > 0.0 ? 0.5 * tr.rho_min : 0.0;
  for (const std::vector<Eigen::Vector2d>& path : tr.positions) {
    for (const Eigen::Vector2d& p : path) b.Include(p, half_rho);
  }
  for (const auto& [centre, radius] : {std::pair{tr.circle_center, tr.circle_radius},
                                       std::pair{tr.terminal_set_center, tr.terminal_set_radius}}) {
    if (centre.has_value() && std::isfinite(radius) && radius > 0.0) b.Include(*centre, radius);
  }
  FitTransform(b, kDataMarginFraction, &t);
  return t;
}

bool WriteSnapshot(const RunTrace& trace, double t, const SnapshotOptions& options,
                   const std::string& svg_path, const std::string& png_path, std::string* error) {
  if (!ValidateTrace(trace, error) || !ValidateSize("options.width", options.width, error) ||
      !ValidateSize("options.height", options.height, error) ||
      !ValidateFrameOptions(options, "options.", error)) {
    return false;
  }
  if (!std::isfinite(t)) return Fail(error, "t = " + Num(t) + " is not finite");
  t = std::clamp(t, trace.times.front(), trace.times.back());
  return viz_internal::WriteSvgAndPng(
      options.width, options.height,
      [&](cairo_t* cr) { DrawSnapshot(cr, trace, t, options, MakeLayout(cr, trace, options)); },
      svg_path, png_path, error);
}

bool WriteAnimation(const RunTrace& trace, const AnimationOptions& options, const std::string& path,
                    std::string* error) {
  if (!ValidateTrace(trace, error)) return false;
  if (!std::isfinite(options.fps) || options.fps <= 0.0) {
    return Fail(error, "options.fps = " + Num(options.fps) + " must be finite and > 0");
  }
  if (!std::isfinite(options.speedup) || options.speedup <= 0.0) {
    return Fail(error, "options.speedup = " + Num(options.speedup) + " must be finite and > 0");
  }
  if (!ValidateSize("options.width", options.width, error) ||
      !ValidateSize("options.height", options.height, error) ||
      !ValidateFrameOptions(options.frame, "options.frame.", error)) {
    return false;
  }
  const std::string ext = LowerExtension(path);
  if (ext != ".gif" && ext != ".mp4") {
    return Fail(error, path + ": unknown animation format \"" + ext +
                           "\"; the path must end in .gif or .mp4");
  }
  const double duration = trace.times.back() - trace.times.front();
  const double intervals = std::floor(duration * options.fps / options.speedup + 1e-9);
  if (intervals + 1.0 > kMaxFrames) {
    return Fail(error, path + ": " + Num(intervals + 1.0) + " frames is more than " +
                           Num(kMaxFrames) + "; raise options.speedup or lower options.fps");
  }
  const int frames = static_cast<int>(intervals) + 1;
  SnapshotOptions frame = options.frame;
  frame.width = options.width;
  frame.height = options.height;

  // Staged beside the target and renamed over it once complete: a failed or killed run never
  // leaves a truncated animation in place of an earlier one (common/output_file.h).
  StagedOutput staged;
  if (!staged.Open(path, error)) return false;
  std::unique_ptr<FrameSink> sink;
  if (ext == ".gif") {
    auto gif = std::make_unique<GifSink>(staged.staging_path(), path, frame.width, frame.height);
    const int delay = static_cast<int>(std::clamp(std::round(100.0 / options.fps), 1.0, 65535.0));
    if (!gif->Open(delay, error)) return false;
    sink = std::move(gif);
  } else {
    if (frame.width % 2 != 0 || frame.height % 2 != 0) {
      return Fail(error,
                  path + ": MP4 (yuv420p) needs an even options.width and options.height, got " +
                      std::to_string(frame.width) + "x" + std::to_string(frame.height));
    }
    const std::string ffmpeg = FindOnPath("ffmpeg");
    if (ffmpeg.empty()) {
      return Fail(error, path +
                             ": MP4 needs ffmpeg on PATH (Debian package ffmpeg); write a "
                             ".gif instead");
    }
    auto mp4 = std::make_unique<FfmpegSink>(staged.staging_path(), path, frame.width, frame.height);
    if (!mp4->Open(ffmpeg, options.fps, error)) return false;
    sink = std::move(mp4);
  }

  cairo_surface_t* surface =
      cairo_image_surface_create(CAIRO_FORMAT_ARGB32, frame.width, frame.height);
  cairo_t* cr = cairo_create(surface);
  bool ok = cairo_status(cr) == CAIRO_STATUS_SUCCESS;
  if (!ok) {
    Fail(error, path + ": cannot render the frames: " + cairo_status_to_string(cairo_status(cr)));
  }
  const Layout layout = ok ? MakeLayout(cr, trace, frame) : Layout{};
  for (int k = 0; ok && k < frames; ++k) {
    const double t =
        std::min(trace.times.front() + k * options.speedup / options.fps, trace.times.back());
    DrawSnapshot(cr, trace, t, frame, layout);
    cairo_surface_flush(surface);
    if (cairo_status(cr) != CAIRO_STATUS_SUCCESS) {
      ok = Fail(error, path + ": cannot render frame " + std::to_string(k) + ": " +
                           cairo_status_to_string(cairo_status(cr)));
      break;
    }
    ok = sink->Add(cairo_image_surface_get_data(surface), cairo_image_surface_get_stride(surface),
                   error);
  }
  cairo_destroy(cr);
  cairo_surface_destroy(surface);
  if (ok) {
    ok = sink->Close(error);
  }
  sink.reset();
  return ok && staged.Commit(error);
}

}  // namespace fleetrhc
