// SPDX-License-Identifier: MIT
// SPEC section 3: degenerate (singular J3) and mirrored (det J3 < 0) joints, worked by hand.
#include "vkskin/cpu/reference.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <cmath>

namespace vkskin::cpu {
namespace {

constexpr double kPi = 3.14159265358979323846;

void expect_near(const glm::dvec3& a, const glm::dvec3& b, double tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

glm::dmat4 affine(const glm::dmat3& m3, const glm::dvec3& t) {
  glm::dmat4 m(m3);
  m[3] = glm::dvec4(t, 1.0);
  return m;
}

glm::dmat3 diag(double a, double b, double c) { return glm::dmat3(a, 0, 0, 0, b, 0, 0, 0, c); }
glm::dmat3 rot_z(double a) { return glm::dmat3(glm::rotate(glm::dmat4(1.0), a, glm::dvec3(0, 0, 1))); }

// One vertex with influences on joints 0..k-1 with the given weights.
SkinnedMesh vertex(const glm::vec3& p, const glm::vec3& n, std::vector<float> weights) {
  SkinnedMesh m;
  m.positions = {p};
  m.normals = {n};
  m.tangents = {glm::vec4(n.y, -n.x, 0.0f, 1.0f)};
  m.influences_per_vertex = uint32_t(weights.size());
  for (uint32_t i = 0; i < weights.size(); ++i) {
    m.joint_indices.push_back(i);
    m.skin_joints.push_back(int32_t(i));
  }
  m.weights = std::move(weights);
  return m;
}

bool all_finite(const SkinnedVertices& v) {
  for (const auto* a : {&v.positions, &v.normals, &v.tangents}) {
    for (const glm::dvec3& x : *a) {
      if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z)) return false;
    }
  }
  return true;
}

TEST(SingularJoints, ThresholdUsesTheLargestAbsoluteElement) {
  EXPECT_TRUE(is_singular_joint(diag(0, 0, 0)));
  EXPECT_TRUE(is_singular_joint(diag(1, 1, 0)));
  EXPECT_TRUE(is_singular_joint(diag(1e-13, 1, 1)));
  EXPECT_FALSE(is_singular_joint(diag(1e-11, 1, 1)));
  EXPECT_FALSE(is_singular_joint(diag(-1, 1, 1)));
  // |J3| = 1e4: the bound is 1e-12 * 1e12 = 1 with the max-abs norm (2.83 with Frobenius).
  EXPECT_TRUE(is_singular_joint(diag(1e4, 1e4, 0.9e-8)));
  EXPECT_FALSE(is_singular_joint(diag(1e4, 1e4, 1.5e-8)));
  // Small matrices: max(1, |J3|^3) keeps the bound at 1e-12.
  EXPECT_TRUE(is_singular_joint(diag(1e-4, 1e-4, 1e-4)));
  EXPECT_FALSE(is_singular_joint(diag(1e-3, 1e-3, 1e-3)));
}

TEST(SingularJoints, ZeroScaleJointAddsNothingToNormals) {
  // Joint 0: 90 degrees about z, then +x. Joint 1: zero scale (a hidden part) at (0, 5, 0).
  const std::vector<glm::dmat4> joints = {affine(rot_z(kPi / 2), {1, 0, 0}), affine(diag(0, 0, 0), {0, 5, 0})};
  const SkinnedMesh m = vertex({1, 0, 0}, {1, 0, 0}, {0.5f, 0.5f});
  const SkinnedVertices lbs = skin_linear_blend(m, joints);
  // 0.5 * ((0, 1, 0) + (1, 0, 0)) + 0.5 * (0, 5, 0)
  expect_near(lbs.positions[0], {0.5, 3.0, 0.0}, 1e-15);
  expect_near(lbs.normals[0], {0, 1, 0}, 1e-15);      // joint 0's normal alone
  expect_near(lbs.tangents[0], {1, 0, 0}, 1e-15);     // tangent (0, -1, 0) turned by joint 0
  const SkinnedVertices dqs = skin_dual_quaternion(m, joints);
  EXPECT_TRUE(all_finite(dqs));
  expect_near(dqs.normals[0], {0, 1, 0}, 1e-15);
  expect_near(dqs.tangents[0], {1, 0, 0}, 1e-15);
}

TEST(SingularJoints, AllSingularVertexTakesTheCofactorOfTheBlend) {
  // Two flat joints: B = 0.5 diag(2, 1, 0) + 0.5 diag(0, 1, 3) = diag(1, 1, 1.5),
  // cofactor(B) = diag(1.5, 1.5, 1).
  const std::vector<glm::dmat4> joints = {affine(diag(2, 1, 0), {0, 0, 0}), affine(diag(0, 1, 3), {1, 1, 1})};
  SkinnedMesh m = vertex({1, 1, 1}, glm::vec3(glm::normalize(glm::dvec3(1, 1, 1))), {0.5f, 0.5f});
  m.tangents = {glm::vec4(1, 0, 1, -1)};
  for (auto skin : {skin_linear_blend, skin_dual_quaternion}) {
    const SkinnedVertices out = skin(m, joints);
    EXPECT_TRUE(all_finite(out));
    expect_near(out.normals[0], glm::dvec3(1.5, 1.5, 1) / std::sqrt(5.5), 1e-7);
    expect_near(out.tangents[0], glm::dvec3(1, 0, 1.5) / std::sqrt(3.25), 1e-15);  // normalize(B t)
  }
  // LBS positions follow the formula: 0.5 (2, 1, 0) + 0.5 ((0, 1, 3) + (1, 1, 1)).
  expect_near(skin_linear_blend(m, joints).positions[0], {1.5, 1.5, 2.0}, 1e-15);
  // One flat joint alone: cofactor(diag(2, 1, 0)) = diag(0, 0, 2), the normal of the flat plane.
  const SkinnedMesh one = vertex({1, 1, 1}, glm::vec3(glm::normalize(glm::dvec3(1, 1, 1))), {1.0f, 0.0f});
  for (auto skin : {skin_linear_blend, skin_dual_quaternion}) {
    expect_near(skin(one, joints).normals[0], {0, 0, 1}, 1e-15);
    expect_near(skin(one, joints).positions[0], {2, 1, 0}, 1e-15);
  }
}

TEST(SingularJoints, ZeroCofactorFallsBackToTheBindNormal) {
  // Zero scale everywhere, or rank 1 (cofactor of a rank-1 matrix is zero): the bind normal.
  // diag(1, 1e-14, 0): cofactor diag(0, 0, 1e-14) is below 1e-12 |B|^2, zero as well.
  for (const glm::dmat3& j3 : {diag(0, 0, 0), diag(3, 0, 0), diag(1, 1e-14, 0)}) {
    const std::vector<glm::dmat4> joints = {affine(j3, {0, 2, 0}), affine(j3, {0, 2, 0})};
    const SkinnedMesh m = vertex({1, 1, 1}, {0, 0, 2}, {0.25f, 0.75f});
    for (auto skin : {skin_linear_blend, skin_dual_quaternion}) {
      const SkinnedVertices out = skin(m, joints);
      EXPECT_TRUE(all_finite(out));
      expect_near(out.normals[0], {0, 0, 1}, 0.0);
      expect_near(out.positions[0], j3 * glm::dvec3(1, 1, 1) + glm::dvec3(0, 2, 0), 1e-15);
    }
  }
  // A zero bind normal gives a zero normal, not a NaN.
  const std::vector<glm::dmat4> zero = {affine(diag(0, 0, 0), {}), affine(diag(0, 0, 0), {})};
  EXPECT_EQ(skin_linear_blend(vertex({1, 0, 0}, {0, 0, 0}, {0.5f, 0.5f}), zero).normals[0], glm::dvec3(0.0));
}

TEST(SingularJoints, SingularInverseBindFollowsTheRule) {
  // An inverse bind that flattens z (a real exporter bug) makes J3 singular for any world matrix.
  SkinnedMesh m = vertex({1, 0, 1}, glm::vec3(glm::normalize(glm::dvec3(1, 0, 1))), {0.5f, 0.5f});
  m.inverse_bind = {glm::mat4(1.0f), glm::scale(glm::mat4(1.0f), glm::vec3(1, 1, 0))};
  const std::vector<glm::dmat4> world = {glm::dmat4(1.0), affine(rot_z(kPi / 2), {})};
  const std::vector<glm::dmat4> joints = skinning_matrices(m, world);
  const SkinnedVertices out = skin_linear_blend(m, joints);
  expect_near(out.normals[0], glm::normalize(glm::dvec3(1, 0, 1)), 1e-15);  // joint 0 alone
  expect_near(out.positions[0], 0.5 * glm::dvec3(1, 0, 1) + 0.5 * glm::dvec3(0, 1, 0), 1e-15);
  m.weights = {0.0f, 1.0f};
  // Only the singular joint: cofactor(Rz(90) diag(1, 1, 0)) = diag(0, 0, 1) n -> (0, 0, 1).
  expect_near(skin_linear_blend(m, joints).normals[0], {0, 0, 1}, 1e-15);
  expect_near(skin_dual_quaternion(m, joints).normals[0], {0, 0, 1}, 1e-15);
}

TEST(SingularJoints, DualQuaternionTakesTheRotationOfAFlatJoint) {
  // Flat in x, turned 90 degrees about z: M = Rz(90) diag(0, 1, 1). Its polar rotation is Rz(90)
  // (the nearest rotation), so blended half-and-half with the identity the rotation is Rz(45) and
  // the stretch diag(0.5, 1, 1): p = (1, 1, 0) goes to Rz(45) (0.5, 1, 0).
  const std::vector<glm::dmat4> joints = {affine(rot_z(kPi / 2) * diag(0, 1, 1), {}), glm::dmat4(1.0)};
  const SkinnedMesh m = vertex({1, 1, 0}, {0, 0, 1}, {0.5f, 0.5f});
  const SkinnedVertices out = skin_dual_quaternion(m, joints);
  const double h = std::sqrt(0.5);
  expect_near(out.positions[0], {0.5 * h - h, 0.5 * h + h, 0}, 1e-15);
  expect_near(out.normals[0], {0, 0, 1}, 1e-15);  // the identity joint's normal
  // Alone it reproduces M p exactly (R S = M).
  const SkinnedMesh alone = vertex({1, 1, 0}, {0, 0, 1}, {1.0f, 0.0f});
  expect_near(skin_dual_quaternion(alone, joints).positions[0], {-1, 0, 0}, 1e-15);
}

TEST(SingularJoints, DualQuaternionUsesThePolarRotationOfIllConditionedJoints) {
  // J3_a = R V diag(1, s, s) V^T with s = 1e-9 .. 1e-6 (condition 1e6 .. 1e9, det below the
  // SPEC threshold from 1e-6 down), J3_b = R: both polar rotations are R, so half-and-half the
  // blend is R (0.5 S_a + 0.5 I) p. A rotation from orthonormalizing the columns (what the polar
  // fallback did) is off by O(1) here.
  const glm::dmat3 r = glm::dmat3(glm::rotate(glm::dmat4(1.0), 1.1, glm::normalize(glm::dvec3(1, -2, 0.5))));
  const glm::dmat3 v = glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.6, glm::normalize(glm::dvec3(2, 1, 3))));
  for (double small : {1e-6, 1e-7, 1e-8, 1e-9}) {
    const glm::dmat3 stretch_a = v * diag(1, small, small) * glm::transpose(v);
    const std::vector<glm::dmat4> joints = {affine(r * stretch_a, {1, 0, 0}), affine(r, {1, 0, 0})};
    const SkinnedMesh m = vertex({0.5f, 2.0f, -1.0f}, {0, 0, 1}, {0.5f, 0.5f});
    const glm::dvec3 p(0.5, 2.0, -1.0);
    const glm::dvec3 expected = r * ((0.5 * stretch_a + 0.5 * glm::dmat3(1.0)) * p) + glm::dvec3(1, 0, 0);
    SCOPED_TRACE(small);
    // The data fix the rotation in the small singular directions to ~eps / small only.
    expect_near(skin_dual_quaternion(m, joints).positions[0], expected, 1e-15 / small);
  }
}

