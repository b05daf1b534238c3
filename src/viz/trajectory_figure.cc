#include "fleetrhc/viz/trajectory_figure.h"

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <stdexcept>

namespace fleetrhc {
namespace {

// Layout, px.
constexpr double kMarginLeft = 78.0, kMarginRight = 24.0, kMarginBottom = 58.0;
constexpr double kHeaderWithTitle = 74.0, kHeaderWithoutTitle = 24.0;
constexpr double kDataMarginFraction = 0.07;  // of the larger data span, each side
constexpr double kMinSpan = 1.0;              // m, for a single point
constexpr char kFont[] = "DejaVu Sans";

struct Rgb {
  double r, g, b;
};
// Tableau-like palette without red (red marks the binding pair).
constexpr std::array<Rgb, 9> kPalette = {{{0.122, 0.467, 0.706},
                                          {1.000, 0.498, 0.055},
                                          {0.173, 0.627, 0.173},
                                          {0.580, 0.404, 0.741},
                                          {0.549, 0.337, 0.294},
                                          {0.890, 0.467, 0.761},
                                          {0.498, 0.498, 0.498},
                                          {0.737, 0.741, 0.133},
                                          {0.090, 0.745, 0.812}}};
constexpr Rgb kRed = {0.84, 0.0, 0.0};

Rgb VehicleColour(int i) { return kPalette[static_cast<size_t>(i) % kPalette.size()]; }
void SetColour(cairo_t* cr, const Rgb& c, double alpha = 1.0) {
  cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha);
}

bool Finite(const Eigen::Vector2d& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); }
bool HasBinding(const TrajectoryFigure& f) {
  return f.binding_i >= 0 && f.binding_j >= 0 && Finite(f.binding_point_i) &&
         Finite(f.binding_point_j);
}

double HeaderHeight(const TrajectoryFigure& f) {
  return f.title.empty() && f.subtitle.empty() ? kHeaderWithoutTitle : kHeaderWithTitle;
}

// 1, 2 or 5 times a power of ten, close to range / target.
double NiceStep(double range, int target) {
  const double raw = range / target;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / power;
  const double nice = f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0;
  return nice * power;
}

std::string FormatTick(double value, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  if (std::abs(value) < 0.5 * step * 1e-6) value = 0.0;  // no "-0"
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, value);
  return buf;
}

std::string FormatMetres(double value) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.2f m", value);
  return buf;
}

void SetFont(cairo_t* cr, double size, bool bold = false) {
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

struct TextSize {
  double width, ascent, descent;
};
TextSize MeasureText(cairo_t* cr, const std::string& text) {
  cairo_text_extents_t te;
  cairo_text_extents(cr, text.c_str(), &te);
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  return {te.x_advance, fe.ascent, fe.descent};
}

// Draws `text` with its centre at (cx, cy); with a white halo if `halo`.
void CenteredText(cairo_t* cr, const std::string& text, double cx, double cy, bool halo) {
  const TextSize s = MeasureText(cr, text);
  const double x = cx - 0.5 * s.width;
  const double y = cy + 0.5 * (s.ascent - s.descent);
  cairo_save(cr);
  if (halo) {
    cairo_move_to(cr, x, y);
    cairo_text_path(cr, text.c_str());
    cairo_set_source_rgb(cr, 1.0, 1.0, 1.0);
    cairo_set_line_width(cr, 3.5);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_stroke(cr);
  }
  cairo_restore(cr);
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, text.c_str());
}

