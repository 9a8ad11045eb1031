// SPDX-License-Identifier: MIT
#include "vkskin/model/clip.hpp"
#include "vkskin/model/error.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace vkskin {
namespace {

Skeleton two_joints() {
  Skeleton s;
  s.names = {"root", "arm"};
  s.parents = {-1, 0};
  s.rest.resize(2);
  return s;
}

Clip simple_clip() {
  Clip c;
  c.name = "walk";
  c.joints.resize(2);
  c.joints[1].rotation.times = {0.0f, 0.5f, 1.5f};
  c.joints[1].rotation.values = {glm::quat(1, 0, 0, 0), glm::quat(0, 1, 0, 0), glm::quat(1, 0, 0, 0)};
  c.joints[0].translation.times = {0.25f, 1.0f};
  c.joints[0].translation.values = {glm::vec3(0), glm::vec3(1)};
  return c;
}

std::string error_of(Clip c) {
  try {
    validate_clip(c, two_joints());
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Clip, ValidClipGetsDurationAndCounts) {
  Clip c = simple_clip();
  validate_clip(c, two_joints());
  EXPECT_FLOAT_EQ(c.duration, 1.5f);
  EXPECT_EQ(c.track_count(), 2u);
  EXPECT_EQ(c.key_count(), 5u);
}

TEST(Clip, NormalizesRotationKeysButNotTangents) {
  Clip c = simple_clip();
  c.joints[1].rotation.values[1] = glm::quat(0.0f, 0.0f, 0.0f, 0.5f);
  validate_clip(c, two_joints());
  EXPECT_FLOAT_EQ(c.joints[1].rotation.values[1].z, 1.0f);

  Clip cubic = simple_clip();
  cubic.joints[1].rotation.interpolation = Interpolation::CubicSpline;
  cubic.joints[1].rotation.values.clear();
  for (int k = 0; k < 3; ++k) {
    cubic.joints[1].rotation.values.push_back(glm::quat(0.0f, 3.0f, 0.0f, 0.0f));  // in-tangent
    cubic.joints[1].rotation.values.push_back(glm::quat(2.0f, 0.0f, 0.0f, 0.0f));  // value
    cubic.joints[1].rotation.values.push_back(glm::quat(0.0f, 0.0f, 4.0f, 0.0f));  // out-tangent
  }
  validate_clip(cubic, two_joints());
  EXPECT_FLOAT_EQ(cubic.joints[1].rotation.values[1].w, 1.0f);
  EXPECT_FLOAT_EQ(cubic.joints[1].rotation.values[0].x, 3.0f);
  EXPECT_FLOAT_EQ(cubic.joints[1].rotation.values[2].y, 4.0f);
}

TEST(Clip, RejectsNonIncreasingTimes) {
  Clip c = simple_clip();
  c.joints[1].rotation.times[2] = 0.5f;
  const std::string e = error_of(c);
  EXPECT_NE(e.find("clip 'walk': joint 1 'arm': rotation track: key 2"), std::string::npos) << e;
  EXPECT_NE(e.find("not after the previous"), std::string::npos) << e;
}

// Names in messages are cut at 200 characters (issue 20, class 9): a 1 MB clip and joint name
// still leave the problem inside SPEC 8's 1000-character line.
TEST(Clip, LongNamesAreCutSoTheProblemShows) {
  Clip c = simple_clip();
  c.name = std::string(1 << 20, 'c');
  c.joints[1].rotation.times[2] = 0.5f;
  Skeleton s = two_joints();
  s.names[1] = std::string(1 << 20, 'j');
  std::string e;
  try {
    validate_clip(c, s);
  } catch (const Error& error) {
    e = error.what();
  }
  EXPECT_LE(e.size(), 600u);
  EXPECT_NE(e.find("not after the previous"), std::string::npos) << e.substr(0, 1000);
  EXPECT_NE(e.find(std::string(200, 'j') + "..."), std::string::npos);
}

TEST(Clip, RejectsNonFiniteTimesAndValues) {
  Clip c = simple_clip();
  c.joints[0].translation.times[0] = std::nanf("");
  EXPECT_NE(error_of(c).find("time is not finite"), std::string::npos);
  c = simple_clip();
  c.joints[0].translation.values[1].y = INFINITY;
  EXPECT_NE(error_of(c).find("translation track: key 1: value is not finite"), std::string::npos);
}

TEST(Clip, RejectsZeroQuaternion) {
  Clip c = simple_clip();
  c.joints[1].rotation.values[0] = glm::quat(0, 0, 0, 0);
  EXPECT_NE(error_of(c).find("key 0: rotation is a zero quaternion"), std::string::npos);
}

TEST(Clip, RejectsMismatchedCounts) {
  Clip c = simple_clip();
  c.joints[0].translation.values.pop_back();
  EXPECT_NE(error_of(c).find("1 values for 2 keys"), std::string::npos);
  c = simple_clip();
  c.joints[1].rotation.interpolation = Interpolation::CubicSpline;  // needs 9 values
  EXPECT_NE(error_of(c).find("CUBICSPLINE needs 3 per key"), std::string::npos);
  c = simple_clip();
  c.joints.pop_back();
  EXPECT_NE(error_of(c).find("tracks for 1 joints, skeleton has 2"), std::string::npos);
  c = simple_clip();
  c.joints[0].scale.values = {glm::vec3(1)};
  EXPECT_NE(error_of(c).find("values but no key times"), std::string::npos);
}

TEST(Clip, RemapMovesTracksWithTheirJoints) {
  Clip c = simple_clip();
  remap_clip(c, {1, 0});
  EXPECT_EQ(c.joints[0].rotation.key_count(), 3u);
  EXPECT_EQ(c.joints[1].translation.key_count(), 2u);
  EXPECT_THROW(remap_clip(c, {0}), Error);
}

}  // namespace
}  // namespace vkskin
