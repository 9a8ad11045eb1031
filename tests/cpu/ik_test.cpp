// SPDX-License-Identifier: MIT
// SPEC 13 two_bone and aim on the CPU reference, against closed forms worked out by hand, and the
// request checks of model/ik.hpp.
#include "vkskin/cpu/ik.hpp"
#include "vkskin/model/error.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace vkskin::cpu {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTol = 1e-12;

// 0 shoulder (origin), 1 elbow (l1 along +x), 2 hand (l2 along +y from the elbow: a right angle),
// 3 finger below the hand, 4 a sibling of the shoulder.
Skeleton arm(float l1 = 1.0f, float l2 = 1.0f) {
  Skeleton s;
  s.names = {"shoulder", "elbow", "hand", "finger", "other"};
  s.parents = {-1, 0, 1, 2, -1};
  s.rest.resize(5);
  s.rest[1].translation = {l1, 0.0f, 0.0f};
  s.rest[2].translation = {0.0f, l2, 0.0f};
  s.rest[3].translation = {0.0f, 0.25f, 0.0f};
  s.rest[4].translation = {5.0f, 0.0f, 0.0f};
  return s;
}

IkRequest two_bone(glm::dvec3 target, glm::dvec3 pole) {
  IkRequest r;
  r.type = IkType::TwoBone;
  r.start = 0;
  r.mid = 1;
  r.end = 2;
  r.target = target;
  r.pole = pole;
  return r;
}

struct Solved {
  LocalPose pose;
  std::vector<glm::dmat4> world;
  std::vector<bool> reached;
};

Solved solve(const Skeleton& s, std::vector<IkRequest> requests, const glm::dmat4& root = glm::dmat4(1.0)) {
  Solved out{rest_pose(s), {}, {}};
  out.world = compose(s, out.pose, root);
  out.reached = apply_ik(s, out.pose, out.world, requests, root);
  // The world matrices left are those of the corrected pose.
  const std::vector<glm::dmat4> fresh = compose(s, out.pose, root);
  for (size_t j = 0; j < fresh.size(); ++j) {
    for (int c = 0; c < 4; ++c) {
      for (int k = 0; k < 4; ++k) {
        EXPECT_TRUE(std::isfinite(out.world[j][c][k]));
        EXPECT_NEAR(out.world[j][c][k], fresh[j][c][k], 1e-12) << "joint " << j;
      }
    }
  }
  return out;
}

glm::dvec3 position(const Solved& s, size_t j) { return glm::dvec3(s.world[j][3]); }

void expect_near(const glm::dvec3& a, const glm::dvec3& b, double tol, const char* what) {
  EXPECT_NEAR(a.x, b.x, tol) << what;
  EXPECT_NEAR(a.y, b.y, tol) << what;
  EXPECT_NEAR(a.z, b.z, tol) << what;
}

// Rodrigues' rotation of v about the unit axis k by angle a.
glm::dvec3 rotate(const glm::dvec3& v, const glm::dvec3& k, double a) {
  return v * std::cos(a) + glm::cross(k, v) * std::sin(a) + k * glm::dot(k, v) * (1.0 - std::cos(a));
}

// Where the elbow of a chain l1, l2 reaching a point at distance d along unit u must be, bent
// towards the unit pole p (perpendicular to u): law of cosines.
glm::dvec3 elbow(double l1, double l2, double d, const glm::dvec3& u, const glm::dvec3& p) {
  const double x = (l1 * l1 - l2 * l2 + d * d) / (2.0 * d);
  return u * x + p * std::sqrt(l1 * l1 - x * x);
}

