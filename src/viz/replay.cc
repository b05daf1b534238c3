#include "fleetrhc/viz/replay.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "viz/replay_page.h"

namespace fleetrhc {

namespace {
// At most this many samples of the trace and plans in the page (a long run is decimated
// evenly, the last sample kept): the page stays a few MB.
constexpr size_t kMaxSamples = 4000, kMaxPlans = 1500;

void Number(double v, std::string* out) {
  if (!std::isfinite(v)) {
    *out += "null";
    return;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  *out += buf;
}

std::string Quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '<') {
      out += "\\u003c";  // never "</script>" inside the script
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string HtmlEscaped(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// Indices 0..n-1 thinned to at most `limit`, the first and last kept.
std::vector<size_t> Thinned(size_t n, size_t limit) {
  std::vector<size_t> out;
  if (n == 0) return out;
  const double stride = n > limit ? static_cast<double>(n - 1) / static_cast<double>(limit - 1) : 1.0;
  for (size_t q = 0; q < std::min(n, limit); ++q) {
    out.push_back(std::min(n - 1, static_cast<size_t>(std::llround(q * stride))));
  }
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

template <class F>
void Array(size_t n, std::string* out, F each) {
  *out += '[';
  for (size_t q = 0; q < n; ++q) {
    if (q) *out += ',';
    each(q);
  }
  *out += ']';
}
}  // namespace

std::string ReplayHtml(const RunTrace& t, const std::string& numbers_json) {
  const size_t nv = t.names.size();
  const std::vector<size_t> samples = Thinned(t.times.size(), kMaxSamples);
  const std::vector<size_t> plans = Thinned(t.plan_times.size(), kMaxPlans);
  std::string d = "{\"names\":";
  Array(nv, &d, [&](size_t i) { d += Quoted(t.names[i]); });
  d += ",\"times\":";
  Array(samples.size(), &d, [&](size_t q) { Number(t.times[samples[q]], &d); });
  for (const char* key : {"x", "y", "h"}) {
    d += ",\"" + std::string(key) + "\":";
    Array(nv, &d, [&](size_t i) {
      Array(samples.size(), &d, [&](size_t q) {
        const size_t s = samples[q];
        const double v = key[0] == 'x' ? t.positions[i][s].x()
                         : key[0] == 'y' ? t.positions[i][s].y()
                                         : t.headings[i][s];
        Number(v, &d);
      });
    });
  }
  d += ",\"role\":";
  Array(nv, &d, [&](size_t i) {
    Array(samples.size(), &d, [&](size_t q) {
      const VehicleRole r = t.roles[i][samples[q]];
      d += r == VehicleRole::kMember ? "\"m\"" : r == VehicleRole::kManual ? "\"x\"" : "\"o\"";
    });
  });
  d += ",\"plan_t\":";
  Array(plans.size(), &d, [&](size_t k) { Number(t.plan_times[plans[k]], &d); });
  d += ",\"plan\":";
  Array(plans.size(), &d, [&](size_t k) {
    const auto& plan = t.plans[plans[k]];
    Array(nv, &d, [&](size_t i) {
      const size_t n = i < plan.size() ? plan[i].size() : 0;
      Array(n, &d, [&](size_t p) {
        d += '[';
        Number(plan[i][p].x(), &d);
        d += ',';
        Number(plan[i][p].y(), &d);
        d += ']';
      });
    });
  });
  auto disc = [&](const std::optional<Eigen::Vector2d>& c, double radius) {
    if (!c || !(radius > 0.0)) {
      d += "null";
      return;
    }
    d += '[';
    Number(c->x(), &d);
    d += ',';
    Number(c->y(), &d);
    d += ',';
    Number(radius, &d);
    d += ']';
  };
  d += ",\"S\":";
  disc(t.terminal_set_center, t.terminal_set_radius);
  d += ",\"circle\":";
  disc(t.circle_center, t.circle_radius);
  d += ",\"rho_min\":";
  Number(t.rho_min, &d);
  std::string numbers;
  for (char c : numbers_json) numbers += c == '<' ? std::string("\\u003c") : std::string(1, c);
  d += ",\"numbers\":" + (numbers.empty() ? std::string("{}") : numbers) + "}";
  std::string page = internal::kReplayPage;
  const std::string title = HtmlEscaped(t.title.empty() ? "fleetrhc run" : t.title);
  for (size_t at; (at = page.find("@TITLE@")) != std::string::npos;) page.replace(at, 7, title);
  page.replace(page.find("@DATA@"), 6, d);
  return page;
}

}  // namespace fleetrhc
