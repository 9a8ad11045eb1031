// SPDX-License-Identifier: MIT
#include "vkskin/math/rotation.hpp"
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <string>

namespace vkskin {
namespace {

using test::max_abs_diff;
using test::quat_diff_up_to_sign;
using test::rows;

constexpr double kPi = 3.14159265358979323846;

// --- closed forms --------------------------------------------------------------------------------

TEST(RotationClosedForm, RotZ) {
  for (double t : {0.0, 0.3, -1.2, 2.5, kPi}) {
    const double c = std::cos(t), s = std::sin(t);
    const glm::dmat3 expected = rows(c, -s, 0, s, c, 0, 0, 0, 1);
    EXPECT_LT(max_abs_diff(axis_rotation_matrix(2, t), expected), 1e-15);
    EXPECT_LT(max_abs_diff(quat_to_matrix(axis_rotation_quat(2, t)), expected), 1e-15);
    EXPECT_LT(max_abs_diff(axis_angle_to_matrix(glm::dvec3(0, 0, 1), t), expected), 1e-15);
    EXPECT_LT(max_abs_diff(quat_to_matrix(axis_angle_to_quat(glm::dvec3(0, 0, 5), t)), expected), 1e-15);
  }
}

TEST(RotationClosedForm, RotXAndRotY) {
  for (double t : {0.4, -2.0}) {
    const double c = std::cos(t), s = std::sin(t);
    EXPECT_LT(max_abs_diff(axis_rotation_matrix(0, t), rows(1, 0, 0, 0, c, -s, 0, s, c)), 1e-15);
    EXPECT_LT(max_abs_diff(axis_rotation_matrix(1, t), rows(c, 0, s, 0, 1, 0, -s, 0, c)), 1e-15);
    EXPECT_LT(max_abs_diff(quat_to_matrix(axis_rotation_quat(0, t)), rows(1, 0, 0, 0, c, -s, 0, s, c)), 1e-15);
    EXPECT_LT(max_abs_diff(quat_to_matrix(axis_rotation_quat(1, t)), rows(c, 0, s, 0, 1, 0, -s, 0, c)), 1e-15);
  }
}

TEST(RotationClosedForm, RightHandRule) {
  const glm::dvec3 y = axis_angle_to_matrix(glm::dvec3(0, 0, 1), kPi / 2) * glm::dvec3(1, 0, 0);
  EXPECT_NEAR(y.y, 1.0, 1e-15);
  const glm::dvec3 z = axis_angle_to_matrix(glm::dvec3(1, 0, 0), kPi / 2) * glm::dvec3(0, 1, 0);
  EXPECT_NEAR(z.z, 1.0, 1e-15);
}

TEST(RotationClosedForm, RodriguesArbitraryAxis) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> ang(-kPi, kPi);
  for (int n = 0; n < 2000; ++n) {
    const glm::dvec3 k = test::random_unit(rng);
    const double t = ang(rng);
    const glm::dmat3 expected = test::ref_rodrigues(k, t);
    EXPECT_LT(max_abs_diff(axis_angle_to_matrix(k, t), expected), 1e-14);
    EXPECT_LT(max_abs_diff(quat_to_matrix(axis_angle_to_quat(k, t)), expected), 1e-14);
    // The axis is fixed and the library does not care about its length.
    EXPECT_LT(glm::length(axis_angle_to_matrix(k * 3.0, t) * k - k), 1e-14);
  }
  EXPECT_LT(max_abs_diff(axis_angle_to_matrix(glm::dvec3(0), 1.0), glm::dmat3(1)), 0.0 + 1e-300);
}

TEST(RotationClosedForm, QuatAndNegatedQuatGiveSameMatrix) {
  std::mt19937_64 rng(22);
  for (int n = 0; n < 1000; ++n) {
    const glm::dquat q = test::random_quat(rng);
    EXPECT_LT(max_abs_diff(quat_to_matrix(q), quat_to_matrix(-q)), 1e-15);
    EXPECT_LT(max_abs_diff(quat_to_matrix(q), test::ref_quat_matrix(q)), 4e-15);
    EXPECT_LT(max_abs_diff(quat_to_matrix(q), glm::dmat3(glm::mat3_cast(q))), 4e-15);
  }
}

// --- matrix <-> quaternion <-> axis-angle ------------------------------------------------------

TEST(RotationConversion, MatrixQuatRoundTrip) {
  std::mt19937_64 rng(23);
  for (int n = 0; n < 5000; ++n) {
    const glm::dquat q = test::random_quat(rng);
    const glm::dmat3 r = test::ref_quat_matrix(q);
    const glm::dquat back = matrix_to_quat(r);
    EXPECT_GE(back.w, 0.0);
    EXPECT_LT(quat_diff_up_to_sign(back, q), 1e-14);
    EXPECT_LT(max_abs_diff(quat_to_matrix(back), r), 1e-14);
  }
}

TEST(RotationConversion, MatrixToQuatNearHalfTurns) {
  // Trace near -1: the w branch would divide by ~0; every Shepperd branch is exercised.
  std::mt19937_64 rng(24);
  for (int n = 0; n < 3000; ++n) {
    const glm::dvec3 k = test::random_unit(rng);
    const double t = kPi - (n % 3 == 0 ? 0.0 : std::pow(10.0, -double(n % 12)));
    const glm::dmat3 r = test::ref_rodrigues(k, t);
    const glm::dquat q = matrix_to_quat(r);
    EXPECT_NEAR(quat_length(q), 1.0, 1e-15);
    EXPECT_LT(max_abs_diff(quat_to_matrix(q), r), 1e-14);
    const glm::dquat expected(std::cos(t / 2), k.x * std::sin(t / 2), k.y * std::sin(t / 2), k.z * std::sin(t / 2));
    EXPECT_LT(quat_diff_up_to_sign(q, expected), 1e-14);
  }
  // Exact half turns about the coordinate axes.
  EXPECT_LT(quat_diff_up_to_sign(matrix_to_quat(rows(1, 0, 0, 0, -1, 0, 0, 0, -1)), glm::dquat(0, 1, 0, 0)), 1e-16);
  EXPECT_LT(quat_diff_up_to_sign(matrix_to_quat(rows(-1, 0, 0, 0, 1, 0, 0, 0, -1)), glm::dquat(0, 0, 1, 0)), 1e-16);
  EXPECT_LT(quat_diff_up_to_sign(matrix_to_quat(rows(-1, 0, 0, 0, -1, 0, 0, 0, 1)), glm::dquat(0, 0, 0, 1)), 1e-16);
}

TEST(RotationConversion, AxisAngleRoundTrip) {
  std::mt19937_64 rng(25);
  std::uniform_real_distribution<double> ang(1e-6, kPi - 1e-6);
  for (int n = 0; n < 5000; ++n) {
    const glm::dvec3 k = test::random_unit(rng);
    const double t = ang(rng);
    const glm::dmat3 r = test::ref_rodrigues(k, t);
    const AxisAngle<double> aa = matrix_to_axis_angle(r);
    EXPECT_NEAR(aa.angle, t, 1e-12);
    EXPECT_LT(glm::length(aa.axis - k), 1e-14);  // 3.6e-16 achieved
    EXPECT_LT(max_abs_diff(axis_angle_to_matrix(aa.axis, aa.angle), r), 1e-14);
    const AxisAngle<double> qa = quat_to_axis_angle(axis_angle_to_quat(k, t));
    EXPECT_NEAR(qa.angle, t, 1e-14);
    EXPECT_LT(glm::length(qa.axis - k), 1e-12);
    // Rotation vector form.
    EXPECT_LT(glm::length(quat_to_rotation_vector(rotation_vector_to_quat(k * t)) - k * t), 1e-13);
  }
  // A negative angle comes back as the positive angle about the opposite axis.
  const AxisAngle<double> neg = quat_to_axis_angle(axis_angle_to_quat(glm::dvec3(0, 1, 0), -0.5));
  EXPECT_NEAR(neg.angle, 0.5, 1e-15);
  EXPECT_NEAR(neg.axis.y, -1.0, 1e-15);
  // Identity: angle 0, axis x by convention.
  const AxisAngle<double> id = matrix_to_axis_angle(glm::dmat3(1));
  EXPECT_EQ(id.angle, 0.0);
  EXPECT_EQ(id.axis, glm::dvec3(1, 0, 0));
  // Tiny angle keeps relative precision.
  const AxisAngle<double> tiny = quat_to_axis_angle(axis_angle_to_quat(glm::dvec3(0, 0, 1), 1e-12));
  EXPECT_NEAR(tiny.angle, 1e-12, 1e-26);
}

// --- Euler angles --------------------------------------------------------------------------------

TEST(EulerOrderNames, ParseAndAxes) {
  ASSERT_EQ(kAllEulerOrders.size(), 12u);
  for (EulerOrder o : kAllEulerOrders) {
    const auto p = parse_euler_order(euler_order_name(o));
    ASSERT_TRUE(p.has_value());
    EXPECT_EQ(*p, o);
  }
  EXPECT_EQ(parse_euler_order("zxy"), EulerOrder::ZXY);
  EXPECT_EQ(parse_euler_order("ZyZ"), EulerOrder::ZYZ);
  EXPECT_FALSE(parse_euler_order("ZZY").has_value());
  EXPECT_FALSE(parse_euler_order("XY").has_value());
  EXPECT_FALSE(parse_euler_order("XYZW").has_value());
  EXPECT_FALSE(parse_euler_order("").has_value());
  EXPECT_FALSE(parse_euler_order("ABC").has_value());
  EXPECT_EQ(euler_order_axes(EulerOrder::ZXY), (std::array<int, 3>{2, 0, 1}));
  EXPECT_EQ(euler_order_axes(EulerOrder::XZX), (std::array<int, 3>{0, 2, 0}));
  EXPECT_FALSE(is_proper_euler(EulerOrder::YZX));
  EXPECT_TRUE(is_proper_euler(EulerOrder::YXY));
  EXPECT_EQ(euler_order_name(EulerOrder::YZY), "YZY");
}

glm::dmat3 ref_euler(EulerOrder o, const glm::dvec3& a) {
  const std::string_view n = euler_order_name(o);
  return test::ref_axis(n[0], a[0]) * test::ref_axis(n[1], a[1]) * test::ref_axis(n[2], a[2]);
}

TEST(Euler, DefinitionIsMatrixProductLeftToRight) {
  // SPEC: ZYX with (a, b, c) is Rz(a) Ry(b) Rx(c); written out for roll-pitch-yaw.
  const double a = 0.3, b = -0.7, c = 1.1;
  const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b), cc = std::cos(c),
               sc = std::sin(c);
  const glm::dmat3 rpy = rows(ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc,  //
                              sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc,  //
                              -sb, cb * sc, cb * cc);
  EXPECT_LT(max_abs_diff(euler_to_matrix(EulerOrder::ZYX, glm::dvec3(a, b, c)), rpy), 1e-15);
  EXPECT_LT(max_abs_diff(quat_to_matrix(euler_to_quat(EulerOrder::ZYX, glm::dvec3(a, b, c))), rpy), 1e-15);

