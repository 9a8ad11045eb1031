// SPDX-License-Identifier: MIT
#include "vkskin/cpu/ik.hpp"

#include "vkskin/math/quat.hpp"
#include "vkskin/model/error.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace vkskin::cpu {
namespace {

const glm::dquat kIdentity(1.0, 0.0, 0.0, 0.0);

glm::dvec3 transform_point(const glm::dmat4& m, const glm::dvec3& p) { return glm::dvec3(m * glm::dvec4(p, 1.0)); }
glm::dvec3 transform_vector(const glm::dmat4& m, const glm::dvec3& v) { return glm::dvec3(m * glm::dvec4(v, 0.0)); }

bool singular(const glm::dmat4& world) { return is_singular_joint(glm::dmat3(world)); }

glm::dquat axis_angle(const glm::dvec3& unit_axis, double angle) {
  const double s = std::sin(0.5 * angle);
  return glm::dquat(std::cos(0.5 * angle), unit_axis.x * s, unit_axis.y * s, unit_axis.z * s);
}

// The rotation about `axis` (t, or -t) turning plane normal n onto r: angle atan2(|n x r|, n . r)
// of the normalized vectors, which keeps its precision near 0 and 180 degrees (SPEC 13, step 3).
glm::dquat plane_rotation(const glm::dvec3& unit_axis, const glm::dvec3& n, const glm::dvec3& r) {
  const glm::dvec3 nn = glm::normalize(n), rn = glm::normalize(r);
  return axis_angle(unit_axis, std::atan2(glm::length(glm::cross(nn, rn)), glm::dot(nn, rn)));
}

// SPEC 13 step 4: w >= 0 first, then normalize(lerp(identity, c, weight)) below weight 1.
glm::dquat weighted(glm::dquat c, double weight) {
  if (c.w < 0.0) c = -c;
  if (weight >= 1.0) return c;
  const double w = std::max(weight, 0.0);
  return quat_normalize(glm::dquat((1.0 - w) + w * c.w, w * c.x, w * c.y, w * c.z));
}

}  // namespace

glm::dquat shortest_arc(const glm::dvec3& u, const glm::dvec3& v) {
  const double norms = std::sqrt(glm::dot(u, u) * glm::dot(v, v));
  if (!(norms > 0.0)) return kIdentity;
  const double real = norms + glm::dot(u, v);
  if (real < 1e-6 * norms) {
    const glm::dvec3 t = std::abs(u.x) > std::abs(u.z) ? glm::dvec3(-u.y, u.x, 0.0) : glm::dvec3(0.0, -u.z, u.y);
    return quat_normalize(glm::dquat(0.0, t.x, t.y, t.z));
  }
  const glm::dvec3 t = glm::cross(u, v);
  return quat_normalize(glm::dquat(real, t.x, t.y, t.z));
}

glm::dvec3 default_mid_axis(const glm::dmat4& start_world, const glm::dmat4& mid_world, const glm::dmat4& end_world) {
  const glm::dmat4 inv_mid = glm::inverse(mid_world);
  const glm::dvec3 a = -transform_point(inv_mid, glm::dvec3(start_world[3]));  // start -> mid
  const glm::dvec3 b = transform_point(inv_mid, glm::dvec3(end_world[3]));     // mid -> end
  const glm::dvec3 axis = glm::cross(b, a);
  const double len = glm::length(axis);
  if (!(len > kIkStraightChain * glm::length(a) * glm::length(b))) {
    throw Error("mid_axis", "omitted, and the chain is straight in this pose (no bend to take the hinge from)");
  }
  return axis / len;
}

