// SPDX-License-Identifier: MIT
// The conventional baseline skinning kernel (bench's yardstick) against the CPU reference within
// SPEC section 6, including W1's 164 MB output split over storage bindings.
#include "test_util.hpp"

#include "vkskin/cpu/reference.hpp"
#include "vkskin/gpu/baseline_skinner.hpp"

#include <cmath>

namespace vkskin::test {
namespace {

class Baseline : public GpuTest {};

// Skinning matrices of `instances` instances of the skeleton, instance-major, from the CPU
// reference, with the time and root of W1's crowd rule; also the double-precision originals.
std::vector<std::vector<glm::dmat4>> reference_palettes(const Skeleton& s, const Clip* clip, const SkinnedMesh& mesh,
                                                        uint32_t instances) {
  std::vector<std::vector<glm::dmat4>> out;
  for (uint32_t i = 0; i < instances; ++i) {
    const double t = clip ? w1_instance_time(i, 3, clip->duration) : 0.0;
    const cpu::LocalPose pose = cpu::sample_clip(s, clip, t, WrapMode::Clamp);
    const auto world = cpu::compose(s, pose, glm::dmat4(w1_instance_world(i, instances)));
    out.push_back(cpu::skinning_matrices(mesh, world));
  }
  return out;
}

std::vector<glm::mat4> flatten(const std::vector<std::vector<glm::dmat4>>& palettes) {
  std::vector<glm::mat4> flat;
  for (const auto& p : palettes)
    for (const glm::dmat4& m : p) flat.push_back(glm::mat4(m));
  return flat;
}

void expect_matches_reference(const gpu::BaselineSkinner& skinner, const SkinnedMesh& mesh,
                              const std::vector<std::vector<glm::dmat4>>& palettes, uint32_t instance) {
  SCOPED_TRACE("instance " + std::to_string(instance));
  const gpu::BaselineVertices got = skinner.readback(instance);
  const cpu::SkinnedVertices want = cpu::skin_linear_blend(mesh, palettes[instance]);
  ASSERT_EQ(got.positions.size(), want.positions.size());
  ASSERT_EQ(got.normals.size(), want.normals.size());
  const double position_tolerance = 2e-5 * bbox_diagonal(mesh);
  double position_error = 0.0, normal_error = 0.0;
  for (size_t v = 0; v < want.positions.size(); ++v) {
    for (int c = 0; c < 3; ++c) {
      position_error = std::max(position_error, std::abs(double(got.positions[v][c]) - want.positions[v][c]));
      if (!want.normals.empty()) {
        normal_error = std::max(normal_error, std::abs(double(got.normals[v][c]) - want.normals[v][c]));
      }
    }
  }
  EXPECT_LE(position_error, position_tolerance);
  EXPECT_LE(normal_error, 1e-4);
}

TEST_F(Baseline, W1CrowdMatchesTheCpuReferenceAcrossBindings) {
  const Character w1 = make_w1_character();
  const uint32_t instances = 1024;
  const auto palettes = reference_palettes(w1.skeleton, &w1.clip, w1.mesh, instances);
  // Bindings held to lavapipe's 128 MiB, so that the output is split on every device.
  gpu::BaselineSkinner skinner(*ctx, w1.mesh, kBinding128MiB);
  skinner.set_palettes(flatten(palettes), instances);
  EXPECT_GT(skinner.run(), 0.0);
  // 1024 x 5000 x 32 B = 164 MB: more than one 128 MiB binding.
  EXPECT_GE(skinner.bindings(), 2u);
  for (uint32_t i : {0u, 1u, 511u, 838u, 839u, 1023u}) expect_matches_reference(skinner, w1.mesh, palettes, i);
}

// W1's first vertices with 6 influences (two groups of 4, the second half padding) and no normals.
SkinnedMesh six_influence_mesh(const SkinnedMesh& w1, size_t vertices) {
  SkinnedMesh m;
  m.name = "six influences";
  m.skin_joints = w1.skin_joints;
  m.inverse_bind = w1.inverse_bind;
  m.influences_per_vertex = 6;
  const uint32_t skin = uint32_t(w1.skin_joints.size());
  for (size_t v = 0; v < vertices; ++v) {
    m.positions.push_back(w1.positions[v]);
    for (uint32_t s = 0; s < 4; ++s) {
      m.joint_indices.push_back(w1.joint_indices[v * 4 + s]);
      m.weights.push_back(0.8f * w1.weights[v * 4 + s]);
    }
    m.joint_indices.push_back(uint32_t(v * 7 % skin));
    m.weights.push_back(0.15f);
    m.joint_indices.push_back(uint32_t(v * 13 % skin));
    m.weights.push_back(0.05f);
  }
  return m;
}

TEST_F(Baseline, SeveralInfluenceGroupsWithoutNormalsAndABatchChange) {
  const Character w1 = make_w1_character();
  const SkinnedMesh mesh = six_influence_mesh(w1.mesh, 300);
  gpu::BaselineSkinner skinner(*ctx, mesh);
  for (uint32_t instances : {5u, 3u}) {
    const auto palettes = reference_palettes(w1.skeleton, &w1.clip, mesh, instances);
    skinner.set_palettes(flatten(palettes), instances);
    skinner.run();
    for (uint32_t i = 0; i < instances; ++i) expect_matches_reference(skinner, mesh, palettes, i);
  }
  EXPECT_THROW(skinner.readback(3), Error);
}

TEST_F(Baseline, RejectsBadInput) {
  Character w1 = make_w1_character();
  gpu::BaselineSkinner skinner(*ctx, w1.mesh);
  EXPECT_THROW(skinner.run(), Error);  // nothing to skin yet
  EXPECT_THROW(skinner.set_palettes(std::vector<glm::mat4>(10), 1), Error);
  w1.mesh.joint_indices[17] = uint32_t(w1.mesh.skin_joints.size());
  EXPECT_THROW(gpu::BaselineSkinner(*ctx, w1.mesh), Error);
}

}  // namespace
}  // namespace vkskin::test