  std::mt19937_64 rng(26);
  std::uniform_real_distribution<double> ang(-4, 4);
  for (EulerOrder o : kAllEulerOrders) {
    for (int n = 0; n < 300; ++n) {
      const glm::dvec3 e(ang(rng), ang(rng), ang(rng));
      EXPECT_LT(max_abs_diff(euler_to_matrix(o, e), ref_euler(o, e)), 1e-14) << euler_order_name(o);
      EXPECT_LT(max_abs_diff(quat_to_matrix(euler_to_quat(o, e)), ref_euler(o, e)), 1e-14) << euler_order_name(o);
    }
  }
}

TEST(Euler, BvhChannelOrder) {
  // "Zrotation Xrotation Yrotation" 30 45 60 degrees = qz * qx * qy (GLM's own angleAxis).
  const glm::dvec3 deg(30, 45, 60);
  const glm::dquat expected = glm::angleAxis(glm::radians(30.0), glm::dvec3(0, 0, 1)) *
                              glm::angleAxis(glm::radians(45.0), glm::dvec3(1, 0, 0)) *
                              glm::angleAxis(glm::radians(60.0), glm::dvec3(0, 1, 0));
  const glm::dquat q = euler_to_quat(*parse_euler_order("ZXY"), glm::radians(deg));
  EXPECT_LT(quat_diff_up_to_sign(q, expected), 1e-15);
}