TwoBoneCorrection solve_two_bone(const IkRequest& r, const glm::dmat4& start_world, const glm::dmat4& mid_world,
                                 const glm::dmat4& end_world) {
  TwoBoneCorrection out;
  if (r.weight <= 0.0) return out;  // as ozz: no correction, not reached
  if (singular(start_world) || singular(mid_world)) return out;
  const glm::dvec3 mid_axis = r.has_mid_axis ? r.mid_axis : default_mid_axis(start_world, mid_world, end_world);
  const glm::dmat4 inv_start = glm::inverse(start_world);
  const glm::dmat4 inv_mid = glm::inverse(mid_world);
  // Mid space (_ms) and start space (_ss); start is the origin of start space.
  const glm::dvec3 start_mid_ms = -transform_point(inv_mid, glm::dvec3(start_world[3]));
  const glm::dvec3 mid_end_ms = transform_point(inv_mid, glm::dvec3(end_world[3]));
  const glm::dvec3 start_mid_ss = transform_point(inv_start, glm::dvec3(mid_world[3]));
  const glm::dvec3 start_end_ss = transform_point(inv_start, glm::dvec3(end_world[3]));
  const double l1 = glm::length(start_mid_ss);
  const double l2 = glm::length(start_end_ss - start_mid_ss);
  if (!(l1 > 0.0) || !(l2 > 0.0)) return out;

  // 1. Soften (ozz's SoftenTarget, its 3^4 / (a + 3)^4 curve).
  glm::dvec3 target_ss = transform_point(inv_start, r.target);
  const double d = glm::length(target_ss);
  const double da = (l1 + l2) * std::clamp(r.soften, 0.0, 1.0);
  const double ds = l1 + l2 - da;
  double d_soft = d;
  if (d > da && d > 0.0 && ds > 0.0) {
    const double a = (d - da) / ds;
    const double a3 = (a + 3.0) * (a + 3.0);
    d_soft = da + ds - ds * 81.0 / (a3 * a3);
    target_ss *= d_soft / d;
  }
  out.reached = r.weight >= 1.0 && d <= da && d > std::abs(l1 - l2);

  // 2. Mid: law of cosines for the new and the current start-end distance.
  const double cos_new = std::clamp((l1 * l1 + l2 * l2 - d_soft * d_soft) / (2.0 * l1 * l2), -1.0, 1.0);
  const double d_old = glm::length(start_end_ss);
  const double cos_old = std::clamp((l1 * l1 + l2 * l2 - d_old * d_old) / (2.0 * l1 * l2), -1.0, 1.0);
  double angle_old = std::acos(cos_old);
  if (glm::dot(glm::cross(start_mid_ms, mid_axis), mid_end_ms) < 0.0) angle_old = -angle_old;  // bent against the hinge
  const glm::dquat c_mid = axis_angle(mid_axis, std::acos(cos_new) - angle_old);

  // 3. Start: R1 puts the corrected end on the target line, R2 the chain plane on the pole's,
  // R3 twists about the target line.
  const glm::dvec3 mid_end_ss_new = transform_vector(inv_start, transform_vector(mid_world, quat_rotate(c_mid, mid_end_ms)));
  const glm::dquat r1 = shortest_arc(start_mid_ss + mid_end_ss_new, target_ss);
  glm::dquat c_start = r1;
  const double t_len = glm::length(target_ss);
  if (t_len > 0.0) {
    const glm::dvec3 axis = target_ss / t_len;
    const glm::dvec3 pole_ss = transform_vector(inv_start, r.pole);
    const glm::dvec3 ref_normal = glm::cross(target_ss, pole_ss);
    if (glm::length(ref_normal) > 0.0) {
      const glm::dvec3 chain_normal = quat_rotate(r1, transform_vector(inv_start, transform_vector(mid_world, mid_axis)));
      const glm::dvec3 turn_axis = glm::dot(chain_normal, pole_ss) < 0.0 ? -axis : axis;
      c_start = quat_mul(plane_rotation(turn_axis, chain_normal, ref_normal), c_start);
    }
    if (r.twist != 0.0) c_start = quat_mul(axis_angle(axis, r.twist), c_start);
  }

  // 4. Weight.
  out.start = weighted(c_start, r.weight);
  out.mid = weighted(c_mid, r.weight);
  return out;
}

AimCorrection solve_aim(const IkRequest& r, const glm::dmat4& joint_world) {
  AimCorrection out;
  if (singular(joint_world)) return out;
  const glm::dmat4 inv = glm::inverse(joint_world);
  const glm::dvec3 t = transform_point(inv, r.target);
  const double t2 = glm::dot(t, t);
  // The aiming line starts at `offset` and runs along `forward`: it meets the sphere of radius |t|
  // only when the offset's distance from the forward axis is at most |t| (ozz's ComputeOffsettedForward).
  const double along = glm::dot(r.forward, r.offset);
  const double across2 = glm::dot(r.offset, r.offset) - along * along;
  if (across2 > t2 || !(t2 > 0.0)) return out;
  out.reached = true;
  const glm::dvec3 forward = r.offset + r.forward * (std::sqrt(t2 - across2) - along);
  const glm::dquat r1 = shortest_arc(forward, t);
  glm::dquat c = r1;
  const glm::dvec3 axis = t / std::sqrt(t2);
  const glm::dvec3 up = quat_rotate(r1, r.up);
  const glm::dvec3 joint_normal = glm::cross(up, t);
  const glm::dvec3 ref_normal = glm::cross(transform_vector(inv, r.pole), t);
  if (glm::length(joint_normal) > 0.0 && glm::length(ref_normal) > 0.0) {
    const glm::dvec3 turn_axis = glm::dot(ref_normal, up) < 0.0 ? -axis : axis;
    c = quat_mul(plane_rotation(turn_axis, joint_normal, ref_normal), c);
  }
  if (r.twist != 0.0) c = quat_mul(axis_angle(axis, r.twist), c);
  out.joint = weighted(c, r.weight);
  return out;
}

