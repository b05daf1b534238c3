// Interval arithmetic for enclosures. Every operation returns an interval containing the exact
// result for every point of its arguments: results are widened outward by two units in the
// last place (round-to-nearest errs by at most half of one; glibc's cos, sin, tan and sqrt by
// at most one), so rounding can never shrink an enclosure below the truth.
//
// Models write their dynamics once, templated on the scalar (autodiff_model.h); instantiated
// with Interval they enclose h(x, u) over a box, and with IntervalJet also its Jacobians. The
// safety layer turns such enclosures into proven upper bounds on phi3 (safety/phi3_bound.h).
#ifndef FLEETRHC_MODELS_INTERVAL_H_
#define FLEETRHC_MODELS_INTERVAL_H_

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <ostream>

#include <Eigen/Core>

namespace fleetrhc {

namespace interval_internal {
// 2^-51: two units in the last place of |x| relative to x, for normal numbers.
constexpr double kRelative = 4.440892098500626e-16;
// Covers results in the subnormal range, where the relative bound does not hold.
constexpr double kAbsolute = 1e-300;
// An exact zero stays exact (a zero derivative must keep its sign for the monotonicity
// tests): a rounded sum is never 0 unless exactly 0, and products and quotients that
// underflow to 0 are widened where they are formed (Product).
inline double Down(double x) { return x == 0.0 ? 0.0 : x - (std::abs(x) * kRelative + kAbsolute); }
inline double Up(double x) { return x == 0.0 ? 0.0 : x + (std::abs(x) * kRelative + kAbsolute); }
// x * y rounded, as an interval: exact when a factor is 0, at most kAbsolute when it underflowed.
inline void Product(double x, double y, double* lo, double* hi) {
  const double p = x * y;
  if (p == 0.0 && x != 0.0 && y != 0.0) {
    *lo = -kAbsolute;
    *hi = kAbsolute;
  } else {
    *lo = Down(p);
    *hi = Up(p);
  }
}
constexpr double kPi = 3.141592653589793;
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace interval_internal

class Interval {
 public:
  constexpr Interval() = default;
  // A point (implicit: constants in a model's templated code become points).
  constexpr Interval(double value) : lo_(value), hi_(value) {}  // NOLINT(runtime/explicit)
  // [lo, hi]; lo <= hi is the caller's contract (not checked in the hot loops).
  constexpr Interval(double lo, double hi) : lo_(lo), hi_(hi) {}
  // [lo, hi] widened outward by the rounding margin: an exact value known only to rounding.
  static Interval Around(double lo, double hi) {
    return {interval_internal::Down(lo), interval_internal::Up(hi)};
  }

  double lo() const { return lo_; }
  double hi() const { return hi_; }
  double mid() const { return 0.5 * (lo_ + hi_); }
  double width() const { return hi_ - lo_; }
  double rad() const { return 0.5 * (hi_ - lo_); }
  // max |x| over the interval.
  double mag() const { return std::max(std::abs(lo_), std::abs(hi_)); }
  bool Contains(double x) const { return lo_ <= x && x <= hi_; }
  bool IsFinite() const { return std::isfinite(lo_) && std::isfinite(hi_); }

  Interval operator-() const { return {-hi_, -lo_}; }
  Interval& operator+=(const Interval& b) { return *this = *this + b; }
  Interval& operator-=(const Interval& b) { return *this = *this - b; }
  Interval& operator*=(const Interval& b) { return *this = *this * b; }
  Interval& operator/=(const Interval& b) { return *this = *this / b; }

  friend Interval operator+(const Interval& a, const Interval& b) {
    return {interval_internal::Down(a.lo_ + b.lo_), interval_internal::Up(a.hi_ + b.hi_)};
  }
  friend Interval operator-(const Interval& a, const Interval& b) {
    return {interval_internal::Down(a.lo_ - b.hi_), interval_internal::Up(a.hi_ - b.lo_)};
  }
  friend Interval operator*(const Interval& a, const Interval& b) {
    double lo[4], hi[4];
    interval_internal::Product(a.lo_, b.lo_, &lo[0], &hi[0]);
    interval_internal::Product(a.lo_, b.hi_, &lo[1], &hi[1]);
    interval_internal::Product(a.hi_, b.lo_, &lo[2], &hi[2]);
    interval_internal::Product(a.hi_, b.hi_, &lo[3], &hi[3]);
    // 0 x inf: the enclosure is the whole line (min/max would silently drop a NaN).
    if (std::isnan(lo[0] + lo[1] + lo[2] + lo[3])) {
      return {-interval_internal::kInf, interval_internal::kInf};
    }
    return {std::min(std::min(lo[0], lo[1]), std::min(lo[2], lo[3])),
            std::max(std::max(hi[0], hi[1]), std::max(hi[2], hi[3]))};
  }
  // Division by an interval containing 0 is the whole line.
  friend Interval operator/(const Interval& a, const Interval& b) {
    if (b.lo_ <= 0.0 && b.hi_ >= 0.0) return {-interval_internal::kInf, interval_internal::kInf};
    const double q1 = a.lo_ / b.lo_, q2 = a.lo_ / b.hi_, q3 = a.hi_ / b.lo_, q4 = a.hi_ / b.hi_;
    if (std::isnan(q1 + q2 + q3 + q4)) return {-interval_internal::kInf, interval_internal::kInf};
    // A quotient that underflowed to 0 (a != 0) is within kAbsolute of it.
    const double slack = (a.lo_ != 0.0 || a.hi_ != 0.0) ? interval_internal::kAbsolute : 0.0;
    return {interval_internal::Down(std::min(std::min(q1, q2), std::min(q3, q4))) - slack,
            interval_internal::Up(std::max(std::max(q1, q2), std::max(q3, q4))) + slack};
  }