TEST(IkTwoBone, RightAngleArmReachesAPointOnItsCircle) {
  // The hand moves on the sphere of radius sqrt(2) about the shoulder: the elbow keeps its right
  // angle, and the pole +z sets the bend.
  const glm::dvec3 u = glm::normalize(glm::dvec3(-1.0, 1.0, 0.0));
  const glm::dvec3 target = u * std::sqrt(2.0);
  const Solved s = solve(arm(), {two_bone(target, {0.0, 0.0, 1.0})});
  EXPECT_TRUE(s.reached[0]);
  expect_near(position(s, 2), target, kTol, "hand on the target");
  expect_near(position(s, 1), u * (std::sqrt(2.0) / 2.0) + glm::dvec3(0, 0, 1) * std::sqrt(0.5), kTol, "elbow");
  // The elbow angle stayed 90 degrees: its correction is the identity.
  const glm::dquat mid = s.pose.rotation[1];
  EXPECT_NEAR(std::abs(mid.w), 1.0, kTol);
  // The finger follows the hand rigidly (the subtree was recomposed).
  EXPECT_NEAR(glm::length(position(s, 3) - position(s, 2)), 0.25, kTol);
}

TEST(IkTwoBone, ThePolePicksTheBendSide) {
  const glm::dvec3 u(1.0, 0.0, 0.0);
  for (const glm::dvec3 pole : {glm::dvec3(0, 1, 0), glm::dvec3(0, -1, 0), glm::dvec3(0, 0, 1), glm::dvec3(0, 0, -1)}) {
    const Solved s = solve(arm(), {two_bone(u * 1.2, pole)});
    EXPECT_TRUE(s.reached[0]);
    expect_near(position(s, 2), u * 1.2, kTol, "hand");
    expect_near(position(s, 1), elbow(1.0, 1.0, 1.2, u, pole), kTol, "elbow on the pole's side");
  }
  // A pole with a component along the target line counts by its perpendicular part.
  const Solved tilted = solve(arm(), {two_bone(u * 1.2, glm::normalize(glm::dvec3(0.7, 0.0, -1.0)))});
  expect_near(position(tilted, 1), elbow(1.0, 1.0, 1.2, u, {0, 0, -1}), kTol, "tilted pole");
}

TEST(IkTwoBone, BeyondReachWithSoftenOneStretchesStraight) {
  const glm::dvec3 u = glm::normalize(glm::dvec3(1.0, 2.0, -2.0));
  IkRequest r = two_bone(u * 3.0, {0, 0, 1});
  r.soften = 1.0;
  const Solved s = solve(arm(), {r});
  EXPECT_FALSE(s.reached[0]);
  expect_near(position(s, 1), u, kTol, "elbow on the line");
  expect_near(position(s, 2), u * 2.0, kTol, "hand at full length towards the target");
}

TEST(IkTwoBone, SoftenHalfFollowsTheFormula) {
  // soften 0.5 on a chain of 2: da = 1, ds = 1; the hand stops at d' = da + ds - ds 3^4 / (a + 3)^4.
  const glm::dvec3 u = glm::normalize(glm::dvec3(0.0, 1.0, 1.0));
  for (const double d : {1.5, 2.0, 4.0}) {
    IkRequest r = two_bone(u * d, {1, 0, 0});
    r.soften = 0.5;
    const Solved s = solve(arm(), {r});
    const double a = (d - 1.0) / 1.0;
    const double expected = 1.0 + 1.0 - 81.0 / std::pow(a + 3.0, 4.0);
    EXPECT_FALSE(s.reached[0]) << d;
    expect_near(position(s, 2), u * expected, kTol, "hand at the softened distance");
    expect_near(position(s, 1), elbow(1.0, 1.0, expected, u, {1, 0, 0}), kTol, "elbow");
  }
  // Inside da nothing is softened, and the target is reached.
  IkRequest inside = two_bone(u * 0.9, {1, 0, 0});
  inside.soften = 0.5;
  const Solved s = solve(arm(), {inside});
  EXPECT_TRUE(s.reached[0]);
  expect_near(position(s, 2), u * 0.9, kTol, "reached inside da");
}

