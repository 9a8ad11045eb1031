// SPDX-License-Identifier: MIT
// Closed forms worked by hand for the sampling and skinning rules that simple inputs cannot tell
// apart: tangent scaling and roles, STEP edges, more than four influences, the DQS pivot.
#include "vkskin/cpu/reference.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <cmath>

namespace vkskin::cpu {
namespace {

glm::dvec4 xyzw(const glm::quat& q) { return {q.x, q.y, q.z, q.w}; }
glm::dvec4 xyzw(const glm::dquat& q) { return {q.x, q.y, q.z, q.w}; }

void expect_near(const glm::dvec4& a, const glm::dvec4& b, double tol) {
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(a[i], b[i], tol) << "component " << i;
}
void expect_near(const glm::dvec3& a, const glm::dvec3& b, double tol) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], tol) << "component " << i;
}

// (x, y, z, w) storage order; GLM's constructor takes w first.
glm::quat q_xyzw(float x, float y, float z, float w) { return glm::quat(w, x, y, z); }

// Keys at 0, 2.5 and 3 with asymmetric tangents; the in-tangent of the first key and the
// out-tangent of the last are never used, and are large so that using them shows.
Track<glm::quat> cubic_rotation() {
  Track<glm::quat> t;
  t.interpolation = Interpolation::CubicSpline;
  t.times = {0.0f, 2.5f, 3.0f};
  t.values = {q_xyzw(9, 9, 9, 9),       q_xyzw(0, 0, 0, 1),     q_xyzw(0.2f, 0, 0.4f, 0),  // key 0
              q_xyzw(0, -0.3f, 0.1f, 0.5f), q_xyzw(0, 0, 0.6f, 0.8f), q_xyzw(0.1f, 0.2f, 0, -0.1f),  // key 1
              q_xyzw(0.3f, 0, -0.2f, 0), q_xyzw(0.6f, 0, 0, 0.8f), q_xyzw(-7, 7, -7, 7)};  // key 2
  return t;
}

TEST(CubicSpline, RotationScalesTangentsByTheKeyInterval) {
  const Track<glm::quat> t = cubic_rotation();
  const glm::dvec4 p0 = xyzw(t.values[1]), m0 = xyzw(t.values[2]);  // value, out-tangent of key 0
  const glm::dvec4 m1 = xyzw(t.values[3]), p1 = xyzw(t.values[4]);  // in-tangent, value of key 1
  // t = 1: u = 0.4, dt = 2.5; h00 = 0.648, h10 = 0.144, h01 = 0.352, h11 = -0.096.
  const glm::dvec4 a = 0.648 * p0 + 0.144 * 2.5 * m0 + 0.352 * p1 - 0.096 * 2.5 * m1;
  expect_near(xyzw(sample_track(t, 1.0)), a / glm::length(a), 1e-12);
  // t = 2: u = 0.8; h00 = 0.104, h10 = 0.032, h01 = 0.896, h11 = -0.128.
  const glm::dvec4 b = 0.104 * p0 + 0.032 * 2.5 * m0 + 0.896 * p1 - 0.128 * 2.5 * m1;
  expect_near(xyzw(sample_track(t, 2.0)), b / glm::length(b), 1e-12);
  // Second segment, t = 2.75: u = 0.5, dt = 0.5: h = (0.5, 0.125, 0.5, -0.125).
  const glm::dvec4 m0b = xyzw(t.values[5]), m1b = xyzw(t.values[6]), p2 = xyzw(t.values[7]);
  const glm::dvec4 c = 0.5 * p1 + 0.125 * 0.5 * m0b + 0.5 * p2 - 0.125 * 0.5 * m1b;
  expect_near(xyzw(sample_track(t, 2.75)), c / glm::length(c), 1e-12);
  // On, before and after keys: the (normalized) key value.
  expect_near(xyzw(sample_track(t, 2.5)), p1 / glm::length(p1), 1e-15);
  expect_near(xyzw(sample_track(t, -1.0)), p0, 0.0);
  expect_near(xyzw(sample_track(t, 5.0)), p2 / glm::length(p2), 1e-15);
}

TEST(CubicSpline, TranslationAndScaleScaleTangentsByTheKeyInterval) {
  Track<glm::vec3> t;
  t.interpolation = Interpolation::CubicSpline;
  t.times = {1.0f, 3.5f, 4.0f};
  t.values = {glm::vec3(100),       glm::vec3(1, 2, 3), glm::vec3(0.5f, -1, 2),  // key 0: in, value, out
              glm::vec3(-2, 0, 1),  glm::vec3(4, 0, -1), glm::vec3(3, 3, 0),     // key 1
              glm::vec3(1, 0, -4),  glm::vec3(0, 1, 0),  glm::vec3(-100)};       // key 2
  const glm::dvec3 p0(1, 2, 3), m0(0.5, -1, 2), m1(-2, 0, 1), p1(4, 0, -1);
  // t = 2: u = 0.4, dt = 2.5.
  expect_near(sample_track(t, 2.0), 0.648 * p0 + 0.144 * 2.5 * m0 + 0.352 * p1 - 0.096 * 2.5 * m1, 1e-12);
  // t = 3.75: second segment, u = 0.5, dt = 0.5.
  const glm::dvec3 m0b(3, 3, 0), m1b(1, 0, -4), p2(0, 1, 0);
  expect_near(sample_track(t, 3.75), 0.5 * p1 + 0.0625 * m0b + 0.5 * p2 - 0.0625 * m1b, 1e-12);
  expect_near(sample_track(t, 3.5), p1, 0.0);
  expect_near(sample_track(t, 9.0), p2, 0.0);
}

