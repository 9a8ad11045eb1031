// SPDX-License-Identifier: MIT
#include "vkskin/math/quat.hpp"
#include "vkskin/math/rotation.hpp"
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace vkskin {
namespace {

using test::max_abs_diff;
using test::quat_diff_up_to_sign;

const glm::dquat kOne(1, 0, 0, 0);
const glm::dquat kI(0, 1, 0, 0);
const glm::dquat kJ(0, 0, 1, 0);
const glm::dquat kK(0, 0, 0, 1);

void expect_quat_eq(const glm::dquat& a, double x, double y, double z, double w, double tol = 0.0) {
  EXPECT_NEAR(a.x, x, tol);
  EXPECT_NEAR(a.y, y, tol);
  EXPECT_NEAR(a.z, z, tol);
  EXPECT_NEAR(a.w, w, tol);
}

TEST(QuatStorage, XyzwOrderNotGlmConstructorOrder) {
  const glm::dquat q = quat_from_xyzw(1.0, 2.0, 3.0, 4.0);
  EXPECT_EQ(q.x, 1.0);
  EXPECT_EQ(q.y, 2.0);
  EXPECT_EQ(q.z, 3.0);
  EXPECT_EQ(q.w, 4.0);
  // GLM keeps x, y, z, w in memory.
  const double* mem = &q.x;
  EXPECT_EQ(mem[0], 1.0);
  EXPECT_EQ(mem[3], 4.0);
  const glm::dvec4 v = quat_to_xyzw(q);
  EXPECT_EQ(v, glm::dvec4(1, 2, 3, 4));
  const glm::dquat r = quat_from_vec4(glm::dvec4(5, 6, 7, 8));
  EXPECT_EQ(r.x, 5.0);
  EXPECT_EQ(r.w, 8.0);
}

TEST(QuatProduct, MultiplicationTable) {
  expect_quat_eq(quat_mul(kI, kJ), 0, 0, 1, 0);    // i j = k
  expect_quat_eq(quat_mul(kJ, kK), 1, 0, 0, 0);    // j k = i
  expect_quat_eq(quat_mul(kK, kI), 0, 1, 0, 0);    // k i = j
  expect_quat_eq(quat_mul(kJ, kI), 0, 0, -1, 0);   // j i = -k
  expect_quat_eq(quat_mul(kK, kJ), -1, 0, 0, 0);   // k j = -i
  expect_quat_eq(quat_mul(kI, kK), 0, -1, 0, 0);   // i k = -j
  expect_quat_eq(quat_mul(kI, kI), 0, 0, 0, -1);   // i^2 = -1
  expect_quat_eq(quat_mul(kJ, kJ), 0, 0, 0, -1);
  expect_quat_eq(quat_mul(kK, kK), 0, 0, 0, -1);
  expect_quat_eq(quat_mul(quat_mul(kI, kJ), kK), 0, 0, 0, -1);  // i j k = -1
  expect_quat_eq(quat_mul(kOne, kI), 1, 0, 0, 0);
  expect_quat_eq(quat_mul(kK, kOne), 0, 0, 1, 0);
}

TEST(QuatProduct, MatchesScalarVectorForm) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int n = 0; n < 1000; ++n) {
    const double s1 = u(rng), s2 = u(rng);
    const glm::dvec3 v1(u(rng), u(rng), u(rng)), v2(u(rng), u(rng), u(rng));
    // (s1, v1)(s2, v2) = (s1 s2 - v1.v2, s1 v2 + s2 v1 + v1 x v2)
    const double w = s1 * s2 - glm::dot(v1, v2);
    const glm::dvec3 v = s1 * v2 + s2 * v1 + glm::cross(v1, v2);
    const glm::dquat p = quat_mul(glm::dquat(s1, v1.x, v1.y, v1.z), glm::dquat(s2, v2.x, v2.y, v2.z));
    expect_quat_eq(p, v.x, v.y, v.z, w, 1e-12);
  }
}

TEST(QuatProduct, NotCommutative) {
  std::mt19937_64 rng(12);
  int differing = 0;
  for (int n = 0; n < 100; ++n) {
    const glm::dquat a = test::random_quat(rng), b = test::random_quat(rng);
    const glm::dquat ab = quat_mul(a, b), ba = quat_mul(b, a);
    // The real parts agree; the vector parts differ by 2 (va x vb).
    EXPECT_NEAR(ab.w, ba.w, 1e-12);
    const glm::dvec3 d = quat_vector_part(ab) - quat_vector_part(ba);
    const glm::dvec3 expected = 2.0 * glm::cross(quat_vector_part(a), quat_vector_part(b));
    EXPECT_NEAR(glm::length(d - expected), 0.0, 1e-12);
    if (glm::length(d) > 1e-3) {
      ++differing;
    }
  }
  EXPECT_GT(differing, 90);
}