void DrawAxes(cairo_t* cr, const FigureTransform& t) {
  const double left = t.plot_left, top = t.plot_top;
  const double right = left + t.plot_width, bottom = top + t.plot_height;
  const double x_step = NiceStep(t.x_max - t.x_min, 8);
  const double y_step = NiceStep(t.y_max - t.y_min, 8);
  SetFont(cr, 13.0);
  cairo_set_line_width(cr, 1.0);
  // Vertical grid lines and x ticks.
  for (double v = std::ceil(t.x_min / x_step) * x_step; v <= t.x_max + 1e-9 * x_step; v += x_step) {
    const double px = std::round(t.ToPixel({v, 0.0}).x()) + 0.5;
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, px, top);
    cairo_line_to(cr, px, bottom);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.0, 0.0, 0.0);
    cairo_move_to(cr, px, bottom);
    cairo_line_to(cr, px, bottom + 5.0);
    cairo_stroke(cr);
    CenteredText(cr, FormatTick(v, x_step), px, bottom + 16.0, false);
  }
  // Horizontal grid lines and y ticks.
  for (double v = std::ceil(t.y_min / y_step) * y_step; v <= t.y_max + 1e-9 * y_step; v += y_step) {
    const double py = std::round(t.ToPixel({0.0, v}).y()) + 0.5;
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, left, py);
    cairo_line_to(cr, right, py);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.0, 0.0, 0.0);
    cairo_move_to(cr, left - 5.0, py);
    cairo_line_to(cr, left, py);
    cairo_stroke(cr);
    const std::string label = FormatTick(v, y_step);
    const TextSize s = MeasureText(cr, label);
    CenteredText(cr, label, left - 9.0 - 0.5 * s.width, py, false);
  }
  // Frame.
  cairo_set_source_rgb(cr, 0.0, 0.0, 0.0);
  cairo_rectangle(cr, std::round(left) + 0.5, std::round(top) + 0.5, std::round(t.plot_width),
                  std::round(t.plot_height));
  cairo_stroke(cr);
  // Axis labels.
  SetFont(cr, 14.0);
  CenteredText(cr, "x [m]", left + 0.5 * t.plot_width, bottom + 40.0, false);
  cairo_save(cr);
  cairo_translate(cr, left - 58.0, top + 0.5 * t.plot_height);
  cairo_rotate(cr, -0.5 * std::numbers::pi);
  CenteredText(cr, "y [m]", 0.0, 0.0, false);
  cairo_restore(cr);
}