TEST(Step, HoldsTheKeyAtOrBeforeIncludingOnKeysAndPastTheEnd) {
  Track<glm::vec3> t;
  t.interpolation = Interpolation::Step;
  t.times = {0.5f, 1.0f, 2.25f};
  t.values = {glm::vec3(1), glm::vec3(2), glm::vec3(3)};
  EXPECT_EQ(sample_track(t, 0.0), glm::dvec3(1));
  EXPECT_EQ(sample_track(t, 0.5), glm::dvec3(1));
  EXPECT_EQ(sample_track(t, 0.99), glm::dvec3(1));
  EXPECT_EQ(sample_track(t, 1.0), glm::dvec3(2));
  EXPECT_EQ(sample_track(t, 2.2499), glm::dvec3(2));
  EXPECT_EQ(sample_track(t, 2.25), glm::dvec3(3));
  EXPECT_EQ(sample_track(t, 7.0), glm::dvec3(3));
  Track<glm::quat> r;
  r.interpolation = Interpolation::Step;
  r.times = {0.0f, 1.0f};
  r.values = {q_xyzw(0, 0, 0, 1), q_xyzw(0, 0.6f, 0, 0.8f)};
  const glm::dvec4 second = xyzw(r.values[1]) / glm::length(xyzw(r.values[1]));
  expect_near(xyzw(sample_track(r, 0.999)), {0, 0, 0, 1}, 0.0);
  expect_near(xyzw(sample_track(r, 1.0)), second, 1e-15);
  expect_near(xyzw(sample_track(r, 3.0)), second, 1e-15);
}

glm::dmat4 joint(int i) {
  // Distinct rotations, translations and non-uniform scales per joint.
  const glm::dvec3 axis = glm::normalize(glm::dvec3(1 + i, 2 - i, 0.5 * i - 1));
  return glm::translate(glm::dmat4(1.0), glm::dvec3(i, -0.5 * i, 0.25 * i * i)) *
         glm::rotate(glm::dmat4(1.0), 0.3 + 0.4 * i, axis) * glm::scale(glm::dmat4(1.0), glm::dvec3(1 + 0.1 * i, 1, 0.8));
}

class ManyInfluences : public testing::TestWithParam<int> {};

TEST_P(ManyInfluences, LinearBlendUsesEverySlot) {
  const int k = GetParam();
  SkinnedMesh m;
  m.positions = {glm::vec3(0.5f, -1.0f, 2.0f)};
  m.normals = {glm::vec3(0.0f, 0.6f, 0.8f)};
  m.influences_per_vertex = uint32_t(k);
  std::vector<glm::dmat4> joints;
  double total = 0.0;
  for (int i = 0; i < k; ++i) total += 1 + i;
  for (int i = 0; i < k; ++i) {
    joints.push_back(joint(i));
    m.skin_joints.push_back(i);
    m.joint_indices.push_back(uint32_t(k - 1 - i));  // slots in reverse joint order
    m.weights.push_back(float((1 + i) / total));      // unequal; the last slots weigh most
  }
  glm::dvec3 p(0.0), n(0.0);
  for (int i = 0; i < k; ++i) {
    const glm::dmat4& j = joints[k - 1 - i];
    const double w = m.weights[i];
    p += w * glm::dvec3(j * glm::dvec4(0.5, -1.0, 2.0, 1.0));
    n += w * (glm::transpose(glm::inverse(glm::dmat3(j))) * glm::dvec3(m.normals[0]));
  }
  const SkinnedVertices out = skin_linear_blend(m, joints);
  expect_near(out.positions[0], p, 1e-14);
  expect_near(out.normals[0], glm::normalize(n), 1e-14);
}

INSTANTIATE_TEST_SUITE_P(Slots, ManyInfluences, testing::Values(5, 6, 9, 12));

// Hamilton product, written out here rather than taken from the library.
glm::dvec4 hamilton(const glm::dvec4& a, const glm::dvec4& b) {  // (x, y, z, w)
  return {a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y, a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
          a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w, a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z};
}