TEST(MirroredJoints, DualQuaternionEqualsTheMatrixForOneInfluence) {
  // Scale (-1, 1, 1) under a rotation and a translation: DQS must reproduce J p, and the normal
  // inverse(J3)^T n, exactly as linear blending does.
  const glm::dmat3 r = glm::dmat3(glm::rotate(glm::dmat4(1.0), 0.7, glm::normalize(glm::dvec3(1, 2, 3))));
  for (const glm::dmat3& s : {diag(-1, 1, 1), diag(1, -2, 0.5), diag(-1, -1, -1)}) {
    const std::vector<glm::dmat4> joints = {affine(r * s, {1, 2, 3}), affine(s, {-1, 0, 0})};
    for (float w0 : {1.0f, 0.0f}) {
      const SkinnedMesh m = vertex({0.3f, -1.2f, 2.0f}, glm::vec3(glm::normalize(glm::dvec3(1, 1, -2))), {w0, 1 - w0});
      const SkinnedVertices lbs = skin_linear_blend(m, joints);
      const SkinnedVertices dqs = skin_dual_quaternion(m, joints);
      const glm::dmat4& j = joints[w0 == 1.0f ? 0 : 1];
      const glm::dvec3 p = glm::dvec3(j * glm::dvec4(0.3, -1.2, 2.0, 1.0));
      const glm::dvec3 n = glm::normalize(glm::transpose(glm::inverse(glm::dmat3(j))) * glm::dvec3(m.normals[0]));
      expect_near(lbs.positions[0], glm::dvec3(j * glm::dvec4(glm::dvec3(m.positions[0]), 1.0)), 1e-15);
      expect_near(dqs.positions[0], glm::dvec3(j * glm::dvec4(glm::dvec3(m.positions[0]), 1.0)), 1e-14);
      expect_near(glm::dvec3(p), glm::dvec3(j * glm::dvec4(glm::dvec3(m.positions[0]), 1.0)), 1e-6);
      expect_near(lbs.normals[0], n, 1e-7);
      expect_near(dqs.normals[0], glm::dvec3(lbs.normals[0]), 1e-14);
      expect_near(dqs.tangents[0], glm::dvec3(lbs.tangents[0]), 1e-14);
    }
  }
}

