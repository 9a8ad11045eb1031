// SPDX-License-Identifier: MIT
// Curves: glTF keyframe sampling (STEP / LINEAR / CUBICSPLINE), Catmull-Rom segments and splines,
// ease timing curves (including a CSS-style cubic-bezier timing function), and arc-length
// reparameterization of a 3D path for constant-speed motion.
#pragma once

#include "vkskin/math/quat.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <span>
#include <vector>

namespace vkskin {

// ---------------------------------------------------------------------------------------------
// Keyframe sampling with glTF 2.0 semantics (SPEC section 2).

enum class Interpolation { Step, Linear, CubicSpline };

/// Where t falls among ascending key times: keys i0 and i1 = i0 + 1 with times[i0] <= t < times[i1],
/// u = (t - times[i0]) / dt in [0, 1), dt = times[i1] - times[i0] > 0. Before the first key or at / after
/// the last key it clamps: i0 = i1 = that key, u = 0, dt = 0. Binary search, O(log n). Repeated times
/// are allowed (the later key wins at that time). Precondition: times non-empty.
template <class T>
struct KeySegment {
  std::size_t i0 = 0;
  std::size_t i1 = 0;
  T u = T(0);
  T dt = T(0);
};

template <class T>
KeySegment<T> find_key_segment(std::span<const T> times, T t) {
  KeySegment<T> seg;
  if (times.empty()) {
    return seg;
  }
  const std::size_t n = times.size();
  /// NaN t lands on the first key (every comparison is false).
  if (!(t > times[0])) {
    return seg;
  }
  if (t >= times[n - 1]) {
    seg.i0 = seg.i1 = n - 1;
    return seg;
  }
  const auto it = std::upper_bound(times.begin(), times.end(), t);  ///< first time > t
  seg.i1 = static_cast<std::size_t>(it - times.begin());
  seg.i0 = seg.i1 - 1;
  seg.dt = times[seg.i1] - times[seg.i0];
  seg.u = std::clamp((t - times[seg.i0]) / seg.dt, T(0), T(1));
  return seg;
}

/// Samples a keyframe channel at time t.
///   Step:        values[i0].
///   Linear:      mix(values[i0], values[i1], u).
///   CubicSpline: values holds 3 per key (in-tangent, value, out-tangent); cubic Hermite between the
///                values with the out-tangent of i0 and in-tangent of i1 scaled by dt (glTF Appendix C).
/// Precondition: values.size() == times.size() (x3 for CubicSpline), times non-empty.
template <class V, class T, class Mix>
V sample_keyframes(Interpolation interp, std::span<const T> times, std::span<const V> values, T t, Mix mix) {
  const KeySegment<T> s = find_key_segment(times, t);
  if (interp == Interpolation::CubicSpline) {
    const V& p0 = values[3 * s.i0 + 1];
    if (s.i0 == s.i1) {
      return p0;
    }
    return hermite(p0, values[3 * s.i0 + 2] * s.dt, values[3 * s.i1 + 1], values[3 * s.i1] * s.dt, s.u);
  }
  if (interp == Interpolation::Step || s.i0 == s.i1) {
    return values[s.i0];
  }
  return mix(values[s.i0], values[s.i1], s.u);
}

/// Translation / scale / weights: linear mix is lerp.
template <class V, class T>
V sample_keyframes(Interpolation interp, std::span<const T> times, std::span<const V> values, T t) {
  return sample_keyframes(interp, times, values, t,
                          [](const V& a, const V& b, T u) { return a * (T(1) - u) + b * u; });
}

/// Rotations: Linear is slerp on the shorter arc; CubicSpline is normalized after interpolation.
template <class T>
glm::qua<T> sample_rotation_keyframes(Interpolation interp, std::span<const T> times,
                                      std::span<const glm::qua<T>> values, T t) {
  const glm::qua<T> q = sample_keyframes(interp, times, values, t, [](const glm::qua<T>& a, const glm::qua<T>& b, T u) {
    return slerp_shortest(a, b, u);
  });
  return quat_normalize(q);
}

// ---------------------------------------------------------------------------------------------
// Catmull-Rom (uniform, tension 1/2): the segment from p1 to p2, u in [0, 1]; it is the Hermite
// segment with tangents (p2 - p0) / 2 and (p3 - p1) / 2 (Catmull & Rom 1974).

template <class V, class T>
V catmull_rom(const V& p0, const V& p1, const V& p2, const V& p3, T u) {
  return hermite(p1, (p2 - p0) * T(0.5), p2, (p3 - p1) * T(0.5), u);
}

template <class V, class T>
V catmull_rom_derivative(const V& p0, const V& p1, const V& p2, const V& p3, T u) {
  return hermite_derivative(p1, (p2 - p0) * T(0.5), p2, (p3 - p1) * T(0.5), u);
}

/// Cubic Bezier segment b0..b3, u in [0, 1] (Bernstein form), and its first three derivatives
/// with respect to u. A uniform Catmull-Rom segment p1 -> p2 is the Bezier
/// (p1, p1 + (p2 - p0) / 6, p2 - (p3 - p1) / 6, p2): Hermite tangents m / 3 from each end.
template <class V, class T>
V cubic_bezier(const V& b0, const V& b1, const V& b2, const V& b3, T u) {
  const T s = T(1) - u;
  return b0 * (s * s * s) + b1 * (T(3) * s * s * u) + b2 * (T(3) * s * u * u) + b3 * (u * u * u);
}

template <class V, class T>
V cubic_bezier_derivative(const V& b0, const V& b1, const V& b2, const V& b3, T u) {
  const T s = T(1) - u;
  return (b1 - b0) * (T(3) * s * s) + (b2 - b1) * (T(6) * s * u) + (b3 - b2) * (T(3) * u * u);
}

template <class V, class T>
V cubic_bezier_second_derivative(const V& b0, const V& b1, const V& b2, const V& b3, T u) {
  return (b2 - b1 * T(2) + b0) * (T(6) * (T(1) - u)) + (b3 - b2 * T(2) + b1) * (T(6) * u);
}

template <class V, class T>
V cubic_bezier_third_derivative(const V& b0, const V& b1, const V& b2, const V& b3) {
  return (b3 - b2 * T(3) + b1 * T(3) - b0) * T(6);
}

/// Fixed 8-point Gauss-Legendre quadrature of f over [a, b] (exact for polynomials of degree 15).
template <class F>
double gauss_legendre_8(const F& f, double a, double b) {
  /// Nodes and weights on [-1, 1] (Abramowitz & Stegun 25.4.30).
  static constexpr double kNode[4] = {0.18343464249564980494, 0.52553240991632898582,
                                      0.79666647741362673959, 0.96028985649753623168};
  static constexpr double kWeight[4] = {0.36268378337836198297, 0.31370664587788728734,
                                        0.22238103445337447054, 0.10122853629037625915};
  const double half = 0.5 * (b - a);
  const double mid = 0.5 * (a + b);
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) {
    sum += kWeight[i] * (f(mid - half * kNode[i]) + f(mid + half * kNode[i]));
  }
  return sum * half;
}

