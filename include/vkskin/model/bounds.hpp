// SPDX-License-Identifier: MIT
// Per-mesh data for conservative animated bounds (docs/gpu.md, "Culling and LOD"): per skin joint a
// sphere around the vertices it moves, in that joint's own space, so that a posed instance's
// bounds follow from its joint world matrices alone (cpu/bounds.hpp, shaders/cull.comp).
#pragma once

#include "vkskin/model/mesh.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <utility>
#include <vector>

namespace vkskin {

/// Skin joint k's sphere holds inverse_bind[k] * p for every bind-pose vertex p that k influences
/// with weight > 0. Since J_k = world(joint) * inverse_bind[k], world(joint) maps it onto a
/// region holding every J_k p. radius < 0: the joint influences no vertex (it bounds nothing).
struct JointSphere {
  glm::vec3 centre{0.0f};
  float radius = -1.0f;
  int32_t joint = 0;  ///< skeleton joint (mesh.skin_joints[k])
};

struct MeshBounds {
  std::vector<JointSphere> joints;  ///< one per skin joint
  /// max over vertices of |sum_i w_i - 1| (weights within 1e-3 of 1 are used as stored, SPEC 3),
  /// rounded up: LBS is a convex combination scaled by sum w.
  float weight_slack = 0.0f;
  /// max over vertices of |p| in bind space (mesh origin), rounded up: the DQS bound's stretch term.
  float bind_radius = 0.0f;
  /// Distinct (pivot, other) skin-joint pairs with pivot = a vertex's first influence with weight
  /// > 0 (the dual quaternion blend's hemisphere pivot) and other = another influence of it with
  /// weight > 0 and a different joint: the rotations whose alignment bounds DQS's normalization.
  std::vector<std::pair<uint32_t, uint32_t>> pivot_pairs;
  /// Per skin joint: the smallest weight it has where it is a vertex's pivot (as stored); -1
  /// where it is no vertex's pivot.
  std::vector<float> pivot_weight;
};

/// Throws vkskin::Error on sizes or joint indices that do not match (the mesh is not validated).
MeshBounds compute_mesh_bounds(const SkinnedMesh& mesh);

}  // namespace vkskin
