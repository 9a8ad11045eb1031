// SPDX-License-Identifier: MIT
#include "vkskin/model/ik.hpp"

#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"

#include <cmath>
#include <cstdio>
#include <string>

namespace vkskin {
namespace {

std::string vec_text(const glm::dvec3& v) {
  return "[" + number_text(v.x) + ", " + number_text(v.y) + ", " + number_text(v.z) + "]";
}

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

void check_finite(const glm::dvec3& v, const char* field) {
  if (!finite(v)) throw Error(field, "is not finite");
}

// Finite and within kIkMaxCoordinate (the GPU's float32 solver overflows far beyond).
void check_in_range(const glm::dvec3& v, const char* field) {
  check_finite(v, field);
  for (int i = 0; i < 3; ++i) {
    if (std::abs(v[i]) > kIkMaxCoordinate) {
      throw Error(field, vec_text(v) + " has a coordinate beyond 1e9 (float32 range of the GPU solver)");
    }
  }
}

void check_non_zero(const glm::dvec3& v, const char* field) {
  check_in_range(v, field);
  if (glm::length(v) == 0.0) throw Error(field, "is the zero vector");
}

void check_unit(const glm::dvec3& v, const char* field) {
  check_non_zero(v, field);
  const double len = glm::length(v);
  if (std::abs(len - 1.0) > kIkUnitTolerance) {
    throw Error(field, vec_text(v) + " has length " + number_text(len) + ", not 1 (within 1e-3)");
  }
}

void check_joint(uint32_t joint, const Skeleton& skeleton, const char* field) {
  if (joint >= skeleton.joint_count()) {
    throw Error(field, "joint " + std::to_string(joint) + " does not exist (the skeleton has " +
                           std::to_string(skeleton.joint_count()) + ")");
  }
}

std::string joint_label(const Skeleton& skeleton, uint32_t joint) {
  return joint < skeleton.names.size() ? "'" + skeleton.names[joint] + "'" : std::to_string(joint);
}

}  // namespace

const char* ik_type_name(IkType type) { return type == IkType::Aim ? "aim" : "two_bone"; }

bool is_descendant(const Skeleton& skeleton, uint32_t joint, uint32_t ancestor) {
  // Parents precede children (validate_skeleton), so the walk up ends within joint_count steps.
  if (joint >= skeleton.joint_count()) return false;
  for (int32_t p = skeleton.parents[joint]; p >= 0; p = skeleton.parents[size_t(p)]) {
    if (uint32_t(p) == ancestor) return true;
    if (p >= int32_t(skeleton.joint_count())) return false;
  }
  return false;
}

void validate_ik_request(const IkRequest& r, const Skeleton& skeleton) {
  if (r.type != IkType::TwoBone && r.type != IkType::Aim) throw Error("type", "is not two_bone or aim");
  check_in_range(r.target, "target");
  check_non_zero(r.pole, "pole");
  if (!std::isfinite(r.weight) || r.weight < 0.0 || r.weight > 1.0) {
    throw Error("weight", number_text(r.weight) + " is not a finite number in [0, 1]");
  }
  if (!std::isfinite(r.twist)) throw Error("twist", "is not finite");
  if (r.type == IkType::Aim) {
    check_joint(r.joint, skeleton, "joint");
    check_unit(r.forward, "forward");
    check_non_zero(r.up, "up");
    check_in_range(r.offset, "offset");
    if (!(r.max_angle >= 0.0 && r.max_angle <= 3.141592653589793)) {
      throw Error("limit", number_text(r.max_angle) + " rad is not in [0, pi]");
    }
    return;
  }
  check_joint(r.start, skeleton, "start");
  check_joint(r.mid, skeleton, "mid");
  check_joint(r.end, skeleton, "end");
  if (!is_descendant(skeleton, r.mid, r.start)) {
    throw Error("mid", "joint " + joint_label(skeleton, r.mid) + " is not a descendant of start " +
                           joint_label(skeleton, r.start));
  }
  if (!is_descendant(skeleton, r.end, r.mid)) {
    throw Error("end", "joint " + joint_label(skeleton, r.end) + " is not a descendant of mid " +
                           joint_label(skeleton, r.mid));
  }
  if (r.has_mid_axis) check_unit(r.mid_axis, "mid_axis");
  if (!std::isfinite(r.soften)) throw Error("soften", "is not finite");
}

bool ik_request_valid(const IkRequest& request, const Skeleton& skeleton) noexcept {
  try {
    validate_ik_request(request, skeleton);
    return true;
  } catch (...) {
    return false;
  }
}

void validate_ik_requests(std::span<const IkRequest> requests, const Skeleton& skeleton) {
  for (size_t k = 0; k < requests.size(); ++k) {
    try {
      validate_ik_request(requests[k], skeleton);
    } catch (const Error& e) {
      throw Error("ik request " + std::to_string(k) + ": " + e.item(), e.problem());
    }
  }
}

}  // namespace vkskin