// A filled triangle pointing along `heading` with its centroid at `p` (pixels, y down).
void DrawArrow(cairo_t* cr, const Eigen::Vector2d& p, double heading, const Rgb& colour) {
  const Eigen::Vector2d dir(std::cos(heading), -std::sin(heading));
  const Eigen::Vector2d normal(-dir.y(), dir.x());
  constexpr double kLength = 18.0, kHalfWidth = 7.5;
  // Centroid of (tip, base1, base2) at p: tip at 2/3 length ahead, base at 1/3 behind.
  const Eigen::Vector2d tip = p + dir * (2.0 * kLength / 3.0);
  const Eigen::Vector2d base = p - dir * (kLength / 3.0);
  const Eigen::Vector2d b1 = base + normal * kHalfWidth, b2 = base - normal * kHalfWidth;
  cairo_move_to(cr, tip.x(), tip.y());
  cairo_line_to(cr, b1.x(), b1.y());
  cairo_line_to(cr, b2.x(), b2.y());
  cairo_close_path(cr);
  SetColour(cr, colour);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_set_line_width(cr, 1.0);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_MITER);
  cairo_stroke(cr);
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
    bool pen_down = false;
    for (const Eigen::Vector2d& p : path) {
      if (!Finite(p)) {
        pen_down = false;
        continue;
      }
      const Eigen::Vector2d q = t.ToPixel(p);
      if (pen_down) {
        cairo_line_to(cr, q.x(), q.y());
      } else {
        cairo_move_to(cr, q.x(), q.y());
        pen_down = true;
      }
    }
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
  constexpr double kRow = 20.0, kPad = 8.0, kSwatch = 26.0, kGap = 8.0, kInset = 10.0;
  double text_w = 0.0;
  for (const Entry& e : entries) text_w = std::max(text_w, MeasureText(cr, e.text).width);
  const double w = 2.0 * kPad + kSwatch + kGap + text_w;
  const double h = 2.0 * kPad + kRow * static_cast<double>(entries.size());
  // The place covering the least drawing (paths sampled every few pixels, the binding
  // segment, with slack for arrows and labels): the corners, then the edges' middles
  // (first wins ties).
  const double left = t.plot_left + kInset, right = t.plot_left + t.plot_width - kInset - w;
  const double top = t.plot_top + kInset, bottom = t.plot_top + t.plot_height - kInset - h;
  const double mid_x = t.plot_left + 0.5 * (t.plot_width - w);
  const double mid_y = t.plot_top + 0.5 * (t.plot_height - h);
  const std::array<Eigen::Vector2d, 8> places = {{{right, top},
                                                  {left, top},
                                                  {right, bottom},
                                                  {left, bottom},
                                                  {mid_x, top},
                                                  {mid_x, bottom},
                                                  {right, mid_y},
                                                  {left, mid_y}}};
  std::vector<Eigen::Vector2d> samples;
  const auto sample_segment = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const Eigen::Vector2d pa = t.ToPixel(a), pb = t.ToPixel(b);
    const int n = std::clamp(static_cast<int>((pb - pa).norm() / 4.0), 1, 1000);
    for (int s = 0; s < n; ++s) samples.push_back(pa + (pb - pa) * (static_cast<double>(s) / n));
    samples.push_back(pb);
  };
  for (const FigureVehicle& v : f.vehicles) {
    for (size_t k = 0; k < v.path.size(); ++k) {
      if (!Finite(v.path[k])) continue;
      if (k + 1 < v.path.size() && Finite(v.path[k + 1])) {
        sample_segment(v.path[k], v.path[k + 1]);
      } else {
        samples.push_back(t.ToPixel(v.path[k]));
      }
    }
  }
  if (HasBinding(f)) sample_segment(f.binding_point_i, f.binding_point_j);
  Eigen::Vector2d origin = places[0];
  size_t best = std::numeric_limits<size_t>::max();
  for (const Eigen::Vector2d& c : places) {
    constexpr double kSlack = 16.0;
    size_t count = 0;
    for (const Eigen::Vector2d& q : samples) {
      if (q.x() > c.x() - kSlack && q.x() < c.x() + w + kSlack && q.y() > c.y() - kSlack &&
          q.y() < c.y() + h + kSlack) {
        ++count;
      }
    }
    if (count < best) {
      best = count;
      origin = c;
    }
  }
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

cairo_status_t AppendToString(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

// Draws the figure on `surface` (PNG: then encodes it into *png), finishes and destroys it.
cairo_status_t Render(cairo_surface_t* surface, const TrajectoryFigure& f, std::string* png) {
  cairo_status_t status = cairo_surface_status(surface);
  if (status == CAIRO_STATUS_SUCCESS) {
    cairo_t* cr = cairo_create(surface);
    DrawFigure(cr, f, kFigureWidth, kFigureHeight);
    status = cairo_status(cr);
    cairo_destroy(cr);
  }
  if (status == CAIRO_STATUS_SUCCESS && png != nullptr) {
    status = cairo_surface_write_to_png_stream(surface, AppendToString, png);
  }
  if (status == CAIRO_STATUS_SUCCESS) {
    cairo_surface_finish(surface);
    status = cairo_surface_status(surface);
  }
  cairo_surface_destroy(surface);
  return status;
}

// Cairo numbers SVG surfaces ("surface123") with a process-wide counter; renumber them in
// order of appearance so the same figure gives the same bytes.
std::string RenumberSurfaces(const std::string& svg) {
  static constexpr char kKey[] = "surface";
  constexpr size_t kKeyLength = sizeof(kKey) - 1;
  std::string out;
  out.reserve(svg.size());
  std::map<std::string, int> ids;
  size_t pos = 0;
  while (true) {
    const size_t hit = svg.find(kKey, pos);
    if (hit == std::string::npos) break;
    size_t end = hit + kKeyLength;
    while (end < svg.size() && std::isdigit(static_cast<unsigned char>(svg[end]))) ++end;
    out.append(svg, pos, hit + kKeyLength - pos);
    if (end > hit + kKeyLength) {
      const std::string number = svg.substr(hit + kKeyLength, end - hit - kKeyLength);
      const auto it = ids.emplace(number, static_cast<int>(ids.size()) + 1).first;
      out += std::to_string(it->second);
    }
    pos = end;
  }
  out.append(svg, pos, std::string::npos);
  return out;
}

bool WriteBytes(const std::string& path, const std::string& bytes, const std::string& format,
                std::string* error) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (out) out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (out) out.close();
  if (!out) {
    if (error != nullptr) *error = path + ": cannot write the " + format + " figure";
    return false;
  }
  return true;
}

