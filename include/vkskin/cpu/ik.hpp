// SPDX-License-Identifier: MIT
// Inverse kinematics on the CPU reference (SPEC 13): ozz-animation 0.16's IKTwoBoneJob and
// IKAimJob written out in double precision, without their reciprocal estimates. The GPU's pose
// stage (shaders/ik.glsl) mirrors these functions name for name. docs/ik.md has the rules and the
// fallbacks; no input gives a NaN.
#pragma once

#include "vkskin/cpu/reference.hpp"
#include "vkskin/model/ik.hpp"

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <span>
#include <vector>

namespace vkskin::cpu {

/// Corrections in each joint's own space, applied as r_local = normalize(r_local * c).
struct TwoBoneCorrection {
  glm::dquat start{1.0, 0.0, 0.0, 0.0};
  glm::dquat mid{1.0, 0.0, 0.0, 0.0};
  bool reached = false;
};
struct AimCorrection {
  glm::dquat joint{1.0, 0.0, 0.0, 0.0};
  bool reached = false;
};

/// The shortest-arc rotation taking direction u onto v (ozz's FromVectors): identity when either
/// is zero; opposite vectors (|u||v| + u.v < 1e-6 |u||v|) turn half way about an axis orthogonal
/// to u, (-u.y, u.x, 0) when |u.x| > |u.z|, else (0, -u.z, u.y).
glm::dquat shortest_arc(const glm::dvec3& u, const glm::dvec3& v);

/// The mid_axis a two_bone request without one uses: normalize(cross(end - mid, mid - start)) in
/// mid's space, from world matrices. Throws Error("mid_axis", ...) for a straight chain
/// (|cross| <= kIkStraightChain * |mid - start| |end - mid|, measured in mid's space).
glm::dvec3 default_mid_axis(const glm::dmat4& start_world, const glm::dmat4& mid_world, const glm::dmat4& end_world);

/// One two_bone request on the world matrices of its three joints (the solver proper).
/// Fallbacks (identity corrections, not reached): weight 0 (as ozz), a singular start or mid
/// matrix, a zero bone length. Throws only for a straight chain without mid_axis.
TwoBoneCorrection solve_two_bone(const IkRequest& request, const glm::dmat4& start_world, const glm::dmat4& mid_world,
                                 const glm::dmat4& end_world);
/// One aim request on its joint's world matrix. Identity and not reached: a singular matrix, a
/// target at the joint, or an offset farther from the forward line than the target is away.
AimCorrection solve_aim(const IkRequest& request, const glm::dmat4& joint_world);

/// Validates the requests (validate_ik_requests), then applies them in order to `pose`, each on
/// the world matrices left by the ones before it (the corrected joint's subtree recomposed in
/// between); `world` is compose(skeleton, pose, root) on entry and the corrected worlds on return.
/// Returns `reached` per request. Errors name the request: "ik request K: FIELD".
std::vector<bool> apply_ik(const Skeleton& skeleton, LocalPose& pose, std::vector<glm::dmat4>& world,
                           std::span<const IkRequest> requests, const glm::dmat4& root = glm::dmat4(1.0));

}  // namespace vkskin::cpu