TEST(QuatBasics, ConjugateInverseNormalize) {
  const glm::dquat q(2.0, -1.0, 0.5, 3.0);  // w, x, y, z; not unit
  expect_quat_eq(quat_conjugate(q), 1.0, -0.5, -3.0, 2.0);
  expect_quat_eq(quat_mul(q, quat_inverse(q)), 0, 0, 0, 1, 1e-15);
  expect_quat_eq(quat_mul(quat_inverse(q), q), 0, 0, 0, 1, 1e-15);
  const glm::dquat n = quat_normalize(q);
  EXPECT_NEAR(quat_length(n), 1.0, 1e-15);
  const double l = std::sqrt(4.0 + 1.0 + 0.25 + 9.0);
  expect_quat_eq(n, -1.0 / l, 0.5 / l, 3.0 / l, 2.0 / l, 1e-15);
  expect_quat_eq(quat_normalize(glm::dquat(0, 0, 0, 0)), 0, 0, 0, 1);
  // The inverse of a unit quaternion is its conjugate.
  const glm::dquat c = quat_conjugate(n);
  expect_quat_eq(quat_inverse(n), c.x, c.y, c.z, c.w, 1e-15);
}

TEST(QuatRotate, QuarterTurnsFollowRightHandRule) {
  const double h = std::sqrt(0.5);
  const glm::dquat rz(h, 0, 0, h);  // 90 degrees about z
  const glm::dvec3 x = quat_rotate(rz, glm::dvec3(1, 0, 0));
  EXPECT_NEAR(x.x, 0, 1e-15);
  EXPECT_NEAR(x.y, 1, 1e-15);
  EXPECT_NEAR(x.z, 0, 1e-15);
  const glm::dquat rx(h, h, 0, 0);  // 90 degrees about x: y -> z
  const glm::dvec3 y = quat_rotate(rx, glm::dvec3(0, 1, 0));
  EXPECT_NEAR(y.z, 1, 1e-15);
  const glm::dquat ry(h, 0, h, 0);  // 90 degrees about y: z -> x
  const glm::dvec3 z = quat_rotate(ry, glm::dvec3(0, 0, 1));
  EXPECT_NEAR(z.x, 1, 1e-15);
}

TEST(QuatRotate, EqualsSandwichProductAndMatrix) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int n = 0; n < 2000; ++n) {
    const glm::dquat q = test::random_quat(rng);
    const glm::dvec3 v(u(rng), u(rng), u(rng));
    const glm::dquat s = quat_mul(quat_mul(q, quat_pure(v)), quat_conjugate(q));
    const glm::dvec3 r = quat_rotate(q, v);
    EXPECT_NEAR(s.w, 0.0, 1e-13);
    EXPECT_NEAR(glm::length(r - quat_vector_part(s)), 0.0, 1e-13);
    EXPECT_NEAR(glm::length(r - test::ref_quat_matrix(q) * v), 0.0, 1e-13);
    // q and -q rotate identically.
    EXPECT_NEAR(glm::length(r - quat_rotate(-q, v)), 0.0, 1e-13);
  }
}

TEST(QuatRotate, ProductComposesRotations) {
  std::mt19937_64 rng(14);
  for (int n = 0; n < 500; ++n) {
    const glm::dquat a = test::random_quat(rng), b = test::random_quat(rng);
    const glm::dvec3 v = test::random_unit(rng);
    // (a b) v = a (b v): b applies first.
    EXPECT_NEAR(glm::length(quat_rotate(quat_mul(a, b), v) - quat_rotate(a, quat_rotate(b, v))), 0.0, 1e-13);
  }
}

// --- slerp ---------------------------------------------------------------------------------------

glm::dquat rot_z(double t) {
  return glm::dquat(std::cos(t / 2), 0, 0, std::sin(t / 2));
}