TEST(Euler, RoundTripAllOrders) {
  std::mt19937_64 rng(27);
  for (EulerOrder o : kAllEulerOrders) {
    const bool proper = is_proper_euler(o);
    double worst = 0;
    for (int n = 0; n < 3000; ++n) {
      const glm::dquat q = test::random_quat(rng);
      const glm::dmat3 r = test::ref_quat_matrix(q);
      const glm::dvec3 e = matrix_to_euler(o, r);
      worst = std::max(worst, max_abs_diff(ref_euler(o, e), r));
      EXPECT_LT(quat_diff_up_to_sign(euler_to_quat(o, quat_to_euler(o, q)), q), 1e-13);
      EXPECT_GE(e[0], -kPi);
      EXPECT_LE(e[0], kPi);
      EXPECT_GE(e[2], -kPi);
      EXPECT_LE(e[2], kPi);
      if (proper) {
        EXPECT_GE(e[1], 0.0);
        EXPECT_LE(e[1], kPi);
      } else {
        EXPECT_GE(e[1], -kPi / 2);
        EXPECT_LE(e[1], kPi / 2);
      }
    }
    EXPECT_LT(worst, 1e-14) << euler_order_name(o);
  }
}

TEST(Euler, AnglesInCanonicalRangeComeBack) {
  std::mt19937_64 rng(28);
  std::uniform_real_distribution<double> full(-3.1, 3.1);
  std::uniform_real_distribution<double> half(-1.5, 1.5);
  std::uniform_real_distribution<double> pos(0.05, 3.09);
  for (EulerOrder o : kAllEulerOrders) {
    for (int n = 0; n < 500; ++n) {
      const glm::dvec3 e(full(rng), is_proper_euler(o) ? pos(rng) : half(rng), full(rng));
      const glm::dvec3 back = matrix_to_euler(o, euler_to_matrix(o, e));
      EXPECT_LT(glm::length(back - e), 1e-12) << euler_order_name(o);
    }
  }
}