TEST(IkTwoBone, TargetInsideTheBoneDifferenceFoldsTheChain) {
  // l1 = 2, l2 = 1: no point closer than 1 can be reached; the chain folds flat towards it.
  const glm::dvec3 u(0.0, 1.0, 0.0);
  const Solved s = solve(arm(2.0f, 1.0f), {two_bone(u * 0.5, {0, 0, 1})});
  EXPECT_FALSE(s.reached[0]);
  expect_near(position(s, 2), u * 1.0, 1e-7, "hand at |l1 - l2| towards the target");
  EXPECT_NEAR(glm::length(position(s, 1)), 2.0, kTol);
  EXPECT_NEAR(glm::length(position(s, 2) - position(s, 1)), 1.0, kTol);
}

TEST(IkTwoBone, TwistTurnsTheChainAboutTheTargetLine) {
  const glm::dvec3 u = glm::normalize(glm::dvec3(1.0, 1.0, 1.0));
  const glm::dvec3 pole = glm::normalize(glm::cross(u, glm::dvec3(0, 0, 1)));
  const Solved plain = solve(arm(), {two_bone(u * 1.5, pole)});
  for (const double twist : {0.7, -2.0, kPi}) {
    IkRequest r = two_bone(u * 1.5, pole);
    r.twist = twist;
    const Solved s = solve(arm(), {r});
    EXPECT_TRUE(s.reached[0]);
    expect_near(position(s, 2), u * 1.5, kTol, "hand stays on the target");
    expect_near(position(s, 1), rotate(position(plain, 1), u, twist), kTol, "elbow turned by the twist");
  }
}

TEST(IkTwoBone, WeightZeroGivesTheInputPoseAndWeightOneReaches) {
  Skeleton sk = arm();
  // A float rotation is not unit in double: re-normalizing it would change its bits.
  sk.rest[0].rotation = glm::angleAxis(0.3f, glm::normalize(glm::vec3(1.0f, 2.0f, 3.0f)));
  const LocalPose input = rest_pose(sk);
  const std::vector<glm::dmat4> world = compose(sk, input);
  IkRequest r = two_bone({0.3, 1.1, 0.4}, {0, 0, 1});
  r.weight = 0.0;
  const Solved zero = solve(sk, {r});
  EXPECT_FALSE(zero.reached[0]);
  for (size_t j = 0; j < world.size(); ++j) {
    EXPECT_EQ(zero.pose.rotation[j], input.rotation[j]) << "bit for bit, joint " << j;
    EXPECT_EQ(zero.world[j], world[j]);
  }
  r.weight = 1.0;
  const Solved one = solve(sk, {r});
  EXPECT_TRUE(one.reached[0]);
  expect_near(position(one, 2), r.target, kTol, "weight 1 reaches");
  // In between: the corrections are nlerp(identity, c, w); the hand lies between the two.
  r.weight = 0.5;
  const Solved half = solve(sk, {r});
  EXPECT_FALSE(half.reached[0]);  // reached needs weight 1 (ozz)
  EXPECT_GT(glm::length(position(half, 2) - r.target), 1e-3);
  EXPECT_LT(glm::length(position(half, 2) - r.target), glm::length(glm::dvec3(world[2][3]) - r.target));
}

TEST(IkTwoBone, DefaultMidAxisKeepsTheCurrentBendAndAStraightChainIsAnError) {
  // Without mid_axis, the hinge is the current bend's: cross(end - mid, mid - start) = -z here,
  // so the elbow flexes the way it already does. The same request with that axis given agrees.
  IkRequest r = two_bone({0.2, 1.3, 0.0}, {1, -1, 0});
  const Solved implicit = solve(arm(), {r});
  r.has_mid_axis = true;
  r.mid_axis = {0, 0, -1};
  const Solved explicit_axis = solve(arm(), {r});
  for (size_t j = 0; j < 3; ++j) expect_near(position(implicit, j), position(explicit_axis, j), kTol, "same axis");

  Skeleton straight = arm();
  straight.rest[2].translation = {1.0f, 0.0f, 0.0f};
  r.has_mid_axis = false;
  try {
    solve(straight, {r});
    FAIL() << "a straight chain without mid_axis must be an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.item(), "ik request 0: mid_axis");
  }
  r.has_mid_axis = true;
  r.mid_axis = {0, 0, 1};
  const Solved given = solve(straight, {r});
  EXPECT_TRUE(given.reached[0]);
  expect_near(position(given, 2), r.target, kTol, "a straight chain with mid_axis reaches");
}

