// SPDX-License-Identifier: MIT
// Foot locking and look-at of a scene (SPEC 13; docs/ik.md, "Scenes") as plain data: a
// character's locked legs, an agent's look-at. The rules that use them are in foot_lock.hpp.
#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <vector>

namespace vkskin::scene {

struct LockLeg {
  uint32_t hip = 0, knee = 0, ankle = 0;  ///< skeleton joints; knee a descendant of hip, ankle of knee
  glm::dvec3 mid_axis{0.0, 0.0, 1.0};     ///< the knee's hinge in its own space, from the rest pose
  /// The ankle's lowest model-space y in each clip of the blend space (scene::weight_clip order:
  /// locomotion clips sorted by speed, then idle); a frame's plant height is these weighted by the
  /// frame's blend weights, + 2% of the character's height (plant_height()).
  std::vector<double> lowest;
};

struct FootLock {
  std::vector<LockLeg> legs;
  double release = 0.15;  ///< seconds over which a released lock's weight falls to 0
  double reach = 0.98;    ///< a lock is released when |P - hip| > reach (l1 + l2)
  /// Instead of that release while the foot is planted, P follows the animated ankle: it moves
  /// toward it just far enough to stay within reach, or onto it where the animated ankle itself
  /// is out of reach (docs/ik.md, "follow"); released only when the foot lifts.
  bool follow = false;
};

struct LookAt {
  uint32_t joint = 0;
  glm::dvec3 forward{1.0, 0.0, 0.0}, up{0.0, 1.0, 0.0}, offset{0.0};  ///< in the joint's space
  double weight = 1.0;
  double limit_deg = 80.0;  ///< a correction turning more is scaled down to this angle
  glm::dvec3 point{0.0};            ///< the target when `agent` is empty (world)
  std::optional<uint32_t> agent;    ///< else that agent's position (its world translation), as it moves
};

}  // namespace vkskin::scene