bool RenderFailed(const std::string& path, const std::string& format, cairo_status_t status,
                  std::string* error) {
  if (error != nullptr) {
    *error = path + ": cannot render the " + format + " figure: " + cairo_status_to_string(status);
  }
  return false;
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
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo;
  double y_lo = x_lo, y_hi = x_hi;
  const auto include = [&](const Eigen::Vector2d& p, double radius) {
    if (!Finite(p)) return;
    x_lo = std::min(x_lo, p.x() - radius);
    x_hi = std::max(x_hi, p.x() + radius);
    y_lo = std::min(y_lo, p.y() - radius);
    y_hi = std::max(y_hi, p.y() + radius);
  };
  const double half_r = f.initial_separation_r > 0.0 && std::isfinite(f.initial_separation_r)
                            ? 0.5 * f.initial_separation_r
                            : 0.0;
  for (const FigureVehicle& v : f.vehicles) {
    for (size_t k = 0; k < v.path.size(); ++k) include(v.path[k], k == 0 ? half_r : 0.0);
  }
  if (HasBinding(f)) {
    include(f.binding_point_i, 0.0);
    include(f.binding_point_j, 0.0);
  }
  if (!(x_lo <= x_hi)) x_lo = x_hi = y_lo = y_hi = 0.0;  // no finite data
  const double span = std::max({x_hi - x_lo, y_hi - y_lo, kMinSpan});
  const double margin = kDataMarginFraction * span;
  const double dx = std::max(x_hi - x_lo, 1e-3 * span) + 2.0 * margin;
  const double dy = std::max(y_hi - y_lo, 1e-3 * span) + 2.0 * margin;
  t.scale = std::min(t.plot_width / dx, t.plot_height / dy);
  const double cx = 0.5 * (x_lo + x_hi), cy = 0.5 * (y_lo + y_hi);
  t.x_min = cx - 0.5 * t.plot_width / t.scale;
  t.x_max = cx + 0.5 * t.plot_width / t.scale;
  t.y_min = cy - 0.5 * t.plot_height / t.scale;
  t.y_max = cy + 0.5 * t.plot_height / t.scale;
  return t;
}

bool WriteFigure(const TrajectoryFigure& figure, const std::string& svg_path,
                 const std::string& png_path, std::string* error) {
  if (!svg_path.empty()) {
    std::string svg;
    cairo_surface_t* surface =
        cairo_svg_surface_create_for_stream(AppendToString, &svg, kFigureWidth, kFigureHeight);
    if (cairo_surface_status(surface) == CAIRO_STATUS_SUCCESS) {
      cairo_svg_surface_restrict_to_version(surface, CAIRO_SVG_VERSION_1_1);
      cairo_svg_surface_set_document_unit(surface, CAIRO_SVG_UNIT_PT);
    }
    const cairo_status_t status = Render(surface, figure, nullptr);
    if (status != CAIRO_STATUS_SUCCESS) return RenderFailed(svg_path, "SVG", status, error);
    if (!WriteBytes(svg_path, RenumberSurfaces(svg), "SVG", error)) return false;
  }
  if (!png_path.empty()) {
    std::string png;
    cairo_surface_t* surface =
        cairo_image_surface_create(CAIRO_FORMAT_RGB24, kFigureWidth, kFigureHeight);
    const cairo_status_t status = Render(surface, figure, &png);
    if (status != CAIRO_STATUS_SUCCESS) return RenderFailed(png_path, "PNG", status, error);
    if (!WriteBytes(png_path, png, "PNG", error)) return false;
  }
  return true;
}

}  // namespace fleetrhc