/// Uniform Catmull-Rom spline through points (at least 2), parameter s in [0, n - 1]; point k at s = k.
/// The end tangents use phantom points reflected through the ends (p[-1] = 2 p[0] - p[1]).
class CatmullRomSpline {
 public:
  explicit CatmullRomSpline(std::vector<glm::dvec3> points);
  double parameter_end() const { return static_cast<double>(points_.size() - 1); }
  std::size_t span_count() const { return points_.size() - 1; }
  const std::vector<glm::dvec3>& points() const { return points_; }
  glm::dvec3 position(double s) const;
  glm::dvec3 derivative(double s) const;  ///< d position / d s

 private:
  glm::dvec3 point(long k) const;  ///< with the phantom ends
  void locate(double s, long& k, double& u) const;
  std::vector<glm::dvec3> points_;
};

// ---------------------------------------------------------------------------------------------
// Timing curves: map normalized time u in [0, 1] (clamped) to progress in [0, 1], f(0) = 0, f(1) = 1.

enum class Ease { Linear, SmoothStep, EaseIn, EaseOut, EaseInOut };

template <class T>
T ease_clamp(T u) {
  return std::clamp(u, T(0), T(1));
}
template <class T>
T ease_linear(T u) {
  return ease_clamp(u);
}
/// 3u^2 - 2u^3: zero slope at both ends.
template <class T>
T ease_smoothstep(T u) {
  u = ease_clamp(u);
  return u * u * (T(3) - T(2) * u);
}
/// Quadratic: starts at rest.
template <class T>
T ease_in(T u) {
  u = ease_clamp(u);
  return u * u;
}
/// Quadratic: ends at rest; ease_out(u) = 1 - ease_in(1 - u).
template <class T>
T ease_out(T u) {
  u = ease_clamp(u);
  return T(1) - (T(1) - u) * (T(1) - u);
}
/// Piecewise quadratic, C1 at 1/2; point-symmetric: f(1 - u) = 1 - f(u).
template <class T>
T ease_in_out(T u) {
  u = ease_clamp(u);
  return u < T(0.5) ? T(2) * u * u : T(1) - T(2) * (T(1) - u) * (T(1) - u);
}

