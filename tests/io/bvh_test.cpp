// SPDX-License-Identifier: MIT
// BVH import: sample files (joint and frame counts) and hand-checked poses on tiny files.
#include "test_util.hpp"

#include "vkskin/cpu/reference.hpp"

#include <cmath>

using namespace vkskin;
using namespace vkskin::io;
using namespace vkskin::io::test;

namespace {

std::vector<glm::dmat4> world_at(const Asset& a, double t) {
  return cpu::compose(a.skeleton, cpu::sample_clip(a.skeleton, &a.clips.at(0), t, WrapMode::Clamp));
}
glm::dvec3 joint_pos(const Asset& a, const std::vector<glm::dmat4>& w, size_t file_joint) {
  return glm::dvec3(w[size_t(a.joint_of_node[file_joint])][3]);
}
glm::dvec3 apply(const glm::dmat4& m, glm::dvec3 p) { return glm::dvec3(m * glm::dvec4(p, 1.0)); }

void expect_near(glm::dvec3 got, glm::dvec3 want, double tol, const std::string& what) {
  EXPECT_NEAR(got.x, want.x, tol) << what;
  EXPECT_NEAR(got.y, want.y, tol) << what;
  EXPECT_NEAR(got.z, want.z, tol) << what;
}

Asset load_text(const std::string& text, const std::string& name = "mem.bvh") {
  return load_bvh_memory(text.data(), text.size(), name);
}

}  // namespace

TEST(Bvh, SampleFiles) {
  struct Case {
    const char* file;
    size_t joints;
    size_t frames;
    double frame_time;
    const char* first;
  };
  for (const Case& c : {Case{"01_01.bvh", 31, 2752, 0.0083333, "Hips"}, Case{"Boxing_Toes.bvh", 21, 3069, 0.01, nullptr},
                        Case{"test_mocapbank.bvh", 19, 455, 0.033333, "Hips"},
                        Case{"test_freebvh.bvh", 55, 69, 0.033333, "mixamorig:Hips"}}) {
    SCOPED_TRACE(c.file);
    const Asset a = load_model(model_path(c.file));
    EXPECT_EQ(a.format, SourceFormat::Bvh);
    EXPECT_EQ(a.node_count(), c.joints);
    EXPECT_TRUE(a.meshes.empty());
    ASSERT_EQ(a.clips.size(), 1u);
    // Joints come out in file order (the file is already parent-first).
    for (size_t j = 0; j < a.node_count(); ++j) EXPECT_EQ(a.joint_of_node[j], int32_t(j));
    const auto& root = a.clips[0].joints[0];
    ASSERT_EQ(root.rotation.key_count(), c.frames);
    ASSERT_EQ(root.translation.key_count(), c.frames);  // the roots have 6 channels
    EXPECT_NEAR(root.rotation.times[1], c.frame_time, 1e-6);
    EXPECT_NEAR(a.clips[0].duration, double(c.frames - 1) * c.frame_time, 1e-3);
    if (c.first) {
      EXPECT_EQ(a.skeleton.names[0], c.first);
    }
    // Non-root joints have rotation channels only.
    EXPECT_TRUE(a.clips[0].joints[1].translation.empty());
    EXPECT_EQ(a.clips[0].joints[1].rotation.key_count(), c.frames);
  }
}

// two_joint.bvh: Base at OFFSET (1, 2, 3) with 6 channels (X/Y/Z position, then Z X Y rotation),
// Arm at OFFSET (0, 10, 0) with X Y Z rotation, End Site at (0, 5, 0). Positions worked out by hand.
TEST(Bvh, TwoJointHandCheckedPoses) {
  const Asset a = load_model(corpus_path("two_joint.bvh"));
  ASSERT_EQ(a.node_count(), 2u);  // End Site excluded
  EXPECT_EQ(a.skeleton.names[0], "Base");
  EXPECT_EQ(a.skeleton.names[1], "Arm");
  EXPECT_EQ(a.skeleton.parents[1], 0);
  EXPECT_EQ(a.clips[0].joints[1].rotation.key_count(), 3u);
  EXPECT_FLOAT_EQ(a.clips[0].joints[1].rotation.times[2], 1.0f);
  // Frame 0: nothing moves.
  auto w = world_at(a, 0.0);
  expect_near(joint_pos(a, w, 0), {1, 2, 3}, 1e-9, "f0 base");
  expect_near(joint_pos(a, w, 1), {1, 12, 3}, 1e-9, "f0 arm");
  // Frame 1 (t = 0.5): base moved +5 in x and turned 90 degrees about z: the arm points to -x.
  w = world_at(a, 0.5);
  expect_near(joint_pos(a, w, 0), {6, 2, 3}, 1e-5, "f1 base");
  expect_near(joint_pos(a, w, 1), {-4, 2, 3}, 1e-5, "f1 arm");
  // Frame 2 (t = 1): arm rotation X=90, Z=90 in file order, R = Rx(90) * Rz(90):
  // end site (0, 5, 0) -> Rz: (-5, 0, 0) -> Rx: (-5, 0, 0); world (1 - 5, 12, 3).
  // (The other order, Rz * Rx, would give (1, 12, 8).)
  w = world_at(a, 1.0);
  expect_near(joint_pos(a, w, 1), {1, 12, 3}, 1e-5, "f2 arm");
  expect_near(apply(w[size_t(a.joint_of_node[1])], {0, 5, 0}), {-4, 12, 3}, 1e-5, "f2 end site");
  // Between frames 0 and 1 (t = 0.25): translation lerps (x = 3.5), rotation slerps (45 degrees).
  w = world_at(a, 0.25);
  const double s = std::sqrt(0.5) * 10.0;
  expect_near(joint_pos(a, w, 0), {3.5, 2, 3}, 1e-5, "t0.25 base");
  expect_near(joint_pos(a, w, 1), {3.5 - s, 2 + s, 3}, 1e-5, "t0.25 arm");
  // Past the end clamps to the last frame.
  w = world_at(a, 7.0);
  expect_near(apply(w[size_t(a.joint_of_node[1])], {0, 5, 0}), {-4, 12, 3}, 1e-5, "clamped");
}