TEST(IkTwoBone, RootTransformAndRequestsInSequence) {
  // Targets are in the instance's world frame; the second request reads the first's result.
  const glm::dmat4 root = glm::translate(glm::dmat4(1.0), glm::dvec3(10, 0, -3)) *
                          glm::mat4_cast(glm::angleAxis(0.6, glm::normalize(glm::dvec3(1, 2, 3))));
  const glm::dvec3 first(10.5, 1.0, -2.5);
  IkRequest a = two_bone(first, {0, 1, 0});
  IkRequest b;
  b.type = IkType::Aim;
  b.joint = 2;
  b.forward = {0, 1, 0};  // the finger's direction in the hand's space
  b.up = {1, 0, 0};
  b.target = first + glm::dvec3(0, 3, 0);
  const Solved s = solve(arm(), {a, b}, root);
  EXPECT_TRUE(s.reached[0]);
  EXPECT_TRUE(s.reached[1]);
  expect_near(position(s, 2), first, 1e-11, "hand on the first target");
  const glm::dvec3 finger_dir = glm::normalize(position(s, 3) - position(s, 2));
  expect_near(finger_dir, {0, 1, 0}, 1e-11, "the finger points at the second target");
}

IkRequest aim(glm::dvec3 target) {
  IkRequest r;
  r.type = IkType::Aim;
  r.joint = 2;
  r.target = target;
  return r;
}

TEST(IkAim, ForwardMeetsTheTargetAndUpFollowsThePole) {
  // The hand (joint 2) sits at (1, 1, 0); its +x is aimed at the target.
  const glm::dvec3 hand(1.0, 1.0, 0.0);
  const glm::dvec3 target = hand + glm::dvec3(-1.0, 2.0, 2.0);
  IkRequest r = aim(target);
  r.pole = {0, 0, 1};
  const Solved s = solve(arm(), {r});
  EXPECT_TRUE(s.reached[0]);
  const glm::dmat3 m(s.world[2]);
  const glm::dvec3 to_target = glm::normalize(target - hand);
  expect_near(glm::normalize(m * glm::dvec3(1, 0, 0)), to_target, kTol, "forward at the target");
  // up lies in the plane of the target line and the pole, on the pole's side.
  const glm::dvec3 up = m * glm::dvec3(0, 1, 0);
  const glm::dvec3 pole_perp = glm::normalize(glm::dvec3(0, 0, 1) - to_target * to_target.z);
  expect_near(glm::normalize(up), pole_perp, kTol, "up towards the pole");
  // A twist turns up about the target line and leaves forward.
  r.twist = 0.9;
  const Solved twisted = solve(arm(), {r});
  const glm::dmat3 mt(twisted.world[2]);
  expect_near(glm::normalize(mt * glm::dvec3(1, 0, 0)), to_target, kTol, "twisted forward");
  expect_near(glm::normalize(mt * glm::dvec3(0, 1, 0)), rotate(pole_perp, to_target, 0.9), kTol, "twisted up");
}

TEST(IkAim, OffsetLineGoesThroughTheTarget) {
  // An eye 0.5 above the joint looking along +x: the line offset + s forward must meet the target.
  const glm::dvec3 target(4.0, 0.0, 2.0);
  IkRequest r = aim(target);
  r.offset = {0.3, 0.5, 0.0};
  r.twist = 0.4;
  const Solved s = solve(arm(), {r});
  EXPECT_TRUE(s.reached[0]);
  const glm::dvec3 eye = glm::dvec3(s.world[2] * glm::dvec4(r.offset, 1.0));
  const glm::dvec3 look = glm::normalize(glm::dmat3(s.world[2]) * r.forward);
  const glm::dvec3 to_target = target - eye;
  EXPECT_NEAR(glm::length(glm::cross(to_target, look)), 0.0, kTol);
  EXPECT_GT(glm::dot(to_target, look), 0.0);
  // The closed form of the offset line: the distance along it is sqrt(|t|^2 - across^2) - along.
  const double t_len = glm::length(target - glm::dvec3(1, 1, 0));
  EXPECT_NEAR(glm::dot(to_target, look), std::sqrt(t_len * t_len - 0.25) - 0.3, kTol);
}