TEST(Euler, GimbalLockEveryOrder) {
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> ang(-3, 3);
  for (EulerOrder o : kAllEulerOrders) {
    const bool proper = is_proper_euler(o);
    const double locks[2] = {proper ? 0.0 : kPi / 2, proper ? kPi : -kPi / 2};
    for (double b : locks) {
      for (int n = 0; n < 100; ++n) {
        const glm::dvec3 e(ang(rng), b, ang(rng));
        const glm::dmat3 r = ref_euler(o, e);
        const glm::dvec3 back = matrix_to_euler(o, r);
        // Documented choice: third angle exactly 0, the rotation about the shared axis in the first.
        EXPECT_EQ(back[2], 0.0) << euler_order_name(o);
        EXPECT_NEAR(back[1], b, 1e-7) << euler_order_name(o);
        EXPECT_LT(max_abs_diff(ref_euler(o, back), r), 1e-14) << euler_order_name(o);
      }
    }
    // Near (not at) the lock the angles still reproduce the matrix.
    for (double d : {1e-6, 1e-9, 1e-12, 1e-14}) {
      const double b = proper ? d : kPi / 2 - d;
      const glm::dvec3 e(0.7, b, -1.9);
      const glm::dmat3 r = ref_euler(o, e);
      EXPECT_LT(max_abs_diff(ref_euler(o, matrix_to_euler(o, r)), r), 1e-14) << euler_order_name(o) << " " << d;
    }
  }
}

TEST(Euler, FloatInstantiation) {
  std::mt19937_64 rng(30);
  for (EulerOrder o : kAllEulerOrders) {
    for (int n = 0; n < 500; ++n) {
      const glm::quat q(test::random_quat(rng));
      const glm::mat3 r = quat_to_matrix(q);
      const glm::vec3 e = matrix_to_euler(o, r);
      EXPECT_LT(max_abs_diff(euler_to_matrix(o, e), r), 2e-6f) << euler_order_name(o);
    }
    const glm::vec3 lock(0.4f, is_proper_euler(o) ? 0.0f : glm::half_pi<float>(), -0.8f);
    const glm::mat3 r = euler_to_matrix(o, lock);
    const glm::vec3 back = matrix_to_euler(o, r);
    EXPECT_EQ(back[2], 0.0f);
    EXPECT_LT(max_abs_diff(euler_to_matrix(o, back), r), 2e-6f) << euler_order_name(o);
  }
}

