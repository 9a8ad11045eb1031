// SPDX-License-Identifier: MIT
#include "vkskin/math/curves.hpp"
#include "vkskin/math/rotation.hpp"
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace vkskin {
namespace {

using test::quat_diff_up_to_sign;

// --- key segments and glTF sampling ------------------------------------------------------------

TEST(KeySegment, ClampsAndFindsSegment) {
  const std::vector<double> times = {0.0, 1.0, 3.0};
  const std::span<const double> ts(times);
  auto s = find_key_segment(ts, -1.0);
  EXPECT_EQ(s.i0, 0u);
  EXPECT_EQ(s.i1, 0u);
  EXPECT_EQ(s.u, 0.0);
  s = find_key_segment(ts, 0.0);
  EXPECT_EQ(s.i0, 0u);
  EXPECT_EQ(s.u, 0.0);
  s = find_key_segment(ts, 0.5);
  EXPECT_EQ(s.i0, 0u);
  EXPECT_EQ(s.i1, 1u);
  EXPECT_DOUBLE_EQ(s.u, 0.5);
  EXPECT_DOUBLE_EQ(s.dt, 1.0);
  s = find_key_segment(ts, 2.0);
  EXPECT_EQ(s.i0, 1u);
  EXPECT_EQ(s.i1, 2u);
  EXPECT_DOUBLE_EQ(s.u, 0.5);
  EXPECT_DOUBLE_EQ(s.dt, 2.0);
  s = find_key_segment(ts, 3.0);
  EXPECT_EQ(s.i0, 2u);
  EXPECT_EQ(s.i1, 2u);
  s = find_key_segment(ts, 7.0);
  EXPECT_EQ(s.i0, 2u);
  const std::vector<double> one = {2.0};
  EXPECT_EQ(find_key_segment(std::span<const double>(one), 5.0).i0, 0u);
}

TEST(KeySegment, MatchesLinearScan) {
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> step(0.001, 0.1);
  std::vector<double> times(1000);
  double acc = 0;
  for (double& t : times) {
    t = acc;
    acc += step(rng);
  }
  std::uniform_real_distribution<double> pick(-1.0, acc + 1.0);
  for (int n = 0; n < 2000; ++n) {
    const double t = pick(rng);
    std::size_t expect = 0;
    for (std::size_t i = 0; i < times.size(); ++i) {
      if (times[i] <= t) {
        expect = i;
      }
    }
    const auto s = find_key_segment(std::span<const double>(times), t);
    EXPECT_EQ(s.i0, expect);
    if (s.i0 != s.i1) {
      EXPECT_NEAR(times[s.i0] + s.u * s.dt, t, 1e-12);
    }
  }
}

TEST(KeyframeSampling, StepAndLinear) {
  const std::vector<double> times = {0.0, 1.0, 3.0};
  const std::vector<glm::dvec3> values = {{0, 0, 0}, {2, 4, 6}, {0, 0, 10}};
  const std::span<const double> ts(times);
  const std::span<const glm::dvec3> vs(values);
  EXPECT_EQ(sample_keyframes(Interpolation::Step, ts, vs, 0.99), values[0]);
  EXPECT_EQ(sample_keyframes(Interpolation::Step, ts, vs, 1.0), values[1]);
  EXPECT_EQ(sample_keyframes(Interpolation::Step, ts, vs, 2.9), values[1]);
  EXPECT_EQ(sample_keyframes(Interpolation::Step, ts, vs, 5.0), values[2]);
  EXPECT_EQ(sample_keyframes(Interpolation::Linear, ts, vs, 0.5), glm::dvec3(1, 2, 3));
  EXPECT_EQ(sample_keyframes(Interpolation::Linear, ts, vs, 2.5), glm::dvec3(0.5, 1, 9));
  EXPECT_EQ(sample_keyframes(Interpolation::Linear, ts, vs, -4.0), values[0]);
  EXPECT_EQ(sample_keyframes(Interpolation::Linear, ts, vs, 4.0), values[2]);
}

TEST(KeyframeSampling, CubicSplineReproducesCubicWithUnevenKeys) {
  // f(t) = t^3 - 2t with exact tangents at uneven keys: the glTF Hermite (tangents x dt) is exact.
  const auto f = [](double t) { return t * t * t - 2 * t; };
  const auto df = [](double t) { return 3 * t * t - 2; };
  const std::vector<double> times = {-1.0, -0.2, 0.5, 2.0};
  std::vector<double> values;
  for (double t : times) {
    values.push_back(df(t));  // in-tangent
    values.push_back(f(t));
    values.push_back(df(t));  // out-tangent
  }
  for (double t = -1.0; t <= 2.0; t += 0.01) {
    EXPECT_NEAR(sample_keyframes(Interpolation::CubicSpline, std::span<const double>(times),
                                 std::span<const double>(values), t),
                f(t), 1e-12)
        << t;
  }
  EXPECT_EQ(sample_keyframes(Interpolation::CubicSpline, std::span<const double>(times),
                             std::span<const double>(values), 9.0),
            f(2.0));
}

TEST(KeyframeSampling, Rotations) {
  const std::vector<double> times = {0.0, 2.0};
  const glm::dquat a = axis_angle_to_quat(glm::dvec3(0, 0, 1), 0.0);
  const glm::dquat b = axis_angle_to_quat(glm::dvec3(0, 0, 1), 1.0);
  const std::vector<glm::dquat> keys = {a, -b};  // second key written in the other hemisphere
  const glm::dquat m =
      sample_rotation_keyframes(Interpolation::Linear, std::span<const double>(times), std::span<const glm::dquat>(keys), 0.5);
  EXPECT_LT(quat_diff_up_to_sign(m, axis_angle_to_quat(glm::dvec3(0, 0, 1), 0.25)), 1e-15);
  // Asymmetric tangents (out of key 0: 0.3 z, in of key 1: 0.1 z), dt = 2. At t = 1, u = 0.5:
  // q = 0.5 a + 0.125 * 2 * 0.3 z + 0.5 b - 0.125 * 2 * 0.1 z, normalized (glTF Appendix C).
  const std::vector<glm::dquat> cubic = {glm::dquat(0, 0, 0, 0), a, glm::dquat(0, 0, 0, 0.3),
                                         glm::dquat(0, 0, 0, 0.1), b, glm::dquat(0, 0, 0, 0)};
  const glm::dquat c = sample_rotation_keyframes(Interpolation::CubicSpline, std::span<const double>(times),
                                                 std::span<const glm::dquat>(cubic), 1.0);
  const double cw = 0.5 * a.w + 0.5 * b.w, cz = 0.5 * b.z + 0.25 * 0.3 - 0.25 * 0.1;
  const double cl = std::hypot(cw, cz);
  EXPECT_LT(quat_diff_up_to_sign(c, glm::dquat(cw / cl, 0, 0, cz / cl)), 1e-15);
  EXPECT_LT(quat_diff_up_to_sign(
                sample_rotation_keyframes(Interpolation::CubicSpline, std::span<const double>(times),
                                          std::span<const glm::dquat>(cubic), 2.0),
                b),
            1e-15);
}

// --- Catmull-Rom ---------------------------------------------------------------------------------

TEST(CatmullRom, SegmentPassesThroughPointsWithHalfDifferenceTangents) {
  const glm::dvec3 p0(0, 0, 0), p1(1, 2, 0), p2(3, 1, 1), p3(4, 4, -2);
  EXPECT_EQ(catmull_rom(p0, p1, p2, p3, 0.0), p1);
  EXPECT_EQ(catmull_rom(p0, p1, p2, p3, 1.0), p2);
  EXPECT_LT(glm::length(catmull_rom_derivative(p0, p1, p2, p3, 0.0) - (p2 - p0) * 0.5), 1e-15);
  EXPECT_LT(glm::length(catmull_rom_derivative(p0, p1, p2, p3, 1.0) - (p3 - p1) * 0.5), 1e-15);
  // Textbook matrix form 0.5 [1 u u^2 u^3] M [p0 p1 p2 p3].
  for (double u = 0.0; u <= 1.0; u += 0.1) {
    const double u2 = u * u, u3 = u2 * u;
    const glm::dvec3 ref = 0.5 * (2.0 * p1 + (p2 - p0) * u + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * u2 +
                                  (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * u3);
    EXPECT_LT(glm::length(catmull_rom(p0, p1, p2, p3, u) - ref), 1e-14);
  }
  // Evenly spaced collinear points: uniform motion.
  EXPECT_NEAR(catmull_rom(0.0, 1.0, 2.0, 3.0, 0.3), 1.3, 1e-15);
}

TEST(CatmullRom, SplineThroughAllPointsC1) {
  const std::vector<glm::dvec3> pts = {{0, 0, 0}, {1, 0, 0}, {1.5, 1, 0}, {1.5, 3, 1}, {0, 4, 2}};
  const CatmullRomSpline sp(pts);
  EXPECT_EQ(sp.span_count(), 4u);
  for (std::size_t k = 0; k < pts.size(); ++k) {
    EXPECT_LT(glm::length(sp.position(double(k)) - pts[k]), 1e-15);
  }
  for (int k = 1; k < 4; ++k) {
    const double e = 1e-9;
    EXPECT_LT(glm::length(sp.derivative(k - e) - sp.derivative(k + e)), 1e-7);
  }
  EXPECT_LT(glm::length(sp.position(-1.0) - pts.front()), 1e-15);
  EXPECT_LT(glm::length(sp.position(9.0) - pts.back()), 1e-15);
  EXPECT_THROW(CatmullRomSpline({glm::dvec3(0)}), std::invalid_argument);
}

// --- ease curves ---------------------------------------------------------------------------------

TEST(Ease, EndpointsMonotonicSymmetry) {
  const Ease all[] = {Ease::Linear, Ease::SmoothStep, Ease::EaseIn, Ease::EaseOut, Ease::EaseInOut};
  for (Ease e : all) {
    EXPECT_EQ(apply_ease(e, 0.0), 0.0);
    EXPECT_EQ(apply_ease(e, 1.0), 1.0);
    EXPECT_EQ(apply_ease(e, -0.5), 0.0);
    EXPECT_EQ(apply_ease(e, 1.5), 1.0);
    double prev = 0;
    for (int i = 1; i <= 1000; ++i) {
      const double v = apply_ease(e, i / 1000.0);
      EXPECT_GE(v, prev);
      prev = v;
    }
  }
  for (double u = 0; u <= 1.0; u += 0.01) {
    EXPECT_NEAR(ease_smoothstep(1 - u), 1 - ease_smoothstep(u), 1e-15);
    EXPECT_NEAR(ease_in_out(1 - u), 1 - ease_in_out(u), 1e-15);
    EXPECT_NEAR(ease_out(u), 1 - ease_in(1 - u), 1e-15);
  }
  EXPECT_EQ(ease_in(0.5), 0.25);
  EXPECT_EQ(ease_out(0.5), 0.75);
  EXPECT_EQ(ease_smoothstep(0.5), 0.5);
  EXPECT_EQ(ease_in_out(0.25), 0.125);
  EXPECT_EQ(ease_linear(0.3), 0.3);
  // Slow start / stop: small slope at the ends.
  EXPECT_LT(ease_in(0.01), 0.001);
  EXPECT_GT(ease_out(0.01), 0.0199);
  EXPECT_LT(ease_smoothstep(0.01), 0.001);
}

TEST(CubicBezierTiming, LinearEndpointsAndCssEase) {
  const CubicBezierTiming<double> lin(0.25, 0.25, 0.75, 0.75);
  for (double x = 0; x <= 1; x += 0.05) {
    EXPECT_NEAR(lin(x), x, 1e-14);
  }
  const CubicBezierTiming<double> ease(0.25, 0.1, 0.25, 1.0);  // CSS "ease"
  EXPECT_EQ(ease(0.0), 0.0);
  EXPECT_NEAR(ease(1.0), 1.0, 1e-15);
  // Independent reference: bisection on a dense monotonic sampling of the Bezier.
  const auto bez = [](double p1, double p2, double s) {
    return 3 * (1 - s) * (1 - s) * s * p1 + 3 * (1 - s) * s * s * p2 + s * s * s;
  };
  for (double x = 0.05; x < 1.0; x += 0.05) {
    double lo = 0, hi = 1;
    for (int i = 0; i < 100; ++i) {
      const double m = 0.5 * (lo + hi);
      (bez(0.25, 0.25, m) < x ? lo : hi) = m;
    }
    EXPECT_NEAR(ease(x), bez(0.1, 1.0, 0.5 * (lo + hi)), 1e-12) << x;
    EXPECT_NEAR(ease.x_of(ease.solve_parameter(x)), x, 1e-14);
  }
  // Steep start (x1 = 0, Newton has a zero derivative at s = 0) and overshooting y.
  const CubicBezierTiming<double> steep(0.0, 0.9, 0.0, 1.0);
  const CubicBezierTiming<double> back(0.6, -0.3, 0.7, 1.4);
  for (double x = 0.0; x <= 1.0; x += 0.01) {
    EXPECT_NEAR(steep.x_of(steep.solve_parameter(x)), x, 1e-13);
    EXPECT_NEAR(back.x_of(back.solve_parameter(x)), x, 1e-13);
  }
  EXPECT_LT(back(0.2), 0.0);
  EXPECT_GT(back(0.9), 1.0);
  // CSS ease-in-out is point-symmetric.
  const CubicBezierTiming<double> io(0.42, 0.0, 0.58, 1.0);
  for (double x = 0; x <= 1; x += 0.05) {
    EXPECT_NEAR(io(1 - x), 1 - io(x), 1e-13);
  }
  const CubicBezierTiming<float> f(0.25f, 0.1f, 0.25f, 1.0f);
  EXPECT_NEAR(f(0.5f), ease(0.5), 1e-5);
}

// --- arc length ----------------------------------------------------------------------------------

glm::dvec3 helix(double t) {
  return {2.0 * std::cos(t), 2.0 * std::sin(t), 0.5 * t};
}
glm::dvec3 helix_d(double t) {
  return {-2.0 * std::sin(t), 2.0 * std::cos(t), 0.5};
}

// Largest relative deviation, over steps of equal requested distance ds, of the distance actually
// travelled along the curve. The travelled distance between parameters t_k and t_k+1 is measured
// independently of the table, as a sum of 64 sub-chords (chords alone would undercut sharp turns).
double speed_error(const std::function<glm::dvec3(double)>& curve, const std::function<double(double)>& param_of_distance,
                   double total, int steps) {
  const double ds = total / steps;
  double worst = 0;
  double t0 = param_of_distance(0.0);
  for (int k = 0; k < steps; ++k) {
    const double t1 = param_of_distance((k + 1) * ds);
    double arc = 0;
    glm::dvec3 prev = curve(t0);
    for (int i = 1; i <= 64; ++i) {
      const glm::dvec3 p = curve(t0 + (t1 - t0) * i / 64.0);
      arc += glm::length(p - prev);
      prev = p;
    }
    worst = std::max(worst, std::abs(arc / ds - 1.0));
    t0 = t1;
  }
  return worst;
}

TEST(ArcLength, HelixExactLength) {
  const ArcLengthTable table(helix, helix_d, 0.0, 12.0, 32);
  const double speed = std::sqrt(4.0 + 0.25);
  // Constant speed: Simpson is exact, 7e-15 achieved.
  EXPECT_NEAR(table.total_length(), speed * 12.0, 1e-13);
  for (double t = 0.0; t <= 12.0; t += 0.37) {
    EXPECT_NEAR(table.length_at(t), speed * t, 1e-13);
    EXPECT_NEAR(table.parameter_at(speed * t), t, 1e-13);
  }
  EXPECT_EQ(table.parameter_at(-1.0), 0.0);
  EXPECT_EQ(table.parameter_at(1e9), 12.0);
  // Without an analytic derivative (finite differences).
  const ArcLengthTable numeric(helix, nullptr, 0.0, 12.0, 32);
  EXPECT_NEAR(numeric.total_length(), speed * 12.0, 2e-7);  // 1.6e-8 achieved (difference error)
}

TEST(ArcLength, ConstantSpeedAlongNonUniformHelix) {
  // Parameter runs as t^2, so the raw speed varies by a factor of ~100 along the path.
  const auto c = [](double t) { return helix(t * t); };
  const auto dc = [](double t) { return helix_d(t * t) * (2.0 * t); };
  const ArcLengthTable table(c, dc, 0.0, 3.5, 64);
  const int steps = 2000;
  const double total = table.total_length();
  const double err = speed_error(c, [&](double s) { return table.parameter_at(s); }, total, steps);
  EXPECT_LT(err, 2e-6);  // 2e-7 achieved (the 64 sub-chords' own error); 2e-2 at tolerance 1e-5
  // Guard: stepping the raw parameter uniformly is far from constant speed.
  const double naive = speed_error(c, [&](double s) { return 3.5 * s / total; }, total, steps);
  EXPECT_GT(naive, 0.5);
}

TEST(ArcLength, ConstantSpeedAlongCatmullRomSpline) {
  // Unevenly spaced control points make the uniform spline parameter very non-uniform in distance.
  const CatmullRomSpline sp({{0, 0, 0}, {0.2, 0, 0}, {5, 1, 0}, {5.5, 4, 1}, {2, 6, 1}, {1.8, 6.1, 1.2}});
  const ArcLengthTable table = ArcLengthTable::for_spline(sp);
  const int steps = 3000;
  const double total = table.total_length();
  const auto curve = [&](double s) { return sp.position(s); };
  const double err = speed_error(curve, [&](double s) { return table.parameter_at(s); }, total, steps);
  EXPECT_LT(err, 5e-4);  // 5.2e-5 achieved (sub-chords at the sharp turn); 3e-2 at tolerance 1e-5
  const double end = sp.parameter_end();
  const double naive = speed_error(curve, [&](double s) { return end * s / total; }, total, steps);
  EXPECT_GT(naive, 0.1);
  // Total length is at least the polyline through the points and matches a fine chord sum.
  double chord_sum = 0;
  for (int i = 0; i < 200000; ++i) {
    chord_sum += glm::length(sp.position(end * (i + 1) / 200000.0) - sp.position(end * i / 200000.0));
  }
  EXPECT_NEAR(table.total_length(), chord_sum, 1e-9 * chord_sum);  // 8e-11 achieved
  // Ends.
  EXPECT_LT(glm::length(table.position_at_distance(0.0) - sp.points().front()), 1e-15);
  EXPECT_LT(glm::length(table.position_at_distance(table.total_length()) - sp.points().back()), 1e-14);
}

// Exact arc length of the parabola (t, t^2, 0) from 0 to t.
double parabola_length(double t) { return 0.5 * t * std::sqrt(1.0 + 4.0 * t * t) + 0.25 * std::asinh(2.0 * t); }

// Non-polynomial speeds (Simpson is not exact on them) with closed-form lengths; one span and 16,
// so that the integrator's own tolerance decides the error. Bounds are ~10x what the default
// tolerance 1e-10 achieves; tolerance 1e-5 misses them by orders of magnitude (in brackets).
TEST(ArcLength, ParabolaMatchesItsClosedForm) {
  const auto c = [](double t) { return glm::dvec3(t, t * t, 0.0); };
  const auto dc = [](double t) { return glm::dvec3(1.0, 2.0 * t, 0.0); };
  const ArcLengthTable one(c, dc, 0.0, 3.0, 1);
  const ArcLengthTable sixteen(c, dc, 0.0, 3.0, 16);
  EXPECT_NEAR(one.total_length(), parabola_length(3.0), 1e-13 * parabola_length(3.0));  // 1.1e-14 [6e-7]
  double length_err = 0.0, length_err16 = 0.0, param_err = 0.0;
  for (double t = 0.0; t <= 3.0; t += 0.0731) {
    length_err = std::max(length_err, std::abs(one.length_at(t) - parabola_length(t)));
    length_err16 = std::max(length_err16, std::abs(sixteen.length_at(t) - parabola_length(t)));
    param_err = std::max(param_err, std::abs(sixteen.parameter_at(parabola_length(t)) - t));
  }
  EXPECT_LT(length_err, 6e-11);    // 5.7e-12 [2.3e-5]
  EXPECT_LT(length_err16, 3e-12);  // 3.0e-13 [5.8e-9]
  EXPECT_LT(param_err, 4e-10);     // 3.6e-11 [8.6e-6]
  // Finite-difference derivative.
  const ArcLengthTable numeric(c, nullptr, 0.0, 3.0, 16);
  EXPECT_NEAR(numeric.total_length(), parabola_length(3.0), 3e-12);  // 3.4e-13 [2.3e-11]
}

TEST(ArcLength, CircleAtExponentialSpeedMatchesItsClosedForm) {
  // (cos e^t, sin e^t): speed e^t, length from 0 to t is e^t - 1.
  const auto c = [](double t) { return glm::dvec3(std::cos(std::exp(t)), std::sin(std::exp(t)), 0.0); };
  const auto dc = [](double t) {
    return glm::dvec3(-std::sin(std::exp(t)), std::cos(std::exp(t)), 0.0) * std::exp(t);
  };
  const ArcLengthTable one(c, dc, 0.0, 2.0, 1);
  const ArcLengthTable many(c, dc, 0.0, 2.0, 64);
  EXPECT_NEAR(one.total_length(), std::exp(2.0) - 1.0, 3e-14);  // 2.7e-15 [5e-8]
  double length_err = 0.0, param_err = 0.0;
  for (double t = 0.0; t <= 2.0; t += 0.0513) {
    length_err = std::max(length_err, std::abs(one.length_at(t) - (std::exp(t) - 1.0)));
    param_err = std::max(param_err, std::abs(many.parameter_at(std::exp(t) - 1.0) - t));
  }
  EXPECT_LT(length_err, 1e-13);  // 7.1e-15 [6e-7]
  EXPECT_LT(param_err, 4e-9);    // 3.5e-10 [3.4e-5]
}

}  // namespace
}  // namespace vkskin

// Cubic Bezier segments and the 8-point Gauss-Legendre rule (used by src/scene's paths).
TEST(CubicBezier, DerivativesAgreeWithDifferencesAndTheEnds) {
  const glm::dvec3 b0(0, 0, 0), b1(1, 2, 0), b2(3, -1, 1), b3(4, 0, 2);
  EXPECT_EQ(vkskin::cubic_bezier(b0, b1, b2, b3, 0.0), b0);
  EXPECT_EQ(vkskin::cubic_bezier(b0, b1, b2, b3, 1.0), b3);
  // End tangents 3 (b1 - b0) and 3 (b3 - b2).
  EXPECT_EQ(vkskin::cubic_bezier_derivative(b0, b1, b2, b3, 0.0), (b1 - b0) * 3.0);
  EXPECT_EQ(vkskin::cubic_bezier_derivative(b0, b1, b2, b3, 1.0), (b3 - b2) * 3.0);
  const double h = 1e-5;
  for (double u : {0.1, 0.4, 0.77}) {
    const glm::dvec3 d1 = (vkskin::cubic_bezier(b0, b1, b2, b3, u + h) - vkskin::cubic_bezier(b0, b1, b2, b3, u - h)) / (2 * h);
    EXPECT_LT(glm::length(d1 - vkskin::cubic_bezier_derivative(b0, b1, b2, b3, u)), 1e-8);
    const glm::dvec3 d2 = (vkskin::cubic_bezier_derivative(b0, b1, b2, b3, u + h) -
                           vkskin::cubic_bezier_derivative(b0, b1, b2, b3, u - h)) / (2 * h);
    EXPECT_LT(glm::length(d2 - vkskin::cubic_bezier_second_derivative(b0, b1, b2, b3, u)), 1e-7);
    const glm::dvec3 d3 = (vkskin::cubic_bezier_second_derivative(b0, b1, b2, b3, u + h) -
                           vkskin::cubic_bezier_second_derivative(b0, b1, b2, b3, u - h)) / (2 * h);
    EXPECT_LT(glm::length(d3 - vkskin::cubic_bezier_third_derivative<glm::dvec3, double>(b0, b1, b2, b3)), 1e-6);
  }
}

TEST(GaussLegendre8, ExactUpToDegree15) {
  // integral_{-1}^{2} x^k dx = (2^(k+1) - (-1)^(k+1)) / (k + 1).
  for (int k = 0; k <= 15; ++k) {
    const double got = vkskin::gauss_legendre_8([k](double x) { return std::pow(x, k); }, -1.0, 2.0);
    const double want = (std::pow(2.0, k + 1) - std::pow(-1.0, k + 1)) / (k + 1);
    EXPECT_NEAR(got, want, 1e-12 * std::max(1.0, std::abs(want))) << k;
  }
  // Degree 16 is not exact any more: the rule really has 8 points.
  const double x16 = vkskin::gauss_legendre_8([](double x) { return std::pow(x, 16); }, -1.0, 1.0);
  EXPECT_GT(std::abs(x16 - 2.0 / 17.0), 1e-6);
}