template <class T>
T apply_ease(Ease e, T u) {
  switch (e) {
    case Ease::Linear: return ease_linear(u);
    case Ease::SmoothStep: return ease_smoothstep(u);
    case Ease::EaseIn: return ease_in(u);
    case Ease::EaseOut: return ease_out(u);
    case Ease::EaseInOut: return ease_in_out(u);
  }
  return ease_linear(u);
}

/// CSS-style cubic-bezier(x1, y1, x2, y2) timing function: the Bezier with control points (0, 0),
/// (x1, y1), (x2, y2), (1, 1); operator()(x) solves x(s) = x for s (Newton, bisection fallback) and
/// returns y(s). x1 and x2 are clamped to [0, 1], which keeps x(s) monotonic so the solve is unique.
template <class T>
class CubicBezierTiming {
 public:
  CubicBezierTiming(T x1, T y1, T x2, T y2) {
    x1 = ease_clamp(x1);
    x2 = ease_clamp(x2);
    cx_ = T(3) * x1;
    bx_ = T(3) * (x2 - x1) - cx_;
    ax_ = T(1) - cx_ - bx_;
    cy_ = T(3) * y1;
    by_ = T(3) * (y2 - y1) - cy_;
    ay_ = T(1) - cy_ - by_;
  }

  T x_of(T s) const { return ((ax_ * s + bx_) * s + cx_) * s; }
  T y_of(T s) const { return ((ay_ * s + by_) * s + cy_) * s; }
  T dx_of(T s) const { return (T(3) * ax_ * s + T(2) * bx_) * s + cx_; }

  /// Bezier parameter s with x_of(s) = x.
  T solve_parameter(T x) const {
    x = ease_clamp(x);
    const T eps = std::numeric_limits<T>::epsilon() * T(8);
    T s = x;
    for (int i = 0; i < 8; ++i) {
      const T err = x_of(s) - x;
      if (std::abs(err) <= eps) {
        return s;
      }
      const T d = dx_of(s);
      if (std::abs(d) < T(1e-6)) {
        break;
      }
      s -= err / d;
      if (s < T(0) || s > T(1)) {
        break;
      }
    }
    /// Bisection: x_of is monotonic on [0, 1] because x1, x2 are in [0, 1].
    T lo = T(0), hi = T(1);
    s = x;
    for (int i = 0; i < 200 && hi - lo > eps; ++i) {
      const T v = x_of(s);
      if (std::abs(v - x) <= eps) {
        break;
      }
      (v < x ? lo : hi) = s;
      s = (lo + hi) * T(0.5);
    }
    return s;
  }

  T operator()(T x) const { return y_of(solve_parameter(x)); }

 private:
  T ax_, bx_, cx_, ay_, by_, cy_;
};

/// ---------------------------------------------------------------------------------------------
/// Arc-length reparameterization of a parametric 3D curve c(t), t in [t0, t1].
///
/// The table stores the cumulative length at `segments` uniform parameter breakpoints, each span
/// integrated by adaptive Simpson of |c'(t)| to a relative tolerance. length_at(t) adds the partial
/// integral within a span; parameter_at(s) inverts it by safeguarded Newton (bisection fallback),
/// so position_at_distance(k * ds) moves at constant speed along the curve.
class ArcLengthTable {
 public:
  using Curve = std::function<glm::dvec3(double)>;

  /// derivative may be empty: a fourth-order central difference of position is then used (position
  /// is evaluated slightly outside [t0, t1]).
  ArcLengthTable(Curve position, Curve derivative, double t0, double t1, int segments = 64,
                 double tolerance = 1e-10);
  /// Table for a Catmull-Rom spline, breakpoints aligned with its knots.
  static ArcLengthTable for_spline(const CatmullRomSpline& spline, int segments_per_span = 8,
                                   double tolerance = 1e-10);

  double t0() const { return params_.front(); }
  double t1() const { return params_.back(); }
  double total_length() const { return lengths_.back(); }

  glm::dvec3 position(double t) const { return position_(t); }
  double speed(double t) const;                       ///< |c'(t)|
  double length_at(double t) const;                   ///< arc length from t0 to t (t clamped)
  double parameter_at(double distance) const;         ///< inverse of length_at (distance clamped)
  glm::dvec3 position_at_distance(double distance) const { return position_(parameter_at(distance)); }

 private:
  double integrate(double a, double b) const;
  std::size_t span_of(double t) const;

  Curve position_;
  Curve derivative_;
  double tolerance_;
  std::vector<double> params_;
  std::vector<double> lengths_;
};

}  // namespace vkskin