// --- checks and repair ---------------------------------------------------------------------------

TEST(RotationChecks, IsRotation) {
  std::mt19937_64 rng(31);
  for (int n = 0; n < 200; ++n) {
    EXPECT_TRUE(is_rotation(test::ref_quat_matrix(test::random_quat(rng)), 1e-12));
  }
  EXPECT_TRUE(is_rotation(glm::dmat3(1), 0.0));
  EXPECT_FALSE(is_rotation(rows(1, 0, 0, 0, 1, 0, 0, 0, -1), 1e-6));        // reflection
  EXPECT_FALSE(is_rotation(rows(-1, 0, 0, 0, -1, 0, 0, 0, -1), 1e-6));      // point reflection
  EXPECT_FALSE(is_rotation(rows(1.01, 0, 0, 0, 1, 0, 0, 0, 1), 1e-3));      // scale
  EXPECT_FALSE(is_rotation(rows(1, 0.01, 0, 0, 1, 0, 0, 0, 1), 1e-3));      // shear
  EXPECT_FALSE(is_rotation(rows(NAN, 0, 0, 0, 1, 0, 0, 0, 1), 1.0));
  EXPECT_TRUE(is_rotation(rows(1.0005, 0, 0, 0, 1, 0, 0, 0, 1), 2e-3));     // within tolerance
}

TEST(RotationChecks, GramSchmidtRepairsDrift) {
  std::mt19937_64 rng(32);
  std::uniform_real_distribution<double> noise(-1e-3, 1e-3);
  for (int n = 0; n < 1000; ++n) {
    const glm::dmat3 r = test::ref_quat_matrix(test::random_quat(rng));
    glm::dmat3 drifted = r;
    for (int c = 0; c < 3; ++c) {
      for (int k = 0; k < 3; ++k) {
        drifted[c][k] += noise(rng);
      }
    }
    ASSERT_FALSE(is_rotation(drifted, 1e-6));
    const glm::dmat3 fixed = orthonormalize_gram_schmidt(drifted);
    EXPECT_TRUE(is_rotation(fixed, 1e-14));
    EXPECT_LT(max_abs_diff(fixed, r), 1e-2);
    // First column keeps its direction.
    EXPECT_LT(glm::length(fixed[0] - glm::normalize(drifted[0])), 1e-15);
  }
  // A left-handed input still gives a proper rotation.
  const glm::dmat3 fixed = orthonormalize_gram_schmidt(rows(1, 0, 0, 0, 1, 0, 0, 0, -1));
  EXPECT_TRUE(is_rotation(fixed, 1e-15));
  EXPECT_LT(max_abs_diff(fixed, glm::dmat3(1)), 1e-15);
  // Parallel first two columns.
  EXPECT_TRUE(is_rotation(orthonormalize_gram_schmidt(rows(1, 2, 0, 1, 2, 0, 0, 0, 1)), 1e-14));
}

glm::dmat3 random_spd(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> d(lo, hi);
  const glm::dmat3 q = test::ref_quat_matrix(test::random_quat(rng));
  return q * rows(d(rng), 0, 0, 0, d(rng), 0, 0, 0, d(rng)) * glm::transpose(q);
}

TEST(PolarDecomposition, RecoversRotationAndStretch) {
  std::mt19937_64 rng(33);
  for (int n = 0; n < 1000; ++n) {
    const glm::dmat3 r = test::ref_quat_matrix(test::random_quat(rng));
    const glm::dmat3 s = random_spd(rng, 0.3, 4.0);
    const PolarDecomposition<double> p = polar_decompose(r * s);
    EXPECT_TRUE(p.converged);
    EXPECT_FALSE(p.reflection);
    EXPECT_LT(p.iterations, 15);
    EXPECT_LT(max_abs_diff(p.rotation, r), 1e-13);
    EXPECT_LT(max_abs_diff(p.stretch, s), 1e-12);
    EXPECT_LT(max_abs_diff(p.stretch, glm::transpose(p.stretch)), 1e-16);
  }
  // Badly conditioned stretch (1e-4 .. 1e3).
  const glm::dmat3 r = test::ref_quat_matrix(test::random_quat(rng));
  const glm::dmat3 q = test::ref_quat_matrix(test::random_quat(rng));
  const glm::dmat3 s = q * rows(1e-4, 0, 0, 0, 1.0, 0, 0, 0, 1e3) * glm::transpose(q);
  const PolarDecomposition<double> p = polar_decompose(r * s);
  EXPECT_TRUE(p.converged);
  EXPECT_LT(max_abs_diff(p.rotation, r), 1e-13);  // 3.5e-15 achieved
  EXPECT_TRUE(is_rotation(p.rotation, 1e-13));
}