TEST(Bvh, EveryRotationOrderFollowsFileOrder) {
  // One joint, rotations of 30, 40, 50 degrees in the given channel order; the world rotation must
  // be R(c1) * R(c2) * R(c3) built here from axis rotations.
  const char* orders[] = {"Xrotation Yrotation Zrotation", "Xrotation Zrotation Yrotation",
                          "Yrotation Xrotation Zrotation", "Yrotation Zrotation Xrotation",
                          "Zrotation Xrotation Yrotation", "Zrotation Yrotation Xrotation"};
  for (const char* order : orders) {
    SCOPED_TRACE(order);
    const std::string text = std::string("HIERARCHY\nROOT J\n{\n OFFSET 0 0 0\n CHANNELS 3 ") + order +
                             "\n End Site\n {\n  OFFSET 0 0 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n30 40 50\n";
    const Asset a = load_text(text);
    glm::dmat4 expected(1.0);
    const double angles[] = {30, 40, 50};
    std::string o(order);
    for (int k = 0; k < 3; ++k) {
      const char axis = o[size_t(k) * 10];
      const glm::dvec3 ax(axis == 'X', axis == 'Y', axis == 'Z');
      expected = expected * glm::rotate(glm::dmat4(1.0), glm::radians(angles[k]), ax);
    }
    const auto w = world_at(a, 0.0);
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) EXPECT_NEAR(w[0][c][r], expected[c][r], 1e-6);
  }
}

TEST(Bvh, PositionChannelsOnNonRootAndFewerChannels) {
  // A child with 6 channels in an unusual order, a root with 3 position-only channels.
  const std::string text =
      "HIERARCHY\nROOT A\n{\n\tOFFSET\t0 0 0\n\tCHANNELS 3 Zposition Xposition Yposition\n"
      "\tJOINT B\n\t{\n\t\tOFFSET 1 0 0\n\t\tCHANNELS 6 Yrotation Xposition Yposition Zposition Xrotation Zrotation\n"
      "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 1 0\n\t\t}\n\t}\n}\nMOTION\nFrames: 2\nFrame Time: 1\n"
      "0 0 0  0 0 0 0  0 0\n"
      "7 1 2  90 1 1 1  0 0\n";
  const Asset a = load_text(text);
  ASSERT_EQ(a.node_count(), 2u);
  EXPECT_TRUE(a.clips[0].joints[0].rotation.empty());
  auto w = world_at(a, 1.0);
  // Root: T(Xpos=1, Ypos=2, Zpos=7).
  expect_near(joint_pos(a, w, 0), {1, 2, 7}, 1e-6, "root");
  // B: T(OFFSET + (1, 1, 1)) = (2, 1, 1) from the root, rotated by Ry(90); end site (0, 1, 0)
  // is on the y axis, so it stays (0, 1, 0) under Ry.
  expect_near(joint_pos(a, w, 1), {3, 3, 8}, 1e-6, "B");
  expect_near(apply(w[1], {1, 0, 0}), {3, 3, 7}, 1e-5, "B x axis -> -z");
}

TEST(Bvh, MultipleRootsAndNamesWithSpaces) {
  const std::string text =
      "HIERARCHY\nROOT left foot\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\nROOT Other\n{\nOFFSET 1 1 1\nCHANNELS 3 Xrotation "
      "Yrotation Zrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.04\n10 20 30\n";
  const Asset a = load_text(text);
  ASSERT_EQ(a.node_count(), 2u);
  EXPECT_EQ(a.skeleton.names[0], "left foot");
  EXPECT_EQ(a.skeleton.parents[1], -1);
}

TEST(Bvh, TrailingFrameDataWarns) {
  const Asset a = load_model(model_path("Boxing_Toes.bvh"));
  ASSERT_EQ(a.warnings.size(), 1u);  // the file has one frame more than it declares
  EXPECT_NE(a.warnings[0].find("Boxing_Toes.bvh: line"), std::string::npos);
}