TEST(Slerp, EndpointsAndMidpoint) {
  std::mt19937_64 rng(15);
  for (int n = 0; n < 500; ++n) {
    const glm::dquat a = test::random_quat(rng);
    glm::dquat b = test::random_quat(rng);
    if (quat_dot(a, b) < 0) {
      b = -b;
    }
    EXPECT_LT(quat_diff_up_to_sign(slerp_shortest(a, b, 0.0), a), 1e-14);
    EXPECT_LT(quat_diff_up_to_sign(slerp_shortest(a, b, 1.0), b), 1e-14);
    // Midpoint: the normalized sum (bisector on the sphere).
    const glm::dquat mid = quat_normalize(a + b);
    EXPECT_LT(quat_diff_up_to_sign(slerp_shortest(a, b, 0.5), mid), 1e-14);
  }
  // Closed form about one axis: slerp(Rz(0), Rz(t), u) = Rz(u t).
  for (double u : {0.0, 0.1, 0.25, 0.5, 0.9, 1.0}) {
    EXPECT_LT(quat_diff_up_to_sign(slerp_shortest(rot_z(0.0), rot_z(2.0), u), rot_z(2.0 * u)), 1e-15);
  }
}

TEST(Slerp, ConstantAngularVelocity) {
  std::mt19937_64 rng(16);
  for (int n = 0; n < 50; ++n) {
    const glm::dquat a = test::random_quat(rng), b = test::random_quat(rng);
    const double total = quat_rotation_angle_between(a, b);
    const int steps = 64;
    for (int k = 0; k < steps; ++k) {
      const glm::dquat q0 = slerp_shortest(a, b, double(k) / steps);
      const glm::dquat q1 = slerp_shortest(a, b, double(k + 1) / steps);
      // Relative rotation angle via the library-independent 2 acos|dot|.
      const double step = 2.0 * std::acos(std::min(1.0, std::abs(quat_dot(q0, q1))));
      EXPECT_NEAR(step, total / steps, 1e-12);  // 9.4e-14 achieved
    }
  }
}

TEST(Slerp, NlerpIsNotConstantVelocity) {
  // Guard for the test above: nlerp follows the same arc at non-uniform speed.
  const glm::dquat a = rot_z(0.0), b = rot_z(3.0);
  const auto angle = [](const glm::dquat& p, const glm::dquat& q) {
    return 2.0 * std::acos(std::min(1.0, std::abs(quat_dot(p, q))));
  };
  const double first = angle(nlerp_shortest(a, b, 0.0), nlerp_shortest(a, b, 0.1));
  const double middle = angle(nlerp_shortest(a, b, 0.45), nlerp_shortest(a, b, 0.55));
  EXPECT_GT(std::abs(first - middle), 0.05);
  EXPECT_LT(quat_diff_up_to_sign(nlerp_shortest(a, b, 0.5), rot_z(1.5)), 1e-15);
  EXPECT_LT(quat_diff_up_to_sign(nlerp_shortest(a, -b, 1.0), b), 1e-15);
}

TEST(Slerp, TakesShorterArc) {
  // Rz(0.2) written as its negative: the shorter path still goes through Rz(0.1), not Rz(0.1 + pi).
  const glm::dquat a = rot_z(0.0);
  const glm::dquat b = -rot_z(0.2);
  const glm::dquat m = slerp_shortest(a, b, 0.5);
  EXPECT_LT(quat_diff_up_to_sign(m, rot_z(0.1)), 1e-15);
  // Rotations 350 degrees apart as written are 10 degrees apart.
  const double d = glm::radians(350.0);
  const glm::dquat q = slerp_shortest(rot_z(0.0), rot_z(d), 0.5);
  EXPECT_LT(quat_diff_up_to_sign(q, rot_z(glm::radians(-5.0))), 1e-14);
}

TEST(Slerp, AntipodalIshInputs) {
  std::mt19937_64 rng(17);
  for (int n = 0; n < 200; ++n) {
    const glm::dquat a = test::random_quat(rng);
    const glm::dvec3 axis = test::random_unit(rng);
    // b = -(a * tiny rotation): almost antipodal in 4D, almost the same rotation.
    const double eps = 1e-9;
    const glm::dquat tiny = axis_angle_to_quat(axis, eps);
    const glm::dquat b = -quat_mul(a, tiny);
    const glm::dquat m = slerp_shortest(a, b, 0.5);
    EXPECT_NEAR(quat_length(m), 1.0, 1e-15);
    EXPECT_LT(quat_diff_up_to_sign(m, quat_mul(a, axis_angle_to_quat(axis, eps / 2))), 1e-15);
  }
}