TEST(DualQuaternion, AntipodalBlendPivotsOnTheFirstNonZeroInfluence) {
  // Three rotations 145 degrees about axes 120 degrees apart in the xy-plane: w = 0.3 > 0 each, and
  // every pair of quaternions has a negative dot product (-0.5 s^2 + w^2 < 0). Which one is the
  // pivot decides the signs: with B (slot 1, the first non-zero weight), C and D are flipped.
  const double w = 0.3, s = std::sqrt(1 - w * w);
  const double c120 = -0.5, s120 = std::sqrt(3.0) / 2;
  const glm::dvec4 qa(0, 0, 1, 0);  // slot 0, weight 0: never the pivot
  const glm::dvec4 qb(s, 0, 0, w), qc(s * c120, s * s120, 0, w), qd(s * c120, -s * s120, 0, w);
  const glm::dvec3 tb(1, 0, 0), tc(0, 2, 0), td(0, 0, 3);
  auto matrix = [](const glm::dvec4& q, const glm::dvec3& t) {
    glm::dmat4 m = glm::mat4_cast(glm::dquat(q.w, q.x, q.y, q.z));
    m[3] = glm::dvec4(t, 1);
    return m;
  };
  const std::vector<glm::dmat4> joints = {matrix(qa, {}), matrix(qb, tb), matrix(qc, tc), matrix(qd, td)};
  SkinnedMesh m;
  m.positions = {glm::vec3(0.3f, -0.5f, 1.0f)};
  m.normals = {glm::vec3(0, 0, 1)};
  m.influences_per_vertex = 4;
  m.skin_joints = {0, 1, 2, 3};
  m.joint_indices = {0, 1, 2, 3};
  m.weights = {0.0f, 0.2f, 0.3f, 0.5f};
  const double wb = m.weights[1], wc = m.weights[2], wd = m.weights[3];
  // Blend with signs (+, -, -); dual parts 0.5 (t, 0) q.
  auto dual = [](const glm::dvec4& q, const glm::dvec3& t) { return 0.5 * hamilton(glm::dvec4(t, 0), q); };
  const glm::dvec4 real = wb * qb - wc * qc - wd * qd;
  const glm::dvec4 du = wb * dual(qb, tb) - wc * dual(qc, tc) - wd * dual(qd, td);
  const double len = glm::length(real);
  const glm::dvec4 r = real / len, d = du / len;
  // t = 2 d conj(r); p' = r p conj(r) + t.
  const glm::dvec4 conj(-r.x, -r.y, -r.z, r.w);
  const glm::dvec4 t = 2.0 * hamilton(d, conj);
  const glm::dvec4 rotated = hamilton(hamilton(r, glm::dvec4(0.3, -0.5, 1.0, 0)), conj);
  const glm::dvec3 expected = glm::dvec3(rotated) + glm::dvec3(t);
  const SkinnedVertices out = skin_dual_quaternion(m, joints);
  expect_near(out.positions[0], expected, 1e-6);  // positions stored as float: 0.3f, -0.5f
  // The stretch blend is linear: the float weights sum to 1 + 1.5e-8, and S_i = I.
  const glm::dvec4 exact_rotated =
      hamilton(hamilton(r, glm::dvec4((wb + wc + wd) * glm::dvec3(m.positions[0]), 0)), conj);
  expect_near(out.positions[0], glm::dvec3(exact_rotated) + glm::dvec3(t), 1e-14);
  const glm::dvec4 normal = hamilton(hamilton(r, glm::dvec4(0, 0, 1, 0)), conj);
  expect_near(out.normals[0], glm::dvec3(normal), 1e-14);
  // The same vertex with B as the heaviest but not first influence still pivots on slot 1.
  m.weights = {0.0f, 0.5f, 0.3f, 0.2f};
  const glm::dvec4 real2 = 0.5 * qb - 0.3 * qc - 0.2 * qd;
  const glm::dvec4 r2 = real2 / glm::length(real2);
  const glm::dvec4 n2 = hamilton(hamilton(r2, glm::dvec4(0, 0, 1, 0)), glm::dvec4(-r2.x, -r2.y, -r2.z, r2.w));
  expect_near(skin_dual_quaternion(m, joints).normals[0], glm::dvec3(n2), 1e-6);
}

TEST(DualQuaternion, TwoNearlyOppositeQuaternionsTakeTheShortWay) {
  // 170 and -170 degrees about z (canonical quaternions w >= 0: dot < 0). Half-and-half is the
  // 180 degree turn, not the identity that a blend without the hemisphere flip gives.
  const double a = 170.0 * 3.14159265358979323846 / 180.0;
  const std::vector<glm::dmat4> joints = {glm::rotate(glm::dmat4(1.0), a, glm::dvec3(0, 0, 1)),
                                          glm::rotate(glm::dmat4(1.0), -a, glm::dvec3(0, 0, 1))};
  SkinnedMesh m;
  m.positions = {glm::vec3(1, 0, 0)};
  m.influences_per_vertex = 2;
  m.skin_joints = {0, 1};
  m.joint_indices = {0, 1};
  m.weights = {0.5f, 0.5f};
  expect_near(skin_dual_quaternion(m, joints).positions[0], {-1, 0, 0}, 1e-14);
}

}  // namespace
}  // namespace vkskin::cpu
