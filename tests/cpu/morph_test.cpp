// SPDX-License-Identifier: MIT
// SPEC 14 on the CPU reference: morph then skin, weight sampling and layering, against values
// worked out by hand.
#include "vkskin/cpu/morph.hpp"
#include "vkskin/cpu/reference.hpp"
#include "vkskin/model/error.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <cmath>

namespace vkskin::cpu {
namespace {

// 6 vertices on the x axis, normals +z, one joint (skeleton of one joint with identity rest).
SkinnedMesh line_mesh() {
  SkinnedMesh m;
  m.name = "line";
  for (int i = 0; i < 6; ++i) {
    m.positions.emplace_back(float(i), 0.0f, 0.0f);
    m.normals.emplace_back(0.0f, 0.0f, 1.0f);
  }
  m.influences_per_vertex = 1;
  m.joint_indices.assign(6, 0);
  m.weights.assign(6, 1.0f);
  m.skin_joints = {0};
  m.inverse_bind = {glm::mat4(1.0f)};
  return m;
}

MorphTarget target(std::vector<uint32_t> vertices, std::vector<glm::vec3> positions, std::vector<glm::vec3> normals = {}) {
  return {std::move(vertices), std::move(positions), std::move(normals), {}};
}

void expect_vec(const glm::dvec3& got, const glm::dvec3& want, double tol = 1e-12) {
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], tol) << "component " << c;
}

TEST(Morph, OneTargetAtHalfWeight) {
  SkinnedMesh m = line_mesh();
  m.morph_targets = {target({2}, {{0, 4, 0}}, {{2, 0, 0}})};
  m.morph_weights = {0.0f};
  validate_mesh(m, 1);
  const double w[] = {0.5};
  const MorphedVertices v = morph_vertices(m, w);
  expect_vec(v.positions[2], {2, 2, 0});
  expect_vec(v.positions[1], {1, 0, 0});
  // normalize((0, 0, 1) + 0.5 (2, 0, 0)) = (1, 0, 1) / sqrt 2.
  expect_vec(v.normals[2], glm::dvec3(1, 0, 1) / std::sqrt(2.0));
  expect_vec(v.normals[3], {0, 0, 1});
}

TEST(Morph, TwoTargetsSum) {
  SkinnedMesh m = line_mesh();
  m.morph_targets = {target({1, 4}, {{0, 1, 0}, {0, 0, 2}}), target({4}, {{3, 0, 0}})};
  m.morph_weights = {0.0f, 0.0f};
  validate_mesh(m, 1);
  const double w[] = {0.5, -0.25};
  const MorphedVertices v = morph_vertices(m, w);
  expect_vec(v.positions[1], {1, 0.5, 0});
  expect_vec(v.positions[4], {4 - 0.75, 0, 1});  // 0.5 (0, 0, 2) - 0.25 (3, 0, 0)
}

// A sparse target touching 3 of 6 vertices, then skinning: the morph comes first (a joint
// rotating 90 degrees about z turns the delta with the vertex).
TEST(Morph, SparseTargetThenSkin) {
  SkinnedMesh m = line_mesh();
  m.morph_targets = {target({0, 3, 5}, {{0, 1, 0}, {1, 0, 0}, {0, 0, -1}})};
  m.morph_weights = {1.0f};
  validate_mesh(m, 1);
  const glm::dmat4 joint = glm::translate(glm::dmat4(1.0), glm::dvec3(0, 0, 5)) *
                           glm::rotate(glm::dmat4(1.0), glm::radians(90.0), glm::dvec3(0, 0, 1));
  const double w[] = {1.0};
  const SkinnedVertices v = skin_morphed(m, {joint}, w, false);
  // R90z (x, y, z) = (-y, x, z), then + (0, 0, 5).
  expect_vec(v.positions[0], {-1, 0, 5});
  expect_vec(v.positions[1], {0, 1, 5});
  expect_vec(v.positions[3], {0, 4, 5});
  expect_vec(v.positions[5], {0, 5, 4});
  // Dual quaternion skinning of a rigid joint agrees.
  const SkinnedVertices d = skin_morphed(m, {joint}, w, true);
  for (int i = 0; i < 6; ++i) expect_vec(d.positions[size_t(i)], v.positions[size_t(i)], 1e-12);
  // All weights 0: the mesh skinned as it is.
  const double zero[] = {0.0};
  expect_vec(skin_morphed(m, {joint}, zero, false).positions[3], {0, 3, 5});
}