TEST(Slerp, NearIdenticalInputsKeepRelativePrecision) {
  // 1e-7 rad apart: the midpoint must sit at 5e-8 rad from a to 6 digits, which needs a stable
  // small-angle formula (acos(dot) alone gives ~1e-8 absolute error here).
  const glm::dvec3 axis = glm::normalize(glm::dvec3(1, 2, 3));
  const glm::dquat a = axis_angle_to_quat(glm::dvec3(0, 1, 0), 0.7);
  for (double eps : {1e-7, 1e-9, 1e-12}) {
    const glm::dquat b = quat_mul(a, axis_angle_to_quat(axis, eps));
    for (double u : {0.25, 0.5, 0.75}) {
      const glm::dquat m = slerp_shortest(a, b, u);
      const glm::dvec3 rv = quat_to_rotation_vector(quat_mul(quat_conjugate(a), m));
      EXPECT_NEAR(glm::length(rv - axis * (u * eps)), 0.0, std::max(1e-6 * eps, 4e-16)) << eps << " " << u;
    }
  }
  // Identical inputs.
  EXPECT_LT(quat_diff_up_to_sign(slerp_shortest(a, a, 0.3), a), 1e-16);
}

TEST(Slerp, NearHalfTurnApart) {
  // Rotations about 179.9 degrees apart (4D angle near pi / 2).
  const double t = glm::radians(179.9);
  for (double u : {0.0, 0.3, 0.5, 1.0}) {
    EXPECT_LT(quat_diff_up_to_sign(slerp_shortest(rot_z(0.0), rot_z(t), u), rot_z(u * t)), 1e-14);
  }
}

TEST(Slerp, FloatInstantiation) {
  const glm::quat a(1, 0, 0, 0);
  const glm::quat b(std::cos(0.5f), 0, std::sin(0.5f), 0);
  const glm::quat m = slerp_shortest(a, b, 0.5f);
  EXPECT_NEAR(m.w, std::cos(0.25f), 1e-6f);
  EXPECT_NEAR(m.y, std::sin(0.25f), 1e-6f);
}

// --- log / exp / pow -----------------------------------------------------------------------------

TEST(QuatLogExp, ClosedForm) {
  const glm::dvec3 k = glm::normalize(glm::dvec3(1, -2, 2));
  const double t = 1.3;
  const glm::dquat q = axis_angle_to_quat(k, t);
  const glm::dquat l = quat_log(q);
  EXPECT_NEAR(l.w, 0.0, 1e-15);
  EXPECT_NEAR(glm::length(quat_vector_part(l) - k * (t / 2)), 0.0, 1e-15);
  // exp(0, v) = (cos|v|, sin|v| v/|v|)
  const glm::dquat e = quat_exp(glm::dquat(0.0, 0.3, 0.0, 0.4));
  expect_quat_eq(e, std::sin(0.5) * 0.6, 0.0, std::sin(0.5) * 0.8, std::cos(0.5), 1e-15);
  // exp of a real quaternion is e^w.
  expect_quat_eq(quat_exp(glm::dquat(1.0, 0, 0, 0)), 0, 0, 0, std::exp(1.0), 1e-15);
  // log of -1: a half turn, the documented axis x.
  const glm::dquat lm = quat_log(glm::dquat(-1, 0, 0, 0));
  expect_quat_eq(lm, glm::pi<double>(), 0, 0, 0, 1e-15);
  expect_quat_eq(quat_exp(lm), 0, 0, 0, -1, 1e-15);
}

TEST(QuatLogExp, SmallAnglesAroundSeriesCutover) {
  // exp(0, v) = (cos|v|, v sin|v| / |v|) with full relative precision on both sides of the series switch.
  const glm::dvec3 dir = glm::normalize(glm::dvec3(3, -1, 2));
  for (double a : {1e-8, 1e-5, 5e-5, 9.9e-5, 1.01e-4, 3e-4}) {
    const glm::dquat e = quat_exp(quat_pure(dir * a));
    EXPECT_NEAR(glm::length(quat_vector_part(e) - dir * std::sin(a)), 0.0, 1e-15 * a) << a;
    EXPECT_NEAR(e.w, std::cos(a), 1e-16) << a;
    // log undoes it.
    EXPECT_NEAR(glm::length(quat_log_unit(e) - dir * a), 0.0, 1e-15 * a) << a;
  }
}