 private:
  double lo_ = 0.0, hi_ = 0.0;
};

// The smallest interval containing both.
inline Interval Hull(const Interval& a, const Interval& b) {
  return {std::min(a.lo(), b.lo()), std::max(a.hi(), b.hi())};
}

// x^2 (tighter than x * x, which ignores that both factors are the same number).
inline Interval Square(const Interval& x) {
  double alo, ahi, blo, bhi;
  interval_internal::Product(x.lo(), x.lo(), &alo, &ahi);
  interval_internal::Product(x.hi(), x.hi(), &blo, &bhi);
  const double hi = std::max(ahi, bhi);
  if (x.lo() <= 0.0 && x.hi() >= 0.0) return {0.0, hi};
  return {std::max(0.0, std::min(alo, blo)), hi};
}

inline Interval sqrt(const Interval& x) {  // NOLINT: found by ADL in templated model code
  if (x.hi() < 0.0) return {std::nan(""), std::nan("")};
  return {std::max(0.0, interval_internal::Down(std::sqrt(std::max(0.0, x.lo())))),
          interval_internal::Up(std::sqrt(x.hi()))};
}

namespace interval_internal {
// Whether some m pi with m = parity (mod 2) may lie in [a, b] (b - a < 2 pi): candidates
// around floor(a / pi) are tested with a margin, so a nearly-included extremum counts as
// included (the enclosure is then wider, never wrong).
inline bool ContainsMultipleOfPi(double a, double b, int parity, double offset) {
  const double margin = 1e-12 * (1.0 + std::abs(a) + std::abs(b));
  const double first = std::floor((a - offset) / kPi) - 1.0;
  for (int c = 0; c < 5; ++c) {
    const double m = first + c;
    const double x = offset + m * kPi;
    const bool right_parity = (static_cast<long long>(std::abs(m)) % 2) == parity;
    if (right_parity && x >= a - margin && x <= b + margin) return true;
  }
  return false;
}
}  // namespace interval_internal

inline Interval cos(const Interval& x) {  // NOLINT
  using namespace interval_internal;
  if (!x.IsFinite() || x.width() >= 2.0 * kPi) return {-1.0, 1.0};
  const double ca = std::cos(x.lo()), cb = std::cos(x.hi());
  double lo = Down(std::min(ca, cb)), hi = Up(std::max(ca, cb));
  if (ContainsMultipleOfPi(x.lo(), x.hi(), 0, 0.0)) hi = 1.0;   // cos(2k pi) = 1
  if (ContainsMultipleOfPi(x.lo(), x.hi(), 1, 0.0)) lo = -1.0;  // cos((2k+1) pi) = -1
  return {std::max(lo, -1.0), std::min(hi, 1.0)};
}

inline Interval sin(const Interval& x) {  // NOLINT
  using namespace interval_internal;
  if (!x.IsFinite() || x.width() >= 2.0 * kPi) return {-1.0, 1.0};
  const double sa = std::sin(x.lo()), sb = std::sin(x.hi());
  double lo = Down(std::min(sa, sb)), hi = Up(std::max(sa, sb));
  if (ContainsMultipleOfPi(x.lo(), x.hi(), 0, 0.5 * kPi)) hi = 1.0;   // sin(pi/2 + 2k pi)
  if (ContainsMultipleOfPi(x.lo(), x.hi(), 1, 0.5 * kPi)) lo = -1.0;  // sin(pi/2 + (2k+1) pi)
  return {std::max(lo, -1.0), std::min(hi, 1.0)};
}

// Monotone on (-pi/2, pi/2); any wider argument gives the whole line.
inline Interval tan(const Interval& x) {  // NOLINT
  using namespace interval_internal;
  const double limit = 0.5 * kPi - 1e-9;
  if (!(x.lo() > -limit && x.hi() < limit)) return {-kInf, kInf};
  return {Down(std::tan(x.lo())), Up(std::tan(x.hi()))};
}

inline Interval abs(const Interval& x) {  // NOLINT
  if (x.lo() >= 0.0) return x;
  if (x.hi() <= 0.0) return -x;
  return {0.0, x.mag()};
}

inline std::ostream& operator<<(std::ostream& out, const Interval& x) {
  return out << "[" << x.lo() << ", " << x.hi() << "]";
}

// Forward-mode derivatives over intervals: a value and its D partial derivatives, each an
// interval. Instantiating a model's templated dynamics with it encloses h and its Jacobian
// over a box at once.
template <int D>
struct IntervalJet {
  Interval value;
  std::array<Interval, D> d{};

