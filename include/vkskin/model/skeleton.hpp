// SPDX-License-Identifier: MIT
// A transformation hierarchy: joints (or glTF nodes) with parents and rest local transforms.
#pragma once

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace vkskin {

/// A local transform, local = T * R * S. Rotation is a unit quaternion.
struct Transform {
  glm::vec3 translation{0.0f};
  glm::quat rotation{1.0f, 0.0f, 0.0f, 0.0f};  ///< GLM order (w, x, y, z): identity
  glm::vec3 scale{1.0f};
};

/// A forest of joints. After validate_skeleton() every parent index is smaller than its child's
/// index, so one forward pass composes the whole hierarchy.
struct Skeleton {
  std::vector<std::string> names;
  std::vector<int32_t> parents;  ///< -1 = root
  std::vector<Transform> rest;   ///< rest (bind-time node) local transforms

  size_t joint_count() const { return parents.size(); }
};

/// Checks sizes, parent ranges and cycles, then reorders the joints parent-before-child when they
/// are not (stable: already ordered runs keep their order). Returns old_to_new: joint i of the
/// input is joint old_to_new[i] of the result. Throws vkskin::Error naming the joint on bad input.
std::vector<int32_t> validate_skeleton(Skeleton& skeleton);

/// Depth of the deepest joint (a root has depth 1); 0 for an empty skeleton.
int skeleton_depth(const Skeleton& skeleton);

}  // namespace vkskin