TEST(PolarDecomposition, NegativeDeterminantAndSingular) {
  std::mt19937_64 rng(34);
  const glm::dmat3 r = test::ref_quat_matrix(test::random_quat(rng));
  const glm::dmat3 s = random_spd(rng, 0.5, 2.0);
  const glm::dmat3 m = r * s * rows(-1, 0, 0, 0, 1, 0, 0, 0, 1);
  const PolarDecomposition<double> p = polar_decompose(m);
  EXPECT_TRUE(p.converged);
  EXPECT_TRUE(p.reflection);
  EXPECT_TRUE(is_rotation(p.rotation, 1e-13));
  EXPECT_LT(max_abs_diff(p.rotation * p.stretch, m), 1e-13);
  EXPECT_LT(max_abs_diff(p.stretch, glm::transpose(p.stretch)), 1e-14);
  EXPECT_LT(glm::determinant(p.stretch), 0.0);

  const PolarDecomposition<double> sing = polar_decompose(rows(1, 0, 0, 0, 1, 0, 0, 0, 0));
  EXPECT_FALSE(sing.converged);
  EXPECT_TRUE(is_rotation(sing.rotation, 1e-15));

  const PolarDecomposition<float> pf = polar_decompose(glm::mat3(rows(2, 0.1, 0, 0, 1, 0, 0, 0.2, 3)));
  EXPECT_TRUE(pf.converged);
  EXPECT_TRUE(is_rotation(pf.rotation, 1e-5f));
}

// Where Newton cannot converge (condition number from ~1e9 with two small singular values, or
// det below eps |M|^3), the SVD fallback must still give the polar rotation, as well as the data
// determine it: an element error of eps |M| moves the rotation by about eps * cond in the
// subspace of the small singular values.
TEST(PolarDecomposition, FallbackAtHighConditionNumbers) {
  std::mt19937_64 rng(35);
  for (double c : {1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15}) {
    for (int n = 0; n < 50; ++n) {
      const glm::dmat3 r = test::ref_quat_matrix(test::random_quat(rng));
      const glm::dmat3 v = test::ref_quat_matrix(test::random_quat(rng));
      // Graded singular values 1, 1/sqrt(c), 1/c: the rotation is determined to ~eps sqrt(c).
      const glm::dmat3 graded = r * v * rows(1, 0, 0, 0, 1 / std::sqrt(c), 0, 0, 0, 1 / c) * glm::transpose(v);
      const PolarDecomposition<double> p = polar_decompose(graded);
      EXPECT_TRUE(is_rotation(p.rotation, 1e-14));
      EXPECT_LT(max_abs_diff(p.rotation, r), 1e-15 * std::sqrt(c)) << c;  // 2.9e-9 at 1e15
      EXPECT_LT(max_abs_diff(p.rotation * p.stretch, graded), 1e-15 * std::sqrt(c)) << c;  // 3e-13 at 1e10
      // One small singular value: determined to rounding.
      const glm::dmat3 one = r * v * rows(1, 0, 0, 0, 0.5, 0, 0, 0, 1 / c) * glm::transpose(v);
      EXPECT_LT(max_abs_diff(polar_decompose(one).rotation, r), 1e-14) << c;
      // Two equal small ones: determined to ~eps c (4.5e-8 at 1e9, 5e-5 at 1e12).
      if (c <= 1e12) {
        const glm::dmat3 two = r * v * rows(1, 0, 0, 0, 1 / c, 0, 0, 0, 1 / c) * glm::transpose(v);
        const PolarDecomposition<double> q = polar_decompose(two);
        EXPECT_FALSE(q.converged);
        EXPECT_TRUE(q.svd);
        EXPECT_LT(max_abs_diff(q.rotation, r), 1e-15 * c) << c;
        EXPECT_TRUE(is_rotation(q.rotation, 1e-14));
      }
      // Mirrored: (-Q)(-S), rotation still proper, R S = M.
      const glm::dmat3 mirror = graded * rows(-1, 0, 0, 0, 1, 0, 0, 0, 1);
      const PolarDecomposition<double> m = polar_decompose(mirror);
      EXPECT_TRUE(is_rotation(m.rotation, 1e-14));
      // Below 16 eps sigma_max the smallest singular value counts as zero and its sign as unknown:
      // then the nearest proper rotation, no reflection.
      EXPECT_EQ(m.reflection, 1 / c > 16 * std::numeric_limits<double>::epsilon()) << c;
      EXPECT_LT(max_abs_diff(m.rotation * m.stretch, mirror), 1e-15 * std::sqrt(c));
    }
  }
}