TEST(MirroredJoints, NormalOfAMirroredJointFlips) {
  // J3 = diag(-1, 1, 1): normal (1, 0, 0) becomes (-1, 0, 0) on both paths.
  const std::vector<glm::dmat4> joints = {affine(diag(-1, 1, 1), {})};
  SkinnedMesh m = vertex({1, 0, 0}, {1, 0, 0}, {1.0f});
  for (auto skin : {skin_linear_blend, skin_dual_quaternion}) {
    const SkinnedVertices out = skin(m, joints);
    expect_near(out.positions[0], {-1, 0, 0}, 1e-15);
    expect_near(out.normals[0], {-1, 0, 0}, 1e-15);
  }
}

TEST(SingularJoints, CancellingNormalsFallBack) {
  // A mirrored and an unmirrored joint at 0.5 each cancel the normal (1, 0, 0); the blend of the
  // matrices, diag(0, 1, 1), has cofactor diag(1, 0, 0): the normal stays (1, 0, 0).
  const std::vector<glm::dmat4> joints = {affine(diag(-1, 1, 1), {}), glm::dmat4(1.0)};
  const SkinnedMesh m = vertex({1, 0, 0}, {1, 0, 0}, {0.5f, 0.5f});
  const SkinnedVertices out = skin_linear_blend(m, joints);
  EXPECT_TRUE(all_finite(out));
  expect_near(out.normals[0], {1, 0, 0}, 1e-15);
}

