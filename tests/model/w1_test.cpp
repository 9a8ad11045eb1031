// SPDX-License-Identifier: MIT
#include "vkskin/model/w1.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace vkskin {
namespace {

// Parent table written out from SPEC section 5, independently of the generator.
std::vector<int32_t> spec_parents() {
  std::vector<int32_t> p(64, -2);
  p[0] = -1;
  for (int j = 1; j <= 4; ++j) p[j] = j - 1;
  p[5] = 4; p[6] = 5; p[7] = 6; p[8] = 6; p[9] = 6;
  for (int side = 0; side < 2; ++side) {
    const int clavicle = side == 0 ? 10 : 29;
    p[clavicle] = 4;
    p[clavicle + 1] = clavicle;
    p[clavicle + 2] = clavicle + 1;
    p[clavicle + 3] = clavicle + 2;
    for (int f = 0; f < 5; ++f) {
      const int first = clavicle + 4 + 3 * f;
      p[first] = clavicle + 3;
      p[first + 1] = first;
      p[first + 2] = first + 1;
    }
  }
  p[48] = 0; p[49] = 48; p[50] = 49; p[51] = 50;
  p[52] = 0; p[53] = 52; p[54] = 53; p[55] = 54;
  p[56] = 11; p[57] = 12; p[58] = 30; p[59] = 31; p[60] = 48; p[61] = 49; p[62] = 52; p[63] = 53;
  return p;
}

TEST(W1, SkeletonMatchesSpec) {
  const Character c = make_w1_character();
  EXPECT_EQ(c.skeleton.parents, spec_parents());
  EXPECT_EQ(c.skeleton.names[0], "hips");
  EXPECT_EQ(c.skeleton.names[13], "hand_l");
  EXPECT_EQ(c.skeleton.names[32], "hand_r");
  EXPECT_EQ(c.skeleton.names[63], "calf_twist_r");
  Skeleton copy = c.skeleton;
  const std::vector<int32_t> remap = validate_skeleton(copy);
  for (size_t j = 0; j < remap.size(); ++j) EXPECT_EQ(remap[j], int32_t(j));  // already parent-first
}

TEST(W1, ClipHas61UniformUnitKeysPerTrack) {
  Character c = make_w1_character();
  EXPECT_FLOAT_EQ(c.clip.duration, 2.0f);
  EXPECT_EQ(c.clip.track_count(), 64u * 3u);
  for (const JointTracks& tracks : c.clip.joints) {
    ASSERT_EQ(tracks.rotation.key_count(), 61u);
    ASSERT_EQ(tracks.translation.key_count(), 61u);
    ASSERT_EQ(tracks.scale.key_count(), 61u);
    EXPECT_EQ(tracks.rotation.interpolation, Interpolation::Linear);
    for (size_t k = 0; k < 61; ++k) {
      EXPECT_NEAR(tracks.rotation.times[k], k / 30.0, 1e-6);
      EXPECT_NEAR(glm::length(tracks.rotation.values[k]), 1.0, 1e-6);
      // angle = 0.5 sin(...) so at most 0.5 rad; scale = 1 +- 0.05
      EXPECT_LE(2.0 * std::acos(std::min(1.0f, std::abs(tracks.rotation.values[k].w))), 0.5 + 1e-5);
      EXPECT_NEAR(tracks.scale.values[k].x, 1.0, 0.05 + 1e-6);
    }
  }
  EXPECT_NO_THROW(validate_clip(c.clip, c.skeleton));
}

TEST(W1, MeshHas5000VerticesWithFourDistinctInfluences) {
  Character c = make_w1_character();
  ASSERT_EQ(c.mesh.vertex_count(), 5000u);
  ASSERT_EQ(c.mesh.influences_per_vertex, 4u);
  ASSERT_EQ(c.mesh.normals.size(), 5000u);
  for (size_t v = 0; v < 5000; ++v) {
    std::set<uint32_t> joints;
    double sum = 0;
    for (size_t i = 4 * v; i < 4 * v + 4; ++i) {
      joints.insert(c.mesh.joint_indices[i]);
      EXPECT_GT(c.mesh.weights[i], 0.0f);
      sum += c.mesh.weights[i];
    }
    EXPECT_EQ(joints.size(), 4u);
    EXPECT_NEAR(sum, 1.0, 1e-6);
    EXPECT_NEAR(glm::length(c.mesh.normals[v]), 1.0, 1e-6);
  }
  EXPECT_EQ(validate_mesh(c.mesh, 64).renormalized_vertices, 0u);
}

TEST(W1, IsDeterministic) {
  const Character a = make_w1_character();
  const Character b = make_w1_character();
  EXPECT_EQ(a.mesh.positions, b.mesh.positions);
  EXPECT_EQ(a.mesh.weights, b.mesh.weights);
  EXPECT_EQ(a.clip.joints[17].rotation.values, b.clip.joints[17].rotation.values);
}

TEST(W1, CrowdRules) {
  EXPECT_DOUBLE_EQ(w1_instance_time(0, 0, 2.0), 0.0);
  EXPECT_NEAR(w1_instance_time(10, 30, 2.0), std::fmod(3.7 + 0.5, 2.0), 1e-12);
  const glm::mat4 w = w1_instance_world(33, 1024);  // row 1, column 1 of the 32 x 32 grid
  EXPECT_FLOAT_EQ(w[3].x, 2.0f);
  EXPECT_FLOAT_EQ(w[3].z, 2.0f);
  EXPECT_FLOAT_EQ(w1_instance_world(1023, 1024)[3].x, 62.0f);
}

}  // namespace
}  // namespace vkskin