TEST(IkAim, TargetBehindTheOffsetIsNotReached) {
  // The offset lies 2 from the forward axis, the target 1 from the joint: no line reaches it.
  IkRequest r = aim(glm::dvec3(1.0, 1.0, 0.0) + glm::dvec3(0.0, 0.0, 1.0));
  r.offset = {0.0, 2.0, 0.0};
  const Solved s = solve(arm(), {r});
  EXPECT_FALSE(s.reached[0]);
  EXPECT_EQ(s.pose.rotation[2], rest_pose(arm()).rotation[2]);
  // A target at the joint itself has no direction.
  const Solved at = solve(arm(), {aim({1.0, 1.0, 0.0})});
  EXPECT_FALSE(at.reached[0]);
}

// Rotation angle in [0, pi] of a unit quaternion (either sign).
double angle_of(const glm::dquat& q) { return 2.0 * std::acos(std::min(1.0, std::abs(q.w))); }

TEST(IkAim, WeightHalfTurnsHalfTheShortWay) {
  // nlerp(identity, c, 1/2) is exactly half of c's angle when c.w >= 0 (the fix-up).
  IkRequest r = aim(glm::dvec3(1.0, 1.0, 0.0) + glm::dvec3(-1.0, 0.1, 0.2));
  r.twist = 3.0;
  const Solved full = solve(arm(), {r});
  r.weight = 0.5;
  const Solved half = solve(arm(), {r});
  EXPECT_NEAR(angle_of(half.pose.rotation[2]), angle_of(full.pose.rotation[2]) / 2.0, 1e-12);
}

TEST(IkTwoBone, AHingeAgainstTheBendFlipsTheElbowAndWeightsTheShortWay) {
  // The arm bends about -z; a hinge of +z counts that bend as negative (-90 degrees), so the
  // elbow turns through the straight line to the +z side: a mid correction of 90 + 143 degrees,
  // whose raw quaternion has w < 0.
  const glm::dvec3 u(1.0, 0.0, 0.0);
  IkRequest r = two_bone(u * 1.9, {0, 0, 1});
  r.has_mid_axis = true;
  r.mid_axis = {0, 0, 1};
  const Solved s = solve(arm(), {r});
  EXPECT_TRUE(s.reached[0]);
  expect_near(position(s, 2), u * 1.9, kTol, "hand on the target");
  expect_near(position(s, 1), elbow(1.0, 1.0, 1.9, u, {0, 0, 1}), kTol, "elbow");
  const double interior = std::acos((2.0 - 1.9 * 1.9) / 2.0);
  EXPECT_NEAR(angle_of(s.pose.rotation[1]), 2.0 * kPi - (interior + kPi / 2.0), 1e-12);
  r.weight = 0.5;
  const Solved half = solve(arm(), {r});
  EXPECT_NEAR(angle_of(half.pose.rotation[1]), angle_of(s.pose.rotation[1]) / 2.0, 1e-12);
}

TEST(Ik, DegenerateInputsGiveNoNaN) {
  Skeleton flat = arm();
  flat.rest[0].scale = {0.0f, 1.0f, 1.0f};  // a singular start joint
  Skeleton zero_bone = arm();
  zero_bone.rest[2].translation = {0.0f, 0.0f, 0.0f};
  IkRequest r = two_bone({0.0, 0.0, 0.0}, {0, 1, 0});  // at the shoulder itself
  r.has_mid_axis = true;
  r.mid_axis = {0, 0, -1};
  for (const Skeleton* s : {&flat, &zero_bone}) {
    const Solved out = solve(*s, {r, aim({1.0, 1.0, 0.0})});
    EXPECT_FALSE(out.reached[0]);
  }
  const Solved at_start = solve(arm(), {r});
  EXPECT_FALSE(at_start.reached[0]);
  // Target along the pole (no reference plane), and exactly opposite the current end.
  solve(arm(), {two_bone({0.0, 1.5, 0.0}, {0, 1, 0})});
  solve(arm(), {two_bone(glm::normalize(glm::dvec3(-1, -1, 0)) * 1.0, {0, 0, 1})});
  IkRequest back = aim(glm::dvec3(1.0, 1.0, 0.0) - glm::dvec3(3.0, 0.0, 0.0));
  back.pole = {1, 0, 0};
  solve(arm(), {back});
}