TEST(MirroredJoints, DualQuaternionHemisphereTieKeepsTheCanonicalSigns) {
  // Mirrored along x and along y: J3_a = diag(-1, 1, 1) = Q_a, J3_b = diag(1, -1, 1) = Q_b, S = I.
  // SPEC 3 uses (-Q)(-S): R_a = diag(1, -1, -1) = Rx(pi), quaternion (x, y, z, w) = (1, 0, 0, 0);
  // R_b = diag(-1, 1, -1) = Ry(pi), (0, 1, 0, 0); both stretches -I. dot(q_a, q_b) = 0: a tie,
  // which keeps the canonical signs (reference.hpp), so half-and-half the real part is
  // (0.5, 0.5, 0, 0) / |.|: the half turn about (1, 1, 0) / sqrt 2, R = [[0 1 0] [1 0 0] [0 0 -1]]
  // (rows). Translation t_a = (1, 0, 0), t_b = 0: t = 2 dual conj(real) =
  // 0.5 (t_a (1 + q_a conj q_b) + t_b (1 + q_b conj q_a)) with q_a conj q_b = i (-j) = -k, so
  // t = 0.5 (i + j) = (0.5, 0.5, 0). p = (1, 2, 3): R (-p) + t = (-2, -1, 3) + t = (-1.5, -0.5, 3).
  // Normal: M_n = R (-I) = [[0 -1 0] [-1 0 0] [0 0 1]], orthogonal and symmetric, so
  // inverse(M_n)^T (1, 0, 0) = (0, -1, 0). The other hemisphere would give (2.5, 1.5, 3).
  const std::vector<glm::dmat4> joints = {affine(diag(-1, 1, 1), {1, 0, 0}), affine(diag(1, -1, 1), {})};
  for (const bool swapped : {false, true}) {
    SkinnedMesh m = vertex({1, 2, 3}, {1, 0, 0}, {0.5f, 0.5f});
    if (swapped) m.joint_indices = {1, 0};  // the pivot is the other joint: same answer
    const SkinnedVertices out = skin_dual_quaternion(m, joints);
    SCOPED_TRACE(swapped);
    expect_near(out.positions[0], {-1.5, -0.5, 3}, 1e-14);
    expect_near(out.normals[0], {0, -1, 0}, 1e-14);
  }
  // Rounding noise of either sign around the tie (world rotations of +-1e-7 rad: dot ~ +-5e-8,
  // what float32 produces) decides nothing: both stay within 1e-6 of the exact answer.
  for (const double eps : {1e-7, -1e-7}) {
    const glm::dmat3 tilt = glm::dmat3(glm::rotate(glm::dmat4(1.0), eps, glm::normalize(glm::dvec3(1, 2, 2))));
    const std::vector<glm::dmat4> noisy = {affine(diag(-1, 1, 1), {1, 0, 0}), affine(tilt * diag(1, -1, 1), {})};
    const SkinnedVertices out = skin_dual_quaternion(vertex({1, 2, 3}, {1, 0, 0}, {0.5f, 0.5f}), noisy);
    SCOPED_TRACE(eps);
    expect_near(out.positions[0], {-1.5, -0.5, 3}, 1e-6);
    expect_near(out.normals[0], {0, -1, 0}, 1e-6);
  }
}