TEST(Morph, WeightsOfAStepAndLinearChannel) {
  SkinnedMesh m = line_mesh();
  m.morph_targets = {target({0}, {{1, 0, 0}}), target({1}, {{1, 0, 0}})};
  m.morph_weights = {0.3f, 0.6f};
  m.morph_joint = 0;
  Clip clip;
  clip.joints.resize(1);
  JointTracks& jt = clip.joints[0];
  jt.weight_count = 2;
  jt.weights.times = {1.0f, 3.0f};
  jt.weights.values = {0.0f, 1.0f, 1.0f, 0.0f};  // key-major: (0, 1), then (1, 0)
  jt.weights.interpolation = Interpolation::Linear;
  std::vector<double> w = sample_morph_weights(m, &clip, 1.5);
  EXPECT_NEAR(w[0], 0.25, 1e-7);
  EXPECT_NEAR(w[1], 0.75, 1e-7);
  w = sample_morph_weights(m, &clip, 0.0);  // clamped to the first key
  EXPECT_EQ(w, (std::vector<double>{0.0, 1.0}));
  jt.weights.interpolation = Interpolation::Step;
  EXPECT_EQ(sample_morph_weights(m, &clip, 2.9), (std::vector<double>{0.0, 1.0}));
  // No clip: the defaults.
  EXPECT_NEAR(sample_morph_weights(m, nullptr, 2.0)[1], 0.6, 1e-7);
  // A track of the wrong width is an error, never a short read.
  jt.weight_count = 1;
  EXPECT_THROW((void)sample_morph_weights(m, &clip, 2.0), Error);
}

// SPEC 14 with SPEC 9: normal layers sum with the defaults as the rest term; additive layers add
// weight * (sample - reference).
TEST(Morph, LayeredWeightsBlendLikeTranslations) {
  Skeleton sk;
  sk.names = {"root"};
  sk.parents = {-1};
  sk.rest.resize(1);
  SkinnedMesh m = line_mesh();
  m.morph_targets = {target({0}, {{1, 0, 0}})};
  m.morph_weights = {0.2f};
  m.morph_joint = 0;
  std::vector<Clip> clips(2);
  for (size_t c = 0; c < 2; ++c) {
    clips[c].name = "c" + std::to_string(c);
    clips[c].joints.resize(1);
    JointTracks& jt = clips[c].joints[0];
    jt.weight_count = 1;
    jt.weights.times = {0.0f, 1.0f};
    jt.weights.values = c == 0 ? std::vector<float>{1.0f, 1.0f} : std::vector<float>{0.0f, 0.8f};
    jt.weights.interpolation = Interpolation::Linear;
    validate_clip(clips[c], sk);
  }
  LayerStack stack;
  Layer a;
  a.clip = ClipId(0);
  a.weight = 0.5;
  stack.layers = {a};
  // 0.5 * 1 + (1 - 0.5) * 0.2.
  EXPECT_NEAR(sample_layer_morph_weights(m, sk, clips, {}, stack)[0], 0.6, 1e-7);
  Layer b;
  b.clip = ClipId(1);
  b.time = 0.5;  // 0.4
  b.weight = 1.0;
  stack.layers = {a, b};
  // W = 1.5 >= 1: (0.5 * 1 + 1 * 0.4) / 1.5.
  EXPECT_NEAR(sample_layer_morph_weights(m, sk, clips, {}, stack)[0], 0.9 / 1.5, 1e-7);
  Layer add;
  add.clip = ClipId(1);
  add.time = 1.0;  // 0.8; reference: its first key, 0
  add.weight = 0.5;
  add.mode = LayerMode::Additive;
  stack.layers = {a, add};
  EXPECT_NEAR(sample_layer_morph_weights(m, sk, clips, {}, stack)[0], 0.6 + 0.5 * 0.8, 1e-7);
}

TEST(Morph, BadTargetsAreRefused) {
  SkinnedMesh m = line_mesh();
  m.morph_targets = {target({3, 2}, {{1, 0, 0}, {1, 0, 0}})};  // not ascending
  m.morph_weights = {0.0f};
  EXPECT_THROW(validate_mesh(m, 1), Error);
  m.morph_targets = {target({6}, {{1, 0, 0}})};  // out of range
  EXPECT_THROW(validate_mesh(m, 1), Error);
  m.morph_targets = {target({1}, {{1, 0, 0}})};
  m.morph_weights = {};  // one default weight per target
  EXPECT_THROW(validate_mesh(m, 1), Error);
}

}  // namespace
}  // namespace vkskin::cpu