TEST(IkRequests, ValidationNamesTheRequestAndField) {
  const Skeleton s = arm();
  const auto item_of = [&s](IkRequest r) -> std::string {
    try {
      std::vector<IkRequest> list{two_bone({1, 1, 0}, {0, 1, 0}), r};
      validate_ik_requests(list, s);
    } catch (const Error& e) {
      return e.item();
    }
    return "accepted";
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  IkRequest ok = two_bone({1, 1, 0}, {0, 1, 0});
  EXPECT_EQ(item_of(ok), "accepted");
  IkRequest r = ok;
  r.end = 9;
  EXPECT_EQ(item_of(r), "ik request 1: end");
  r = ok;
  r.mid = 4;  // a root beside the shoulder
  EXPECT_EQ(item_of(r), "ik request 1: mid");
  r = ok;
  r.mid = 2;
  r.end = 1;  // the elbow is above the hand
  EXPECT_EQ(item_of(r), "ik request 1: end");
  r = ok;
  r.has_mid_axis = true;
  r.mid_axis = {0, 0, 1.01};
  EXPECT_EQ(item_of(r), "ik request 1: mid_axis");
  r.mid_axis = {0, 0, 1.0009};
  EXPECT_EQ(item_of(r), "accepted");
  r.mid_axis = {0, 0, 0};
  EXPECT_EQ(item_of(r), "ik request 1: mid_axis");
  r = ok;
  r.pole = {0, 0, 0};
  EXPECT_EQ(item_of(r), "ik request 1: pole");
  r = ok;
  r.target = {nan, 0, 0};
  EXPECT_EQ(item_of(r), "ik request 1: target");
  // Beyond kIkMaxCoordinate (the GPU's float32 solver gave wrong corrections without an error).
  r = ok;
  r.target = {1e30, 1, 0};
  EXPECT_EQ(item_of(r), "ik request 1: target");
  r.target = {-1e9, 1e9, 0};
  EXPECT_EQ(item_of(r), "accepted");
  r = ok;
  r.pole = {1e300, 0, 0};
  EXPECT_EQ(item_of(r), "ik request 1: pole");
  r = ok;
  r.weight = 1.5;
  EXPECT_EQ(item_of(r), "ik request 1: weight");
  r.weight = -0.1;
  EXPECT_EQ(item_of(r), "ik request 1: weight");
  r.weight = nan;
  EXPECT_EQ(item_of(r), "ik request 1: weight");
  r = ok;
  r.twist = std::numeric_limits<double>::infinity();
  EXPECT_EQ(item_of(r), "ik request 1: twist");
  IkRequest a = aim({0, 0, 5});
  EXPECT_EQ(item_of(a), "accepted");
  a.forward = {2, 0, 0};
  EXPECT_EQ(item_of(a), "ik request 1: forward");
  a = aim({0, 0, 5});
  a.up = {0, 0, 0};
  EXPECT_EQ(item_of(a), "ik request 1: up");
  a = aim({0, 0, 5});
  a.up = {0, -2e9, 0};
  EXPECT_EQ(item_of(a), "ik request 1: up");
  a = aim({0, 0, 5});
  a.offset = {1e300, 1e300, 0};  // made reached = true from a NaN across2 before
  EXPECT_EQ(item_of(a), "ik request 1: offset");
  a = aim({0, 0, 5});
  a.joint = 5;
  EXPECT_EQ(item_of(a), "ik request 1: joint");
}

}  // namespace
}  // namespace vkskin::cpu