TEST(PolarDecomposition, ExactlySingularTakesTheNearestRotation) {
  std::mt19937_64 rng(36);
  for (int n = 0; n < 100; ++n) {
    const glm::dmat3 r = test::ref_quat_matrix(test::random_quat(rng));
    // Flat in any one axis (the usual glTF way to hide a part): the rotation is r exactly.
    for (const glm::dmat3& s : {rows(0, 0, 0, 0, 1, 0, 0, 0, 2), rows(3, 0, 0, 0, 0, 0, 0, 0, 1),
                                rows(1, 0, 0, 0, 1, 0, 0, 0, 0)}) {
      const PolarDecomposition<double> p = polar_decompose(r * s);
      EXPECT_FALSE(p.converged);
      EXPECT_TRUE(p.svd);
      EXPECT_FALSE(p.reflection);
      EXPECT_LT(max_abs_diff(p.rotation, r), 1e-15);
      EXPECT_LT(max_abs_diff(p.stretch, s), 1e-14);  // elements up to 2: 2.2e-15 achieved
      EXPECT_LT(max_abs_diff(p.rotation * p.stretch, r * s), 1e-15);
    }
    // Rank 1: a proper rotation with R S = M.
    const glm::dmat3 line = r * rows(2, 0, 0, 0, 0, 0, 0, 0, 0);
    const PolarDecomposition<double> p = polar_decompose(line);
    EXPECT_TRUE(is_rotation(p.rotation, 1e-15));
    EXPECT_LT(max_abs_diff(p.rotation * p.stretch, line), 1e-15);
  }
  const PolarDecomposition<double> zero = polar_decompose(glm::dmat3(0.0));
  EXPECT_EQ(zero.rotation, glm::dmat3(1.0));
  EXPECT_EQ(zero.stretch, glm::dmat3(0.0));
}

// --- TRS decomposition ---------------------------------------------------------------------------

TEST(TrsDecomposition, RoundTrip) {
  std::mt19937_64 rng(35);
  std::uniform_real_distribution<double> tr(-10, 10);
  std::uniform_real_distribution<double> sc(0.1, 5);
  for (int n = 0; n < 2000; ++n) {
    const glm::dvec3 t(tr(rng), tr(rng), tr(rng));
    const glm::dquat q = test::random_quat(rng);
    const glm::dvec3 s(sc(rng), sc(rng), sc(rng));
    const glm::dmat4 m = trs_matrix(t, q, s);
    const TrsDecomposition<double> d = decompose_trs(m);
    EXPECT_FALSE(d.has_shear);
    EXPECT_FALSE(d.negative_determinant);
    EXPECT_FALSE(d.projective);
    EXPECT_LT(glm::length(d.translation - t), 1e-15);
    EXPECT_LT(glm::length(d.scale - s), 1e-13);
    EXPECT_LT(quat_diff_up_to_sign(d.rotation, q), 1e-13);
    EXPECT_LT(max_abs_diff(trs_matrix(d.translation, d.rotation, d.scale), m), 1e-13);
  }
}

