// SPDX-License-Identifier: MIT
#include "vkskin/cpu/reference.hpp"
#include "vkskin/model/w1.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <gtest/gtest.h>

#include <cmath>

namespace vkskin::cpu {
namespace {

constexpr double kPi = 3.14159265358979323846;

Track<glm::vec3> line_track(Interpolation mode) {
  Track<glm::vec3> t;
  t.interpolation = mode;
  t.times = {1.0f, 2.0f, 4.0f};
  t.values = {glm::vec3(0, 0, 0), glm::vec3(10, 0, 0), glm::vec3(10, 20, 0)};
  return t;
}

TEST(Sampling, LinearLerpsAndClampsToEndKeys) {
  const Track<glm::vec3> t = line_track(Interpolation::Linear);
  EXPECT_EQ(sample_track(t, 1.5), glm::dvec3(5, 0, 0));
  EXPECT_EQ(sample_track(t, 3.0), glm::dvec3(10, 10, 0));
  EXPECT_EQ(sample_track(t, 2.0), glm::dvec3(10, 0, 0));   // exactly on a key
  EXPECT_EQ(sample_track(t, -7.0), glm::dvec3(0, 0, 0));   // before the first key
  EXPECT_EQ(sample_track(t, 99.0), glm::dvec3(10, 20, 0));  // after the last key
}

TEST(Sampling, StepHoldsTheKeyAtOrBefore) {
  const Track<glm::vec3> t = line_track(Interpolation::Step);
  EXPECT_EQ(sample_track(t, 1.999), glm::dvec3(0, 0, 0));
  EXPECT_EQ(sample_track(t, 2.0), glm::dvec3(10, 0, 0));
  EXPECT_EQ(sample_track(t, 3.9), glm::dvec3(10, 0, 0));
}

TEST(Sampling, CubicSplineIsGltfHermiteWithScaledTangents) {
  Track<glm::vec3> t;
  t.interpolation = Interpolation::CubicSpline;
  t.times = {0.0f, 2.0f};
  // (in-tangent, value, out-tangent) per key
  t.values = {glm::vec3(9), glm::vec3(0), glm::vec3(1, 0, 0), glm::vec3(0, 3, 0), glm::vec3(4, 0, 0), glm::vec3(7)};
  // p(u) = h00 p0 + h10 dt m0 + h01 p1 + h11 dt m1 at u = 0.5: h = (0.5, 0.125, 0.5, -0.125), dt = 2.
  const glm::dvec3 mid = sample_track(t, 1.0);
  EXPECT_NEAR(mid.x, 0.5 * 0 + 0.125 * 2 * 1 + 0.5 * 4 - 0.125 * 2 * 0, 1e-12);
  EXPECT_NEAR(mid.y, -0.125 * 2 * 3, 1e-12);
  EXPECT_EQ(sample_track(t, 2.0), glm::dvec3(4, 0, 0));
  EXPECT_EQ(sample_track(t, -1.0), glm::dvec3(0, 0, 0));
}

TEST(Sampling, RotationSlerpsOnTheShorterArc) {
  Track<glm::quat> t;
  t.times = {0.0f, 1.0f};
  const glm::quat a = glm::angleAxis(0.0f, glm::vec3(0, 0, 1));
  const glm::quat b = -glm::angleAxis(float(kPi / 2), glm::vec3(0, 0, 1));  // same rotation as +, far hemisphere
  t.values = {a, b};
  const glm::dquat mid = sample_track(t, 0.5);
  // Shorter arc: a 45 degree rotation about z, not 135 degrees the long way.
  const glm::dvec3 x = mid * glm::dvec3(1, 0, 0);
  EXPECT_NEAR(x.x, std::cos(kPi / 4), 1e-14);
  EXPECT_NEAR(x.y, std::sin(kPi / 4), 1e-14);
  // Constant angular velocity: a quarter of the way is 22.5 degrees.
  const glm::dvec3 q = sample_track(t, 0.25) * glm::dvec3(1, 0, 0);
  EXPECT_NEAR(std::atan2(q.y, q.x), kPi / 8, 1e-14);
}

TEST(Sampling, CubicRotationIsNormalized) {
  Track<glm::quat> t;
  t.interpolation = Interpolation::CubicSpline;
  t.times = {0.0f, 1.0f};
  const glm::quat zero(0, 0, 0, 0);
  t.values = {zero, glm::quat(1, 0, 0, 0), zero, zero, glm::angleAxis(1.0f, glm::vec3(1, 0, 0)), zero};
  const glm::dquat mid = sample_track(t, 0.5);
  EXPECT_NEAR(glm::length(mid), 1.0, 1e-12);
  // With zero tangents the components follow smoothstep; normalizing gives half the angle.
  EXPECT_NEAR(2.0 * std::atan2(mid.x, mid.w), 2.0 * std::atan2(std::sin(0.5), 1.0 + std::cos(0.5)), 1e-6);
}

TEST(Sampling, LoopWrapsAndClampDoesNot) {
  EXPECT_DOUBLE_EQ(wrap_time(2.5, 2.0, WrapMode::Loop), 0.5);
  EXPECT_DOUBLE_EQ(wrap_time(-0.5, 2.0, WrapMode::Loop), 1.5);
  EXPECT_DOUBLE_EQ(wrap_time(2.5, 2.0, WrapMode::Clamp), 2.5);
}

TEST(Sampling, JointWithoutChannelKeepsRest) {
  Character c = make_w1_character();
  c.clip.joints[5] = JointTracks{};
  c.skeleton.rest[5].translation = glm::vec3(1, 2, 3);
  const LocalPose pose = sample_clip(c.skeleton, &c.clip, 0.7, WrapMode::Clamp);
  EXPECT_EQ(pose.translation[5], glm::dvec3(1, 2, 3));
  EXPECT_EQ(pose.rotation[5], glm::dquat(1, 0, 0, 0));
}

TEST(Compose, ParentsComposeBeforeChildren) {
  const Character c = make_w1_character();
  const LocalPose pose = sample_clip(c.skeleton, &c.clip, 0.61, WrapMode::Clamp);
  const glm::dmat4 root = glm::dmat4(1.0);
  const std::vector<glm::dmat4> world = compose(c.skeleton, pose, root);
  for (size_t j = 0; j < 64; ++j) {
    EXPECT_NEAR(glm::length(pose.rotation[j]), 1.0, 1e-12);
    const glm::dmat4 local = glm::translate(glm::dmat4(1.0), pose.translation[j]) * glm::mat4_cast(pose.rotation[j]) *
                             glm::scale(glm::dmat4(1.0), pose.scale[j]);
    const int p = c.skeleton.parents[j];
    const glm::dmat4 expected = p < 0 ? local : world[p] * local;
    for (int col = 0; col < 4; ++col) {
      for (int row = 0; row < 4; ++row) EXPECT_NEAR(world[j][col][row], expected[col][row], 1e-12);
    }
  }
}

TEST(Compose, TwoJointArmByHand) {
  // Shoulder at (0,1,0) rotated 90 degrees about z; elbow 2 along the shoulder's x; elbow bent 90 about z.
  Skeleton s;
  s.parents = {-1, 0};
  s.rest.resize(2);
  s.rest[0].translation = glm::vec3(0, 1, 0);
  s.rest[0].rotation = glm::angleAxis(float(kPi / 2), glm::vec3(0, 0, 1));
  s.rest[1].translation = glm::vec3(2, 0, 0);
  s.rest[1].rotation = glm::angleAxis(float(kPi / 2), glm::vec3(0, 0, 1));
  const std::vector<glm::dmat4> world = compose(s, rest_pose(s), glm::translate(glm::dmat4(1.0), glm::dvec3(5, 0, 0)));
  // Elbow: (5,0,0) + (0,1,0) + Rz(90) (2,0,0) = (5, 3, 0). A point 1 along the elbow's x: Rz(180) (1,0,0) = (-1,0,0).
  const glm::dvec4 elbow = world[1] * glm::dvec4(0, 0, 0, 1);
  EXPECT_NEAR(elbow.x, 5.0, 1e-14);
  EXPECT_NEAR(elbow.y, 3.0, 1e-14);
  const glm::dvec4 hand = world[1] * glm::dvec4(1, 0, 0, 1);
  EXPECT_NEAR(hand.x, 4.0, 1e-14);
  EXPECT_NEAR(hand.y, 3.0, 1e-14);
  EXPECT_NEAR(hand.z, 0.0, 1e-14);
}

}  // namespace
}  // namespace vkskin::cpu
