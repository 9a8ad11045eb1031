// SPDX-License-Identifier: MIT
// Inverse kinematics requests (SPEC 13) as plain data: a two-bone chain or an aim, joints by index
// into a skeleton, vectors in double. The solvers are cpu::apply_ik (reference) and the GPU's pose
// stage; validate_ik_request() is the one check of a request against a skeleton (docs/ik.md).
//
// GPU-friendly on purpose, like a layer: fixed-size scalars and vectors only, one record type
// for both kinds, so a kernel mirrors a request as one fixed-size record.
#pragma once

#include "vkskin/model/skeleton.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <span>

namespace vkskin {

enum class IkType : uint8_t { TwoBone = 0, Aim = 1 };
const char* ik_type_name(IkType type);  ///< "two_bone", "aim"

/// Tolerance on the length of a vector given as unit (mid_axis, forward): SPEC 13.
inline constexpr double kIkUnitTolerance = 1e-3;
/// A chain whose default hinge would come from |cross(end - mid, mid - start)| <= this * l1 l2 is
/// straight: it has no bend to take mid_axis from (SPEC 13).
inline constexpr double kIkStraightChain = 1e-4;
/// Largest |coordinate| of a request's target, pole, up and offset: the GPU solves in float32, where
/// a target at 1e30 (|t| and |t|^2 inf) gave wrong corrections without an error. 1e9 leaves a
/// scene's generated requests room (SPEC 10 paths stay within 1e7 m, plus the character; docs/ik.md).
inline constexpr double kIkMaxCoordinate = 1e9;

struct IkRequest {
  IkType type = IkType::TwoBone;
  /// two_bone: start, mid, end (mid a descendant of start, end of mid). aim: `joint` only.
  uint32_t start = 0, mid = 0, end = 0;
  uint32_t joint = 0;
  glm::dvec3 target{0.0};            ///< world space of the instance (its root transform included)
  glm::dvec3 pole{0.0, 1.0, 0.0};    ///< world space; non-zero
  /// two_bone: the hinge in mid's space (unit); has_mid_axis false: from the pose's current bend.
  bool has_mid_axis = false;
  glm::dvec3 mid_axis{0.0, 0.0, 1.0};
  /// aim, in the joint's space: forward unit, up non-zero, offset any.
  glm::dvec3 forward{1.0, 0.0, 0.0};
  glm::dvec3 up{0.0, 1.0, 0.0};
  glm::dvec3 offset{0.0};
  double weight = 1.0;  ///< [0, 1]
  double soften = 1.0;  ///< two_bone; clamped to [0, 1] by the solver
  double twist = 0.0;   ///< radians about the start->target (aim: joint->target) axis
  /// Scenes (SPEC 13 foot locking / look-at; not in request files):
  /// two_bone: the end joint keeps its world rotation (its local rotation recomputed);
  bool keep_end_rotation = false;
  /// aim: a correction turning more than this (radians, [0, pi]) is scaled down to it.
  double max_angle = 3.141592653589793;
};

/// Throws vkskin::Error(field, problem): joints out of range or repeated, mid not a descendant of
/// start or end not of mid (two_bone), a non-finite number, a zero pole (or up), a mid_axis or
/// forward that is zero or not within kIkUnitTolerance of length 1, a weight outside [0, 1], a
/// target, pole, up or offset coordinate beyond kIkMaxCoordinate.
void validate_ik_request(const IkRequest& request, const Skeleton& skeleton);
/// Each request as validate_ik_request; the item names it: "ik request K: FIELD".
void validate_ik_requests(std::span<const IkRequest> requests, const Skeleton& skeleton);

/// validate_ik_request as a predicate, for the GPU evaluator's per-frame check (a message is built
/// only for a bad request).
bool ik_request_valid(const IkRequest& request, const Skeleton& skeleton) noexcept;

/// True when `joint` lies strictly below `ancestor` in the skeleton.
bool is_descendant(const Skeleton& skeleton, uint32_t joint, uint32_t ancestor);

/// The first joint a request rotates (start or joint): its subtree is what the request changes.
inline uint32_t ik_top_joint(const IkRequest& request) {
  return request.type == IkType::TwoBone ? request.start : request.joint;
}

}  // namespace vkskin