TEST(TrsDecomposition, NegativeDeterminantGoesIntoScaleX) {
  const glm::dquat q = axis_angle_to_quat(glm::dvec3(1, 1, 0), 0.8);
  {
    const glm::dmat4 m = trs_matrix(glm::dvec3(1, 2, 3), q, glm::dvec3(-2, 3, 1.5));
    const TrsDecomposition<double> d = decompose_trs(m);
    EXPECT_TRUE(d.negative_determinant);
    EXPECT_NEAR(d.scale.x, -2.0, 1e-14);
    EXPECT_NEAR(d.scale.y, 3.0, 1e-14);
    EXPECT_LT(quat_diff_up_to_sign(d.rotation, q), 1e-14);
  }
  {
    // Reflection on y: same matrix written with scale.x negative and another rotation.
    const glm::dmat4 m = trs_matrix(glm::dvec3(1, 2, 3), q, glm::dvec3(2, -3, 1.5));
    const TrsDecomposition<double> d = decompose_trs(m);
    EXPECT_TRUE(d.negative_determinant);
    EXPECT_LT(d.scale.x, 0.0);
    EXPECT_GT(d.scale.y, 0.0);
    EXPECT_TRUE(is_rotation(quat_to_matrix(d.rotation), 1e-14));
    EXPECT_LT(max_abs_diff(trs_matrix(d.translation, d.rotation, d.scale), m), 1e-14);
  }
}

TEST(TrsDecomposition, ShearZeroScaleProjective) {
  glm::dmat4 sheared = trs_matrix(glm::dvec3(0), glm::dquat(1, 0, 0, 0), glm::dvec3(1, 2, 3));
  sheared[1][0] = 0.5;  // y column leans towards x
  const TrsDecomposition<double> d = decompose_trs(sheared);
  EXPECT_TRUE(d.has_shear);
  EXPECT_NEAR(d.shear, 0.5 / std::sqrt(0.25 + 4.0), 1e-14);
  EXPECT_TRUE(is_rotation(quat_to_matrix(d.rotation), 1e-13));
  // Tiny shear below the tolerance.
  glm::dmat4 almost = glm::dmat4(1);
  almost[1][0] = 1e-7;
  EXPECT_FALSE(decompose_trs(almost).has_shear);

  const glm::dquat q = axis_angle_to_quat(glm::dvec3(0, 1, 1), 1.0);
  const glm::dmat4 flat = trs_matrix(glm::dvec3(4, 5, 6), q, glm::dvec3(2, 0, 3));
  const TrsDecomposition<double> z = decompose_trs(flat);
  EXPECT_FALSE(z.has_shear);
  EXPECT_NEAR(z.scale.y, 0.0, 1e-15);
  EXPECT_LT(quat_diff_up_to_sign(z.rotation, q), 1e-14);
  EXPECT_LT(max_abs_diff(trs_matrix(z.translation, z.rotation, z.scale), flat), 1e-14);
  const TrsDecomposition<double> two = decompose_trs(trs_matrix(glm::dvec3(0), q, glm::dvec3(0, 0, 3)));
  EXPECT_TRUE(is_rotation(quat_to_matrix(two.rotation), 1e-14));
  const TrsDecomposition<double> all = decompose_trs(glm::dmat4(0.0));
  EXPECT_LT(quat_diff_up_to_sign(all.rotation, glm::dquat(1, 0, 0, 0)), 1e-15);

  glm::dmat4 proj(1.0);
  proj[2][3] = 0.5;
  EXPECT_TRUE(decompose_trs(proj).projective);
}

TEST(TrsDecomposition, FloatInstantiation) {
  const glm::quat q(glm::dquat(axis_angle_to_quat(glm::dvec3(1, 2, 3), 2.0)));
  const glm::mat4 m = trs_matrix(glm::vec3(1, 2, 3), q, glm::vec3(0.5f, 2, 4));
  const TrsDecomposition<float> d = decompose_trs(m);
  EXPECT_FALSE(d.has_shear);
  EXPECT_LT(glm::length(d.scale - glm::vec3(0.5f, 2, 4)), 1e-5f);
  EXPECT_LT(quat_diff_up_to_sign(d.rotation, q), 1e-6f);
}

}  // namespace
}  // namespace vkskin
