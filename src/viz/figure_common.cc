#include "viz/figure_common.h"

#include "fleetrhc/common/output_file.h"

#include <cairo-svg.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <map>
#include <numbers>

namespace fleetrhc::viz_internal {
namespace {

cairo_status_t AppendToString(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

// Draws on `surface` (PNG: then encodes it into *png), finishes and destroys it.
cairo_status_t Render(cairo_surface_t* surface, const std::function<void(cairo_t*)>& draw,
                      std::string* png) {
  cairo_status_t status = cairo_surface_status(surface);
  if (status == CAIRO_STATUS_SUCCESS) {
    cairo_t* cr = cairo_create(surface);
    draw(cr);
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
  std::string reason;
  if (!WriteOutputFile(path, bytes, &reason)) {  // atomic for a regular file
    if (error != nullptr) *error = reason + " (the " + format + " figure)";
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

}  // namespace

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

void SetFont(cairo_t* cr, double size, bool bold) {
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

TextSize MeasureText(cairo_t* cr, const std::string& text) {
  cairo_text_extents_t te;
  cairo_text_extents(cr, text.c_str(), &te);
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  return {te.x_advance, fe.ascent, fe.descent};
}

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

void AddPolyline(cairo_t* cr, const std::vector<Eigen::Vector2d>& points,
                 const FigureTransform& t) {
  bool pen_down = false;
  for (const Eigen::Vector2d& p : points) {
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
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

bool Fail(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
  return false;
}

LinearAxes AxesOf(const FigureTransform& t) {
  LinearAxes a;
  a.x_scale = a.y_scale = t.scale;
  a.x_min = t.x_min;
  a.x_max = t.x_max;
  a.y_min = t.y_min;
  a.y_max = t.y_max;
  a.plot_left = t.plot_left;
  a.plot_top = t.plot_top;
  a.plot_width = t.plot_width;
  a.plot_height = t.plot_height;
  return a;
}

void DrawAxes(cairo_t* cr, const LinearAxes& a, const std::string& x_label,
              const std::string& y_label) {
  constexpr int kMaxTicks = 1000;  // and stop where v + step == v: never an endless loop
  const double left = a.plot_left, top = a.plot_top;
  const double right = left + a.plot_width, bottom = top + a.plot_height;
  const double x_step = NiceStep(a.x_max - a.x_min, 8);
  const double y_step = NiceStep(a.y_max - a.y_min, 8);
  SetFont(cr, 13.0);
  cairo_set_line_width(cr, 1.0);
  // Vertical grid lines and x ticks.
  int ticks = 0;
  for (double v = std::ceil(a.x_min / x_step) * x_step;
       v <= a.x_max + 1e-9 * x_step && ticks < kMaxTicks && v + x_step > v; v += x_step, ++ticks) {
    const double px = std::round(a.ToPixel({v, 0.0}).x()) + 0.5;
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
  ticks = 0;
  for (double v = std::ceil(a.y_min / y_step) * y_step;
       v <= a.y_max + 1e-9 * y_step && ticks < kMaxTicks && v + y_step > v; v += y_step, ++ticks) {
    const double py = std::round(a.ToPixel({0.0, v}).y()) + 0.5;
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
  cairo_rectangle(cr, std::round(left) + 0.5, std::round(top) + 0.5, std::round(a.plot_width),
                  std::round(a.plot_height));
  cairo_stroke(cr);
  // Axis labels.
  SetFont(cr, 14.0);
  CenteredText(cr, x_label, left + 0.5 * a.plot_width, bottom + 40.0, false);
  cairo_save(cr);
  cairo_translate(cr, left - 58.0, top + 0.5 * a.plot_height);
  cairo_rotate(cr, -0.5 * std::numbers::pi);
  CenteredText(cr, y_label, 0.0, 0.0, false);
  cairo_restore(cr);
}

void DrawAxes(cairo_t* cr, const FigureTransform& t) { DrawAxes(cr, AxesOf(t), "x [m]", "y [m]"); }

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

void Bounds::Include(const Eigen::Vector2d& p, double radius) {
  if (!Finite(p)) return;
  x_lo = std::min(x_lo, p.x() - radius);
  x_hi = std::max(x_hi, p.x() + radius);
  y_lo = std::min(y_lo, p.y() - radius);
  y_hi = std::max(y_hi, p.y() + radius);
}

void FitTransform(const Bounds& b, double margin_fraction, FigureTransform* t) {
  double x_lo = b.x_lo, x_hi = b.x_hi, y_lo = b.y_lo, y_hi = b.y_hi;
  if (!(x_lo <= x_hi)) x_lo = x_hi = y_lo = y_hi = 0.0;  // no finite data
  const double span = std::max({x_hi - x_lo, y_hi - y_lo, kMinSpan});
  const double margin = margin_fraction * span;
  const double dx = std::max(x_hi - x_lo, 1e-3 * span) + 2.0 * margin;
  const double dy = std::max(y_hi - y_lo, 1e-3 * span) + 2.0 * margin;
  t->scale = std::min(t->plot_width / dx, t->plot_height / dy);
  const double cx = 0.5 * (x_lo + x_hi), cy = 0.5 * (y_lo + y_hi);
  t->x_min = cx - 0.5 * t->plot_width / t->scale;
  t->x_max = cx + 0.5 * t->plot_width / t->scale;
  t->y_min = cy - 0.5 * t->plot_height / t->scale;
  t->y_max = cy + 0.5 * t->plot_height / t->scale;
}

void AppendPixelSegmentSamples(const Eigen::Vector2d& pa, const Eigen::Vector2d& pb,
                               std::vector<Eigen::Vector2d>* samples) {
  const int n = std::clamp(static_cast<int>((pb - pa).norm() / 4.0), 1, 1000);
  for (int s = 0; s < n; ++s) samples->push_back(pa + (pb - pa) * (static_cast<double>(s) / n));
  samples->push_back(pb);
}

void AppendSegmentSamples(const FigureTransform& t, const Eigen::Vector2d& a,
                          const Eigen::Vector2d& b, std::vector<Eigen::Vector2d>* samples) {
  AppendPixelSegmentSamples(t.ToPixel(a), t.ToPixel(b), samples);
}

Eigen::Vector2d ChooseLegendOrigin(const FigureTransform& t, double w, double h,
                                   const std::vector<Eigen::Vector2d>& samples) {
  return ChooseLegendOrigin(AxesOf(t), w, h, samples);
}

Eigen::Vector2d ChooseLegendOrigin(const LinearAxes& t, double w, double h,
                                   const std::vector<Eigen::Vector2d>& samples) {
  constexpr double kInset = 10.0, kSlack = 16.0;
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
  Eigen::Vector2d origin = places[0];
  size_t best = std::numeric_limits<size_t>::max();
  for (const Eigen::Vector2d& c : places) {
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
  return origin;
}

Eigen::Vector2d LegendBoxSize(cairo_t* cr, const std::vector<std::string>& texts) {
  SetFont(cr, kLegendFont);
  double text_w = 0.0;
  for (const std::string& text : texts) text_w = std::max(text_w, MeasureText(cr, text).width);
  return {2.0 * kLegendPad + kLegendSwatch + kLegendGap + text_w,
          2.0 * kLegendPad + kLegendRow * static_cast<double>(texts.size())};
}

void DrawLegendBox(cairo_t* cr, const Eigen::Vector2d& origin, const Eigen::Vector2d& size,
                   const std::vector<std::string>& texts,
                   const std::function<void(cairo_t*, size_t, double, double, double)>& swatch) {
  cairo_save(cr);
  cairo_new_path(cr);
  cairo_set_dash(cr, nullptr, 0, 0.0);
  cairo_rectangle(cr, std::round(origin.x()) + 0.5, std::round(origin.y()) + 0.5,
                  std::round(size.x()), std::round(size.y()));
  cairo_set_source_rgba(cr, 1.0, 1.0, 1.0, 0.92);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
  cairo_set_line_width(cr, 1.0);
  cairo_stroke(cr);
  for (size_t r = 0; r < texts.size(); ++r) {
    const double cy = origin.y() + kLegendPad + kLegendRow * (static_cast<double>(r) + 0.5);
    const double x0 = origin.x() + kLegendPad, x1 = x0 + kLegendSwatch;
    cairo_save(cr);
    cairo_new_path(cr);
    swatch(cr, r, x0, x1, cy);
    cairo_restore(cr);
    cairo_new_path(cr);
    SetFont(cr, kLegendFont);
    cairo_set_source_rgb(cr, 0.0, 0.0, 0.0);
    const TextSize s = MeasureText(cr, texts[r]);
    cairo_move_to(cr, x1 + kLegendGap, cy + 0.5 * (s.ascent - s.descent));
    cairo_show_text(cr, texts[r].c_str());
  }
  cairo_restore(cr);
}

bool WriteSvgAndPng(int width, int height, const std::function<void(cairo_t*)>& draw,
                    const std::string& svg_path, const std::string& png_path, std::string* error) {
  if (!svg_path.empty()) {
    std::string svg;
    cairo_surface_t* surface =
        cairo_svg_surface_create_for_stream(AppendToString, &svg, width, height);
    if (cairo_surface_status(surface) == CAIRO_STATUS_SUCCESS) {
      cairo_svg_surface_restrict_to_version(surface, CAIRO_SVG_VERSION_1_1);
      cairo_svg_surface_set_document_unit(surface, CAIRO_SVG_UNIT_PT);
    }
    const cairo_status_t status = Render(surface, draw, nullptr);
    if (status != CAIRO_STATUS_SUCCESS) return RenderFailed(svg_path, "SVG", status, error);
    if (!WriteBytes(svg_path, RenumberSurfaces(svg), "SVG", error)) return false;
  }
  if (!png_path.empty()) {
    std::string png;
    cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
    const cairo_status_t status = Render(surface, draw, &png);
    if (status != CAIRO_STATUS_SUCCESS) return RenderFailed(png_path, "PNG", status, error);
    if (!WriteBytes(png_path, png, "PNG", error)) return false;
  }
  return true;
}

}  // namespace fleetrhc::viz_internal