  IntervalJet() = default;
  IntervalJet(double c) : value(c) {}    // NOLINT(runtime/explicit): a constant
  IntervalJet(Interval c) : value(c) {}  // NOLINT(runtime/explicit): a constant
  // The independent variable `index` over the interval x.
  static IntervalJet Variable(const Interval& x, int index) {
    IntervalJet j(x);
    j.d[index] = Interval(1.0);
    return j;
  }

  IntervalJet operator-() const {
    IntervalJet r;
    r.value = -value;
    for (int i = 0; i < D; ++i) r.d[i] = -d[i];
    return r;
  }
  IntervalJet& operator+=(const IntervalJet& b) { return *this = *this + b; }
  IntervalJet& operator-=(const IntervalJet& b) { return *this = *this - b; }
  IntervalJet& operator*=(const IntervalJet& b) { return *this = *this * b; }
  IntervalJet& operator/=(const IntervalJet& b) { return *this = *this / b; }

  friend IntervalJet operator+(const IntervalJet& a, const IntervalJet& b) {
    IntervalJet r;
    r.value = a.value + b.value;
    for (int i = 0; i < D; ++i) r.d[i] = a.d[i] + b.d[i];
    return r;
  }
  friend IntervalJet operator-(const IntervalJet& a, const IntervalJet& b) {
    IntervalJet r;
    r.value = a.value - b.value;
    for (int i = 0; i < D; ++i) r.d[i] = a.d[i] - b.d[i];
    return r;
  }
  friend IntervalJet operator*(const IntervalJet& a, const IntervalJet& b) {
    IntervalJet r;
    r.value = a.value * b.value;
    for (int i = 0; i < D; ++i) r.d[i] = a.d[i] * b.value + a.value * b.d[i];
    return r;
  }
  friend IntervalJet operator/(const IntervalJet& a, const IntervalJet& b) {
    IntervalJet r;
    r.value = a.value / b.value;
    const Interval b2 = Square(b.value);
    for (int i = 0; i < D; ++i) r.d[i] = (a.d[i] * b.value - a.value * b.d[i]) / b2;
    return r;
  }
};

template <int D>
IntervalJet<D> Chain(const IntervalJet<D>& x, const Interval& value, const Interval& slope) {
  IntervalJet<D> r;
  r.value = value;
  for (int i = 0; i < D; ++i) r.d[i] = slope * x.d[i];
  return r;
}
template <int D>
IntervalJet<D> cos(const IntervalJet<D>& x) {  // NOLINT
  return Chain(x, cos(x.value), -sin(x.value));
}
template <int D>
IntervalJet<D> sin(const IntervalJet<D>& x) {  // NOLINT
  return Chain(x, sin(x.value), cos(x.value));
}
template <int D>
IntervalJet<D> tan(const IntervalJet<D>& x) {  // NOLINT
  const Interval t = tan(x.value);
  return Chain(x, t, Interval(1.0) + Square(t));
}
template <int D>
IntervalJet<D> sqrt(const IntervalJet<D>& x) {  // NOLINT
  const Interval s = sqrt(x.value);
  return Chain(x, s, Interval(0.5) / s);
}

}  // namespace fleetrhc

// Eigen needs to know the scalar types to hold them in fixed-size vectors (the models'
// templated dynamics take Eigen::Matrix<T, n, 1>).
namespace Eigen {
template <>
struct NumTraits<fleetrhc::Interval> : NumTraits<double> {
  using Real = fleetrhc::Interval;
  using NonInteger = fleetrhc::Interval;
  using Nested = fleetrhc::Interval;
  using Literal = fleetrhc::Interval;
  enum { IsComplex = 0, IsInteger = 0, IsSigned = 1, RequireInitialization = 1,
         ReadCost = 2, AddCost = 4, MulCost = 8 };
};
template <int D>
struct NumTraits<fleetrhc::IntervalJet<D>> : NumTraits<double> {
  using Real = fleetrhc::IntervalJet<D>;
  using NonInteger = fleetrhc::IntervalJet<D>;
  using Nested = fleetrhc::IntervalJet<D>;
  using Literal = fleetrhc::IntervalJet<D>;
  enum { IsComplex = 0, IsInteger = 0, IsSigned = 1, RequireInitialization = 1,
         ReadCost = 2 * (D + 1), AddCost = 4 * (D + 1), MulCost = 8 * (D + 1) };
};
}  // namespace Eigen

#endif  // FLEETRHC_MODELS_INTERVAL_H_
