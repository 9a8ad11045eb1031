// SPDX-License-Identifier: MIT
#include "vkskin/math/curves.hpp"

#include <limits>
#include <stdexcept>
#include <utility>

namespace vkskin {

// --- Catmull-Rom spline ----------------------------------------------------------------------

CatmullRomSpline::CatmullRomSpline(std::vector<glm::dvec3> points) : points_(std::move(points)) {
  if (points_.size() < 2) {
    throw std::invalid_argument("CatmullRomSpline needs at least 2 points");
  }
}

glm::dvec3 CatmullRomSpline::point(long k) const {
  const long n = static_cast<long>(points_.size());
  if (k < 0) {
    return points_[0] * 2.0 - points_[1];
  }
  if (k >= n) {
    return points_[static_cast<std::size_t>(n - 1)] * 2.0 - points_[static_cast<std::size_t>(n - 2)];
  }
  return points_[static_cast<std::size_t>(k)];
}

void CatmullRomSpline::locate(double s, long& k, double& u) const {
  const double end = parameter_end();
  s = std::clamp(s, 0.0, end);
  k = std::min(static_cast<long>(std::floor(s)), static_cast<long>(span_count()) - 1);
  u = s - static_cast<double>(k);
}

glm::dvec3 CatmullRomSpline::position(double s) const {
  long k;
  double u;
  locate(s, k, u);
  return catmull_rom(point(k - 1), point(k), point(k + 1), point(k + 2), u);
}

glm::dvec3 CatmullRomSpline::derivative(double s) const {
  long k;
  double u;
  locate(s, k, u);
  return catmull_rom_derivative(point(k - 1), point(k), point(k + 1), point(k + 2), u);
}

// --- arc length ------------------------------------------------------------------------------

namespace {

struct SimpsonState {
  const std::function<double(double)>& f;
  int evaluations = 0;
};

// Adaptive Simpson with Richardson correction (Lyness 1969): accept when |S2 - S1| <= 15 eps.
double adaptive_simpson(SimpsonState& st, double a, double b, double fa, double fm, double fb, double whole,
                        double eps, int depth) {
  const double m = 0.5 * (a + b);
  const double lm = 0.5 * (a + m);
  const double rm = 0.5 * (m + b);
  const double flm = st.f(lm);
  const double frm = st.f(rm);
  st.evaluations += 2;
  const double left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
  const double right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
  const double delta = left + right - whole;
  if (depth <= 0 || std::abs(delta) <= 15.0 * eps) {
    return left + right + delta / 15.0;
  }
  return adaptive_simpson(st, a, m, fa, flm, fm, left, 0.5 * eps, depth - 1) +
         adaptive_simpson(st, m, b, fm, frm, fb, right, 0.5 * eps, depth - 1);
}

}  // namespace

ArcLengthTable::ArcLengthTable(Curve position, Curve derivative, double t0, double t1, int segments,
                               double tolerance)
    : position_(std::move(position)), derivative_(std::move(derivative)), tolerance_(tolerance) {
  if (!position_ || !(t1 > t0) || segments < 1) {
    throw std::invalid_argument("ArcLengthTable needs a curve, t1 > t0 and at least one segment");
  }
  if (!derivative_) {
    const double h = 1e-3 * (t1 - t0);
    const Curve p = position_;
    // Fourth-order central difference; error O(h^4).
    derivative_ = [p, h](double t) {
      return (p(t - 2.0 * h) - p(t + 2.0 * h) + (p(t + h) - p(t - h)) * 8.0) / (12.0 * h);
    };
  }
  params_.resize(static_cast<std::size_t>(segments) + 1);
  lengths_.resize(params_.size());
  for (int i = 0; i <= segments; ++i) {
    params_[static_cast<std::size_t>(i)] = i == segments ? t1 : t0 + (t1 - t0) * i / segments;
  }
  lengths_[0] = 0.0;
  for (std::size_t i = 1; i < params_.size(); ++i) {
    lengths_[i] = lengths_[i - 1] + integrate(params_[i - 1], params_[i]);
  }
}

ArcLengthTable ArcLengthTable::for_spline(const CatmullRomSpline& spline, int segments_per_span, double tolerance) {
  const int segments = static_cast<int>(spline.span_count()) * std::max(1, segments_per_span);
  return ArcLengthTable([spline](double s) { return spline.position(s); },
                        [spline](double s) { return spline.derivative(s); }, 0.0, spline.parameter_end(),
                        segments, tolerance);
}

double ArcLengthTable::speed(double t) const {
  return glm::length(derivative_(t));
}

double ArcLengthTable::integrate(double a, double b) const {
  if (!(b > a)) {
    return 0.0;
  }
  const std::function<double(double)> f = [this](double t) { return speed(t); };
  SimpsonState st{f};
  const double fa = f(a), fb = f(b), fm = f(0.5 * (a + b));
  const double whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
  const double eps = tolerance_ * std::max(std::abs(whole), std::numeric_limits<double>::min());
  return adaptive_simpson(st, a, b, fa, fm, fb, whole, eps, 40);
}

std::size_t ArcLengthTable::span_of(double t) const {
  const auto it = std::upper_bound(params_.begin(), params_.end(), t);
  const std::size_t i = it == params_.begin() ? 0 : static_cast<std::size_t>(it - params_.begin()) - 1;
  return std::min(i, params_.size() - 2);
}

double ArcLengthTable::length_at(double t) const {
  t = std::clamp(t, t0(), t1());
  const std::size_t i = span_of(t);
  return lengths_[i] + integrate(params_[i], t);
}

double ArcLengthTable::parameter_at(double distance) const {
  const double total = total_length();
  if (!(distance > 0.0)) {
    return t0();
  }
  if (distance >= total) {
    return t1();
  }
  // Span whose cumulative length brackets the distance.
  const auto it = std::upper_bound(lengths_.begin(), lengths_.end(), distance);
  const std::size_t i = std::min(static_cast<std::size_t>(it - lengths_.begin()) - 1, lengths_.size() - 2);
  double lo = params_[i], hi = params_[i + 1];
  const double span_len = lengths_[i + 1] - lengths_[i];
  const double target = distance - lengths_[i];
  double t = span_len > 0.0 ? lo + (hi - lo) * (target / span_len) : lo;
  const double ftol = tolerance_ * std::max(total, std::numeric_limits<double>::min());
  for (int iter = 0; iter < 100; ++iter) {
    const double f = integrate(params_[i], t) - target;
    if (std::abs(f) <= ftol) {
      break;
    }
    (f < 0.0 ? lo : hi) = t;
    const double d = speed(t);
    double next = d > 0.0 ? t - f / d : 0.5 * (lo + hi);
    // Newton step leaving the bracket: bisect instead.
    if (!(next > lo && next < hi)) {
      next = 0.5 * (lo + hi);
    }
    t = next;
    if (hi - lo <= std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t))) {
      break;
    }
  }
  return t;
}

}  // namespace vkskin