namespace {

// SPEC 13 look-at: a correction turning more than `max_angle` becomes slerp(identity, c,
// max_angle / angle), the same axis turned by max_angle (c has w >= 0 here).
glm::dquat limited(const glm::dquat& c, double max_angle) {
  const double s = std::sqrt(c.x * c.x + c.y * c.y + c.z * c.z);
  const double angle = 2.0 * std::atan2(s, c.w);
  if (!(angle > max_angle) || !(s > 0.0)) return c;
  const double k = std::sin(0.5 * max_angle) / s;
  return glm::dquat(std::cos(0.5 * max_angle), c.x * k, c.y * k, c.z * k);
}

void correct(glm::dquat& rotation, const glm::dquat& c) {
  // An identity correction leaves the joint bit for bit (weight 0 gives the input pose).
  if (c == kIdentity) return;
  rotation = quat_normalize(quat_mul(rotation, c));
}

// world of `top` and everything below it, from the pose (parents precede children).
void recompose_subtree(const Skeleton& skeleton, const LocalPose& pose, std::vector<glm::dmat4>& world, uint32_t top,
                       const glm::dmat4& root) {
  std::vector<bool> inside(skeleton.joint_count(), false);
  for (size_t j = top; j < skeleton.joint_count(); ++j) {
    const int32_t parent = skeleton.parents[j];
    if (j != top && (parent < 0 || !inside[size_t(parent)])) continue;
    inside[j] = true;
    world[j] = compose_joint(parent < 0 ? root : world[size_t(parent)], j, pose.translation[j], pose.rotation[j],
                             pose.scale[j]);
  }
}

}  // namespace

std::vector<bool> apply_ik(const Skeleton& skeleton, LocalPose& pose, std::vector<glm::dmat4>& world,
                           std::span<const IkRequest> requests, const glm::dmat4& root) {
  validate_ik_requests(requests, skeleton);
  if (world.size() != skeleton.joint_count() || pose.rotation.size() != skeleton.joint_count()) {
    throw Error("ik", "pose and world matrices do not match the skeleton");
  }
  std::vector<bool> reached;
  for (size_t k = 0; k < requests.size(); ++k) {
    const IkRequest& r = requests[k];
    try {
      if (r.type == IkType::TwoBone) {
        const TwoBoneCorrection c = solve_two_bone(r, world[r.start], world[r.mid], world[r.end]);
        const int32_t end_parent = skeleton.parents[r.end];
        const glm::dmat3 parent_old = end_parent >= 0 ? glm::dmat3(world[size_t(end_parent)]) : glm::dmat3(root);
        correct(pose.rotation[r.mid], c.mid);
        correct(pose.rotation[r.start], c.start);
        reached.push_back(c.reached);
        recompose_subtree(skeleton, pose, world, r.start, root);
        if (r.keep_end_rotation && (c.start != kIdentity || c.mid != kIdentity)) {
          // The end's world rotation as animated: r_new = (P_new^-1 P_old) r_old, P its parent's
          // world 3x3 (a rotation times a uniform scale moved rigidly, so the product is a rotation).
          const glm::dmat3 parent_new = end_parent >= 0 ? glm::dmat3(world[size_t(end_parent)]) : glm::dmat3(root);
          const glm::dquat turn = glm::quat_cast(glm::inverse(parent_new) * parent_old);
          pose.rotation[r.end] = quat_normalize(quat_mul(turn, pose.rotation[r.end]));
          recompose_subtree(skeleton, pose, world, r.end, root);
        }
      } else {
        const AimCorrection c = solve_aim(r, world[r.joint]);
        correct(pose.rotation[r.joint], limited(c.joint, r.max_angle));
        reached.push_back(c.reached);
        recompose_subtree(skeleton, pose, world, r.joint, root);
      }
    } catch (const Error& e) {
      throw Error("ik request " + std::to_string(k) + ": " + e.item(), e.problem());
    }
  }
  return reached;
}

}  // namespace vkskin::cpu
