// SPDX-License-Identifier: MIT
// Speed profiles, end modes and the agent transform (SPEC 10), by hand and against integrals.
#include "vkskin/model/error.hpp"
#include "vkskin/scene/motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace vkskin;
using namespace vkskin::scene;

namespace {

// integral_0^t v by composite Simpson with many intervals (v is smooth per phase; the breakpoints
// between phases are included as interval ends by choosing t on them or integrating per phase).
double integral_of_speed(const MotionProfile& p, double t0, double t1, int n = 20000) {
  const double h = (t1 - t0) / n;
  double sum = sample_motion(p, t0).speed + sample_motion(p, t1).speed;
  for (int i = 1; i < n; ++i) sum += (i % 2 ? 4.0 : 2.0) * sample_motion(p, t0 + i * h).speed;
  return sum * h / 3.0;
}

TEST(SceneMotion, RampShapesHaveMeanOneHalfAndTheirIntegrals) {
  for (Ramp r : {Ramp::Linear, Ramp::Sine, Ramp::SmoothStep}) {
    SCOPED_TRACE(ramp_name(r));
    EXPECT_EQ(ramp_shape(r, 0.0), 0.0);
    EXPECT_NEAR(ramp_shape(r, 1.0), 1.0, 1e-15);
    EXPECT_NEAR(ramp_integral(r, 1.0), 0.5, 1e-15);
    // R(x) against Simpson's rule of r over [0, x].
    for (double x : {0.1, 0.37, 0.5, 0.8, 1.0}) {
      const int n = 2000;
      double sum = ramp_shape(r, 0.0) + ramp_shape(r, x);
      for (int i = 1; i < n; ++i) sum += (i % 2 ? 4.0 : 2.0) * ramp_shape(r, x * i / n);
      EXPECT_NEAR(ramp_integral(r, x), sum * x / n / 3.0, 1e-13) << x;
    }
  }
  // The shapes themselves at x = 1/4.
  EXPECT_DOUBLE_EQ(ramp_shape(Ramp::Linear, 0.25), 0.25);
  EXPECT_NEAR(ramp_shape(Ramp::Sine, 0.25), (1.0 - std::sqrt(0.5)) / 2.0, 1e-16);
  EXPECT_DOUBLE_EQ(ramp_shape(Ramp::SmoothStep, 0.25), 3.0 / 16.0 - 2.0 / 64.0);
}

TEST(SceneMotion, DistanceIsTheIntegralOfSpeedForEachRamp) {
  for (Ramp r : {Ramp::Linear, Ramp::Sine, Ramp::SmoothStep}) {
    SCOPED_TRACE(ramp_name(r));
    const MotionProfile p = make_motion_profile({2.0, 1.5, 2.5, r}, EndMode::Stop, 0.5, 20.0);
    EXPECT_FALSE(p.cruise_lowered);
    // Phases: start 0.5, ramp in to 2.0, cruise (20 - 2 * (1.5 + 2.5) / 2) / 2 = 8 s to 10.0, ramp
    // out to 12.5.
    EXPECT_NEAR(p.cruise_time, 8.0, 1e-14);
    EXPECT_NEAR(p.end_time, 12.5, 1e-14);
    const double breaks[] = {0.0, 0.5, 2.0, 10.0, 12.5, 14.0};
    double acc = 0.0;
    for (int k = 0; k + 1 < 6; ++k) {
      acc += integral_of_speed(p, breaks[k], breaks[k + 1]);
      EXPECT_NEAR(sample_motion(p, breaks[k + 1]).travelled, acc, 1e-10) << breaks[k + 1];
    }
    // Inside a phase too (integrated phase by phase: the linear ramp's kinks would cost Simpson
    // its order).
    for (double t : {1.1, 4.0, 11.3}) {
      double inside = 0.0;
      for (int k = 0; k + 1 < 6 && breaks[k] < t; ++k) inside += integral_of_speed(p, breaks[k], std::min(t, breaks[k + 1]));
      EXPECT_NEAR(sample_motion(p, t).distance, inside, 1e-9) << t;
    }
  }
}

TEST(SceneMotion, StopArrivesExactlyAtThePathLength) {
  const MotionProfile p = make_motion_profile({1.5, 1.0, 1.2, Ramp::Linear}, EndMode::Stop, 0.0, 10.605551275463988);
  EXPECT_EQ(sample_motion(p, p.end_time).distance, p.length);
  EXPECT_EQ(sample_motion(p, p.end_time + 100.0).distance, p.length);
  EXPECT_EQ(sample_motion(p, p.end_time + 100.0).speed, 0.0);
  EXPECT_NEAR(sample_motion(p, p.end_time - 1e-9).distance, p.length, 1e-12);
  EXPECT_LT(sample_motion(p, p.end_time - 1e-3).distance, p.length);
  // Before the start: at rest at d = 0.
  const MotionProfile late = make_motion_profile({1.5, 1.0, 1.2, Ramp::Sine}, EndMode::Stop, 3.0, 10.0);
  EXPECT_EQ(sample_motion(late, 2.9).distance, 0.0);
  EXPECT_EQ(sample_motion(late, 3.0).speed, 0.0);
  EXPECT_GT(sample_motion(late, 3.1).distance, 0.0);
}

TEST(SceneMotion, ShortPathLowersCruise) {
  // L = 1, ramps of 1 s + 1 s at cruise 5 would cover 5 m: cruise drops to 2 L / 2 = 1 m/s.
  const MotionProfile p = make_motion_profile({5.0, 1.0, 1.0, Ramp::Sine}, EndMode::Stop, 0.0, 1.0);
  EXPECT_TRUE(p.cruise_lowered);
  EXPECT_DOUBLE_EQ(p.cruise, 1.0);
  EXPECT_EQ(p.cruise_time, 0.0);
  EXPECT_DOUBLE_EQ(p.end_time, 2.0);
  EXPECT_NEAR(sample_motion(p, 1.0).speed, 1.0, 1e-15);   // the peak, between the ramps
  EXPECT_NEAR(sample_motion(p, 1.0).distance, 0.5, 1e-15);
  EXPECT_EQ(sample_motion(p, 2.0).distance, 1.0);
  // Unequal ramps: 2 L / (T_in + T_out).
  const MotionProfile q = make_motion_profile({5.0, 0.5, 1.5, Ramp::Linear}, EndMode::Stop, 0.0, 3.0);
  EXPECT_DOUBLE_EQ(q.cruise, 3.0);
  EXPECT_NEAR(sample_motion(q, 0.5).distance, 0.75, 1e-15);
  // Just long enough: not lowered.
  EXPECT_FALSE(make_motion_profile({2.0, 1.0, 1.0, Ramp::Linear}, EndMode::Stop, 0.0, 2.0).cruise_lowered);
}

TEST(SceneMotion, LoopAndPingPongWrap) {
  // L = 4, cruise 1 from t = 0 without a ramp: s = t.
  const MotionProfile loop = make_motion_profile({1.0, 0.0, 3.0, Ramp::Linear}, EndMode::Loop, 0.0, 4.0);
  EXPECT_EQ(loop.ease_out, 0.0);  // unused
  EXPECT_TRUE(std::isinf(loop.end_time));
  EXPECT_DOUBLE_EQ(sample_motion(loop, 5.0).distance, 1.0);
  EXPECT_DOUBLE_EQ(sample_motion(loop, 5.0).travelled, 5.0);
  EXPECT_DOUBLE_EQ(sample_motion(loop, 11.5).distance, 3.5);
  EXPECT_EQ(sample_motion(loop, 8.0).distance, 0.0);
  EXPECT_EQ(sample_motion(loop, 5.0).direction, 1);
  const MotionProfile pp = make_motion_profile({1.0, 0.0, 3.0, Ramp::Linear}, EndMode::PingPong, 0.0, 4.0);
  EXPECT_DOUBLE_EQ(sample_motion(pp, 3.0).distance, 3.0);
  EXPECT_EQ(sample_motion(pp, 3.0).direction, 1);
  EXPECT_DOUBLE_EQ(sample_motion(pp, 5.0).distance, 3.0);
  EXPECT_EQ(sample_motion(pp, 5.0).direction, -1);
  EXPECT_DOUBLE_EQ(sample_motion(pp, 9.0).distance, 1.0);
  EXPECT_EQ(sample_motion(pp, 9.0).direction, 1);
  EXPECT_DOUBLE_EQ(sample_motion(pp, 9.0).speed, 1.0);
  // With a ramp in: s = c T_in / 2 + c (tau - T_in).
  const MotionProfile ramped = make_motion_profile({2.0, 1.0, 0.0, Ramp::Sine}, EndMode::Loop, 1.0, 3.0);
  EXPECT_DOUBLE_EQ(sample_motion(ramped, 4.0).travelled, 1.0 + 2.0 * 2.0);
  EXPECT_NEAR(sample_motion(ramped, 4.0).distance, 2.0, 1e-15);
}

TEST(SceneMotion, BadSpeedsAreErrors) {
  auto problem = [](SpeedSpec s, double start = 0.0) -> std::string {
    try {
      make_motion_profile(s, EndMode::Stop, start, 1.0);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(problem({-1.0, 0, 0, Ramp::Linear}), "speed.cruise: must be a finite number in [0.001, 1000] m/s, got -1");
  EXPECT_EQ(problem({NAN, 0, 0, Ramp::Linear}), "speed.cruise: must be a finite number in [0.001, 1000] m/s, got nan");
  EXPECT_EQ(problem({1.0, -1, 0, Ramp::Linear}), "speed.ease_in: must be a finite number in [0, 10000] s, got -1");
  EXPECT_EQ(problem({1.0, 0, INFINITY, Ramp::Linear}), "speed.ease_out: must be a finite number in [0, 10000] s, got inf");
  EXPECT_EQ(problem({1.0, 0, 0, Ramp::Linear}, -2.0), "start: must be a finite number in [0, 10000] s, got -2");
  EXPECT_EQ(problem({1e10, 0, 0, Ramp::Linear}), "speed.cruise: must be a finite number in [0.001, 1000] m/s, got 1e+10");
}

TEST(SceneMotion, AgentWorldTurnsForwardOntoTheDirection) {
  // Forward +z onto +x: Ry(pi / 2); the world's third column (the image of +z) is +x * scale.
  const glm::dvec2 cs = heading_rotation({0, 1}, {1, 0});
  EXPECT_NEAR(cs.x, 0.0, 1e-16);
  EXPECT_NEAR(cs.y, 1.0, 1e-16);
  const glm::dmat4 w = agent_world({1, 2, 3}, cs, 0.5);
  EXPECT_NEAR(w[2][0], 0.5, 1e-16);
  EXPECT_NEAR(w[2][2], 0.0, 1e-16);
  EXPECT_NEAR(w[0][2], -0.5, 1e-16);  // +x goes to -z
  EXPECT_EQ(w[1][1], 0.5);
  EXPECT_EQ(glm::dvec3(w[3]), glm::dvec3(1, 2, 3));
  // General: forward f (model space) is mapped onto the direction d.
  const glm::dvec2 f = glm::normalize(glm::dvec2(1, -2)), d = glm::normalize(glm::dvec2(-3, 1));
  const glm::dmat4 m = agent_world({0, 0, 0}, heading_rotation(f, d), 1.0);
  const glm::dvec4 out = m * glm::dvec4(f.x, 0, f.y, 0);
  EXPECT_NEAR(out.x, d.x, 1e-15);
  EXPECT_NEAR(out.z, d.y, 1e-15);
  EXPECT_NEAR(glm::determinant(glm::dmat3(m)), 1.0, 1e-15);  // a rotation, not a mirror
  // No direction anywhere: heading 0.
  EXPECT_EQ(heading_rotation(f, {0, 0}), glm::dvec2(1, 0));
}

}  // namespace