TEST(MirroredJoints, DualQuaternionOneInfluenceOfATiedPairIsTheMatrix) {
  // Either joint of the tied pair alone reproduces J p (rotation and stretch recombine).
  const std::vector<glm::dmat4> joints = {affine(diag(-1, 1, 1), {1, 0, 0}), affine(diag(1, -1, 1), {0, 0, 2})};
  for (const float w0 : {1.0f, 0.0f}) {
    const SkinnedVertices out = skin_dual_quaternion(vertex({1, 2, 3}, {1, 0, 0}, {w0, 1 - w0}), joints);
    expect_near(out.positions[0], w0 == 1.0f ? glm::dvec3(0, 2, 3) : glm::dvec3(1, -2, 5), 1e-15);
    expect_near(out.normals[0], w0 == 1.0f ? glm::dvec3(-1, 0, 0) : glm::dvec3(1, 0, 0), 1e-15);
  }
}

TEST(SingularJoints, DualQuaternionSingularMirroredJointTakesTheNearestRotation) {
  // J3 = Rz(90) diag(1, 1, -1e-14): det -1e-14 is singular by SPEC 3 (<= 1e-12), so its sign
  // counts for nothing: the rotation is the nearest proper one, Rz(90) (not -Q = Rz(270)), and
  // S = sym(Rz(90)^T J3) = diag(1, 1, -1e-14). Half-and-half with the identity: Rz(45) and
  // S = diag(1, 1, 0.5 - 5e-15); p = (1, 1, 1) -> Rz(45) (1, 1, 0.5) = (0, sqrt 2, 0.5).
  const std::vector<glm::dmat4> joints = {affine(rot_z(kPi / 2) * diag(1, 1, -1e-14), {}), glm::dmat4(1.0)};
  const SkinnedVertices out = skin_dual_quaternion(vertex({1, 1, 1}, {0, 0, 1}, {0.5f, 0.5f}), joints);
  expect_near(out.positions[0], {0, std::sqrt(2.0), 0.5}, 1e-14);
  expect_near(out.normals[0], {0, 0, 1}, 1e-15);  // the identity joint's normal
}

TEST(SingularJoints, SingularJointAddsNothingToTangents) {
  // A flat joint Rz(90) diag(1, 0, 1) at 0.2 and the identity at 0.8: the flat joint moves the
  // position (0.2 Rz(90) (1, 0, 0) + 0.8 (1, 0, 0) = (0.8, 0.2, 0)) but adds nothing to normals or
  // tangents, which stay the identity's: n = (0, 0, 1) and t = (1, 0, 0), not the blend
  // normalize(0.2 (0, 1, 0) + 0.8 (1, 0, 0)).
  const std::vector<glm::dmat4> joints = {affine(rot_z(kPi / 2) * diag(1, 0, 1), {}), glm::dmat4(1.0)};
  SkinnedMesh m = vertex({1, 0, 0}, {0, 0, 1}, {0.2f, 0.8f});
  m.tangents = {glm::vec4(1, 0, 0, 1)};
  const SkinnedVertices lbs = skin_linear_blend(m, joints);
  expect_near(lbs.positions[0], {0.8, 0.2, 0}, 1e-7);  // weights are float
  expect_near(lbs.normals[0], {0, 0, 1}, 1e-15);
  expect_near(lbs.tangents[0], {1, 0, 0}, 1e-15);
  const SkinnedVertices dqs = skin_dual_quaternion(m, joints);
  expect_near(dqs.normals[0], {0, 0, 1}, 1e-15);
  expect_near(dqs.tangents[0], {1, 0, 0}, 1e-15);
}

}  // namespace
}  // namespace vkskin::cpu
