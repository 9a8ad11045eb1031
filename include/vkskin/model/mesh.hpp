// SPDX-License-Identifier: MIT
// Skinned meshes: vertices with any number of joint influences, and the skin's joint list.
#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace vkskin {

/// One morph target (SPEC 14), stored sparsely: the vertices it moves (ascending, each listed
/// once: a vertex whose position, normal and tangent deltas are all zero is left out) and their
/// deltas, parallel to `vertices`. normals / tangents are empty when the target has no such deltas
/// (or the mesh no such attribute); tangent deltas move xyz only (glTF: no handedness delta).
struct MorphTarget {
  std::vector<uint32_t> vertices;
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;
  std::vector<glm::vec3> tangents;
};

struct SkinnedMesh {
  std::string name;
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;   ///< empty, or one per vertex
  std::vector<glm::vec4> tangents;  ///< empty, or one per vertex (w = handedness)
  /// Triangle list, 3 per triangle, each < vertex_count(); empty: vertices 3 by 3 (glTF's rule for
  /// a primitive without indices). Only the renderer (src/render) reads them; skinning ignores them.
  std::vector<uint32_t> indices;

  /// influences_per_vertex slots per vertex, vertex-major. joint_indices index skin_joints.
  /// Unused slots have weight 0.
  uint32_t influences_per_vertex = 0;
  std::vector<uint32_t> joint_indices;
  std::vector<float> weights;

  /// The skin: skin joint k is skeleton joint skin_joints[k], with inverse_bind[k].
  std::vector<int32_t> skin_joints;
  std::vector<glm::mat4> inverse_bind;

  /// Morph targets (SPEC 14), applied before skinning. morph_weights: the default weights, one
  /// per target (the node's glTF weights, else the mesh's, else 0). morph_joint: the skeleton
  /// joint (glTF node) whose `weights` animation channel drives them, -1 when none can.
  std::vector<MorphTarget> morph_targets;
  std::vector<float> morph_weights;
  int32_t morph_joint = -1;

  size_t vertex_count() const { return positions.size(); }
  size_t morph_entries() const;  ///< (target, vertex) pairs over all targets
};

struct MeshValidation {
  size_t renormalized_vertices = 0;  ///< vertices whose weight sum was off by more than 1e-3
  size_t zero_weight_vertices = 0;   ///< vertices whose weights summed to 0 (now 1 on their first slot)
};

/// Checks sizes, joint indices (in range of skin_joints, skin_joints in range of the skeleton),
/// finite non-negative weights with a positive sum, finite positions/normals/inverse binds.
/// Renormalizes weight sums that differ from 1 by more than 1e-3 (SPEC section 3) and reports how
/// many. Also checks the morph targets: ascending vertices in range, one delta per listed vertex,
/// finite deltas and default weights, one default weight per target, morph_joint in range.
/// Throws vkskin::Error naming the vertex, joint or target.
MeshValidation validate_mesh(SkinnedMesh& mesh, size_t skeleton_joint_count);

/// Applies a joint reorder (old_to_new from validate_skeleton) to the mesh's skin joint list and
/// morph_joint.
void remap_mesh(SkinnedMesh& mesh, const std::vector<int32_t>& old_to_new);

/// Bind-pose bounding-box diagonal (used by the position tolerance, SPEC section 6).
double bbox_diagonal(const SkinnedMesh& mesh);

}  // namespace vkskin