TEST(QuatLogExp, RoundTrip) {
  std::mt19937_64 rng(18);
  std::uniform_real_distribution<double> s(0.2, 3.0);
  for (int n = 0; n < 2000; ++n) {
    glm::dquat q = test::random_quat(rng);
    if (n % 2 == 1) {
      q = q * s(rng);  // non-unit
    }
    const glm::dquat r = quat_exp(quat_log(q));
    EXPECT_LT(std::abs(r.w - q.w) + glm::length(quat_vector_part(r) - quat_vector_part(q)), 1e-13);
  }
  // Tiny rotations.
  const glm::dquat tiny = axis_angle_to_quat(glm::dvec3(0, 0, 1), 1e-10);
  EXPECT_NEAR(quat_log_unit(tiny).z, 0.5e-10, 1e-25);
  EXPECT_LT(quat_diff_up_to_sign(quat_exp_pure(quat_log_unit(tiny)), tiny), 1e-17);
}

TEST(QuatLogExp, Pow) {
  std::mt19937_64 rng(19);
  for (int n = 0; n < 500; ++n) {
    const glm::dquat q = test::random_quat(rng);
    const glm::dquat h = quat_pow(q, 0.5);
    EXPECT_LT(quat_diff_up_to_sign(quat_mul(h, h), q), 1e-13);
    const glm::dquat c = quat_pow(q, 1.0 / 3.0);
    EXPECT_LT(quat_diff_up_to_sign(quat_mul(quat_mul(c, c), c), q), 1e-13);
    EXPECT_LT(quat_diff_up_to_sign(quat_pow(q, 1.0), q), 1e-14);
    EXPECT_LT(quat_diff_up_to_sign(quat_pow(q, 0.0), kOne), 1e-15);
  }
  // pow scales the angle about the same axis.
  EXPECT_LT(quat_diff_up_to_sign(quat_pow(rot_z(0.6), 2.5), rot_z(1.5)), 1e-15);
}

// --- Hermite / TRS -------------------------------------------------------------------------------

TEST(Hermite, EndsAndDerivative) {
  const glm::dvec3 p0(1, 2, 3), m0(-1, 0.5, 2), p1(4, -1, 0), m1(0.3, 3, -2);
  EXPECT_EQ(hermite(p0, m0, p1, m1, 0.0), p0);
  EXPECT_EQ(hermite(p0, m0, p1, m1, 1.0), p1);
  EXPECT_EQ(hermite_derivative(p0, m0, p1, m1, 0.0), m0);
  EXPECT_EQ(hermite_derivative(p0, m0, p1, m1, 1.0), m1);
  for (double u = 0.05; u < 1.0; u += 0.1) {
    const double h = 1e-6;
    const glm::dvec3 fd = (hermite(p0, m0, p1, m1, u + h) - hermite(p0, m0, p1, m1, u - h)) / (2 * h);
    EXPECT_NEAR(glm::length(fd - hermite_derivative(p0, m0, p1, m1, u)), 0.0, 1e-8);
  }
  // A cubic is reproduced exactly: f(u) = u^3 has f(0)=0, f'(0)=0, f(1)=1, f'(1)=3.
  for (double u = 0.0; u <= 1.0; u += 0.125) {
    EXPECT_NEAR(hermite(0.0, 0.0, 1.0, 3.0, u), u * u * u, 1e-15);
  }
}

TEST(TrsMatrix, AppliesScaleThenRotationThenTranslation) {
  const double h = std::sqrt(0.5);
  const glm::dmat4 m = trs_matrix(glm::dvec3(10, 20, 30), glm::dquat(h, 0, 0, h), glm::dvec3(2, 3, 4));
  // (1, 1, 1) -> scale (2, 3, 4) -> Rz(90): (-3, 2, 4) -> translate.
  const glm::dvec4 p = m * glm::dvec4(1, 1, 1, 1);
  EXPECT_NEAR(p.x, 7, 1e-14);
  EXPECT_NEAR(p.y, 22, 1e-14);
  EXPECT_NEAR(p.z, 34, 1e-14);
  EXPECT_EQ(p.w, 1);
  EXPECT_LT(max_abs_diff(glm::dmat3(m), test::ref_rz(glm::half_pi<double>()) * test::rows(2, 0, 0, 0, 3, 0, 0, 0, 4)),
            1e-15);
}

}  // namespace
}  // namespace vkskin
