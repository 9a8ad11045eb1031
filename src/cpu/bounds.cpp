// SPDX-License-Identifier: MIT
#include "vkskin/cpu/bounds.hpp"

#include "vkskin/cpu/reference.hpp"
#include "vkskin/math/rotation.hpp"
#include "vkskin/model/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace vkskin::cpu {
namespace {

bool finite(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

InstanceBounds unbounded() {
  InstanceBounds b;
  b.unbounded = true;
  return b;
}

// Grows a sphere and box by the slack of weight sums s (v' = W h: |v' - h| <= s |h|) and the
// float padding, both relative to the largest |h| of the sphere, |centre| + radius.
InstanceBounds finish(const Aabb& box, const Sphere& sphere, double weight_slack) {
  const double reach = glm::length(sphere.centre) + sphere.radius;
  const double grow = (weight_slack + kBoundsPadding) * reach;
  InstanceBounds out;
  out.box = {box.min - glm::dvec3(grow), box.max + glm::dvec3(grow)};
  out.sphere = {sphere.centre, sphere.radius + grow};
  if (!finite(out.box.min) || !finite(out.box.max) || !std::isfinite(out.sphere.radius)) return unbounded();
  return out;
}

}  // namespace

double spectral_norm_bound(const glm::dmat3& a) {
  const glm::dmat3 g = glm::transpose(a) * a;
  const double trace = g[0][0] + g[1][1] + g[2][2];
  double row_sum = 0.0;
  for (int r = 0; r < 3; ++r) row_sum = std::max(row_sum, std::abs(g[0][r]) + std::abs(g[1][r]) + std::abs(g[2][r]));
  return std::sqrt(std::min(trace, row_sum));
}

InstanceBounds linear_blend_bounds(const MeshBounds& mesh, const std::vector<glm::dmat4>& world) {
  const glm::dvec3 inf(std::numeric_limits<double>::infinity());
  Aabb box{inf, -inf};
  for (const JointSphere& js : mesh.joints) {
    if (js.radius < 0.0f) continue;
    if (js.joint < 0 || size_t(js.joint) >= world.size()) throw Error("skin joint " + std::to_string(js.joint), "not in the pose");
    const glm::dmat4& m = world[size_t(js.joint)];
    if (!finite(m)) return unbounded();
    const glm::dvec3 centre(m * glm::dvec4(glm::dvec3(js.centre), 1.0));
    const double radius = spectral_norm_bound(glm::dmat3(m)) * js.radius;
    box.min = glm::min(box.min, centre - glm::dvec3(radius));
    box.max = glm::max(box.max, centre + glm::dvec3(radius));
  }
  if (!(box.min.x <= box.max.x)) throw Error("mesh bounds", "no joint influences a vertex");
  // The box's circumsphere, as cull.comp computes it in one pass over the joints.
  const Sphere hull{(box.min + box.max) * 0.5, glm::length(box.max - box.min) * 0.5};
  return finish(box, hull, mesh.weight_slack);
}

InstanceBounds dual_quaternion_bounds(const MeshBounds& mesh, const std::vector<glm::dmat4>& joint_matrices) {
  const size_t joints = mesh.joints.size();
  if (joint_matrices.size() != joints) throw Error("mesh bounds", "skinning matrix count differs from the skin's joints");
  // The reference's split J3 = R S (skin_dual_quaternion): polar for regular joints, the nearest
  // proper rotation for singular ones. Only |dot| between rotations matters, so no sign rule.
  std::vector<glm::dquat> rotation(joints);
  const glm::dvec3 inf(std::numeric_limits<double>::infinity());
  Aabb translations{inf, -inf};
  double sigma = 0.0;
  for (size_t k = 0; k < joints; ++k) {
    if (mesh.joints[k].radius < 0.0f) continue;
    const glm::dmat4& m = joint_matrices[k];
    if (!finite(m)) return unbounded();
    const glm::dmat3 j3(m);
    const PolarDecomposition<double> polar = is_singular_joint(j3) ? nearest_rotation_decompose(j3) : polar_decompose(j3);
    rotation[k] = matrix_to_quat(polar.rotation);
    sigma = std::max(sigma, spectral_norm_bound(polar.stretch));
    translations.min = glm::min(translations.min, glm::dvec3(m[3]));
    translations.max = glm::max(translations.max, glm::dvec3(m[3]));
  }
  if (!(translations.min.x <= translations.max.x)) throw Error("mesh bounds", "no joint influences a vertex");
  // With pivot p of weight w_p and m_pk the least s_k dot(r_p, r_k) the reference can meet
  // (|dot| where it exceeds kHemisphereTie, else -kHemisphereTie), the norm of the rotation blend
  // N = |sum_k s_k w_k r_k| >= dot(r_p, sum) >= w_p + (W - w_p) mu_p = w_p (1 - mu_p) + W mu_p,
  // mu_p = min over p's pairs of m_pk. least: the smallest such lower bound over the mesh.
  const double slack = double(mesh.weight_slack);
  std::vector<double> mu(joints, 1.0);
  for (const auto& [p, k] : mesh.pivot_pairs) {
    if (p >= joints || k >= joints) throw Error("mesh bounds", "pivot pair out of range");
    const double d = std::abs(quat_dot(rotation[p], rotation[k]));
    mu[p] = std::min(mu[p], d > kHemisphereTie + 1e-9 ? d - 1e-9 : -kHemisphereTie);
  }
  double least = std::numeric_limits<double>::infinity();
  for (size_t p = 0; p < joints; ++p) {
    if (mesh.pivot_weight.size() != joints) throw Error("mesh bounds", "pivot weights missing");
    const double wp = mesh.pivot_weight[p];
    if (wp < 0.0) continue;
    least = std::min(least, wp * (1.0 - mu[p]) + (mu[p] >= 0.0 ? 1.0 - slack : 1.0 + slack) * mu[p]);
  }
  if (!(least >= kMinBlendNorm)) return unbounded();
  const glm::dvec3 c = (translations.min + translations.max) * 0.5;
  double reach = 0.0;
  for (size_t k = 0; k < joints; ++k) {
    if (mesh.joints[k].radius >= 0.0f) reach = std::max(reach, glm::length(glm::dvec3(joint_matrices[k][3]) - c));
  }
  const double w = 1.0 + slack;
  const Sphere s{c, w * sigma * double(mesh.bind_radius) + w / least * reach};
  // The weight sums are already in W; only the padding remains.
  return finish({c - glm::dvec3(s.radius), c + glm::dvec3(s.radius)}, s, 0.0);
}

namespace {

double vec_norm(const glm::dvec3& v, bool largest_component) {
  return largest_component ? std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}) : glm::length(v);
}

// The bound of clip_pose_limits for one vec3 track: Euclidean length (translation) or largest
// |component| (scale); both are norms, so the Hermite bound holds for either.
double track_limit(const Track<glm::vec3>& track, double rest, bool largest_component) {
  if (track.empty()) return rest;
  const auto norm = [&](const glm::vec3& v) { return vec_norm(glm::dvec3(v), largest_component); };
  double limit = 0.0;
  if (track.interpolation != Interpolation::CubicSpline) {
    for (const glm::vec3& v : track.values) limit = std::max(limit, norm(v));
    return limit;
  }
  const size_t keys = track.key_count();
  if (track.values.size() != 3 * keys) throw Error("pose limits", "cubic spline track without 3 values per key");
  for (size_t k = 0; k < keys; ++k) limit = std::max(limit, norm(track.values[3 * k + 1]));
  for (size_t k = 0; k + 1 < keys; ++k) {
    const double dt = double(track.times[k + 1]) - double(track.times[k]);
    const double ends = std::max(norm(track.values[3 * k + 1]), norm(track.values[3 * (k + 1) + 1]));
    limit = std::max(limit, ends + 4.0 / 27.0 * (norm(track.values[3 * k + 2]) + norm(track.values[3 * (k + 1)])) * dt);
  }
  return limit;
}

}  // namespace

PoseLimits clip_pose_limits(const Skeleton& skeleton, const Clip* clip) {
  const size_t joints = skeleton.joint_count();
  if (clip != nullptr && clip->joints.size() != joints) throw Error("pose limits", "clip joint count differs from the skeleton's");
  PoseLimits out;
  out.translation.resize(joints);
  out.scale.resize(joints);
  for (size_t j = 0; j < joints; ++j) {
    const double rest_t = vec_norm(glm::dvec3(skeleton.rest[j].translation), false);
    const double rest_s = vec_norm(glm::dvec3(skeleton.rest[j].scale), true);
    out.translation[j] = clip ? track_limit(clip->joints[j].translation, rest_t, false) : rest_t;
    out.scale[j] = clip ? track_limit(clip->joints[j].scale, rest_s, true) : rest_s;
  }
  return out;
}

InstanceBounds pose_free_bounds(const Skeleton& skeleton, const MeshBounds& mesh, const PoseLimits& limits,
                                const glm::dmat4& instance_world) {
  const size_t joints = skeleton.joint_count();
  if (limits.translation.size() != joints || limits.scale.size() != joints) throw Error("pose limits", "joint count differs from the skeleton's");
  if (!finite(instance_world)) return unbounded();
  // Parents come before children (validate_skeleton), so one pass accumulates the chains.
  std::vector<double> reach(joints), stretch(joints);
  for (size_t j = 0; j < joints; ++j) {
    const int32_t p = skeleton.parents[j];
    if (p >= int32_t(j)) throw Error("pose limits", "joints not in parent-before-child order");
    reach[j] = p < 0 ? limits.translation[j] : reach[p] + stretch[p] * limits.translation[j];
    stretch[j] = (p < 0 ? 1.0 : stretch[p]) * limits.scale[j];
  }
  double radius = -1.0;
  for (const JointSphere& js : mesh.joints) {
    if (js.radius < 0.0f) continue;
    if (js.joint < 0 || size_t(js.joint) >= joints) throw Error("skin joint " + std::to_string(js.joint), "not in the skeleton");
    const size_t j = size_t(js.joint);
    radius = std::max(radius, reach[j] + stretch[j] * (glm::length(glm::dvec3(js.centre)) + double(js.radius)));
  }
  if (radius < 0.0) throw Error("mesh bounds", "no joint influences a vertex");
  const Sphere s{glm::dvec3(instance_world[3]), spectral_norm_bound(glm::dmat3(instance_world)) * radius};
  return finish({s.centre - glm::dvec3(s.radius), s.centre + glm::dvec3(s.radius)}, s, mesh.weight_slack);
}

Frustum make_frustum(const Camera& camera) {
  const auto fail = [](const char* problem) { return Error("camera", problem); };
  if (!finite(camera.eye) || !finite(camera.target) || !std::isfinite(camera.fov_y_deg) || !std::isfinite(camera.aspect) ||
      !std::isfinite(camera.near) || !std::isfinite(camera.far))
    throw fail("a value is not finite");
  if (!(camera.fov_y_deg > 0.0 && camera.fov_y_deg < 180.0)) throw fail("fov_y must lie in (0, 180) degrees");
  if (!(camera.aspect > 0.0)) throw fail("aspect must be positive");
  if (!(camera.near > 0.0 && camera.far > camera.near)) throw fail("clip distances need 0 < near < far");
  const glm::dvec3 view = camera.target - camera.eye;
  if (!(glm::length(view) > 0.0)) throw fail("eye and target coincide");
  // 1e308 apart: the distance overflows, and a direction from it would be NaN, not "+Y".
  if (!std::isfinite(glm::length(view))) throw fail("eye and target are too far apart (their distance is not finite)");
  const glm::dvec3 forward = glm::normalize(view);
  const glm::dvec3 side = glm::cross(forward, glm::dvec3(0.0, 1.0, 0.0));
  if (!(glm::length(side) > 1e-9)) throw fail("view direction is along +Y");
  const glm::dvec3 right = glm::normalize(side);
  const glm::dvec3 up = glm::cross(right, forward);
  const double ty = std::tan(camera.fov_y_deg * (glm::pi<double>() / 360.0));
  const double tx = ty * camera.aspect;
  // With x, y, z the point's coordinates along right, up, forward from the eye, inside is
  // |x| <= tx z, |y| <= ty z, near <= z <= far.
  const auto through_eye = [&](const glm::dvec3& n) {
    const glm::dvec3 u = glm::normalize(n);
    return Plane{u, -glm::dot(u, camera.eye)};
  };
  Frustum f;
  f.planes[0] = through_eye(right + tx * forward);
  f.planes[1] = through_eye(-right + tx * forward);
  f.planes[2] = through_eye(up + ty * forward);
  f.planes[3] = through_eye(-up + ty * forward);
  f.planes[4] = Plane{forward, -glm::dot(forward, camera.eye) - camera.near};
  f.planes[5] = Plane{-forward, glm::dot(forward, camera.eye) + camera.far};
  return f;
}

bool point_in_frustum(const Frustum& f, const glm::dvec3& p) {
  for (const Plane& plane : f.planes)
    if (!(plane.distance(p) >= 0.0)) return false;
  return true;
}

bool sphere_in_frustum(const Frustum& f, const Sphere& s) {
  for (const Plane& plane : f.planes)
    if (plane.distance(s.centre) < -s.radius) return false;
  return true;
}

bool aabb_in_frustum(const Frustum& f, const Aabb& b) {
  for (const Plane& plane : f.planes) {
    const glm::dvec3 far_corner(plane.normal.x >= 0.0 ? b.max.x : b.min.x, plane.normal.y >= 0.0 ? b.max.y : b.min.y,
                                plane.normal.z >= 0.0 ? b.max.z : b.min.z);
    if (plane.distance(far_corner) < 0.0) return false;
  }
  return true;
}

bool bounds_in_frustum(const Frustum& f, const InstanceBounds& b) {
  return b.unbounded || (sphere_in_frustum(f, b.sphere) && aabb_in_frustum(f, b.box));
}

std::vector<uint32_t> visible_instances(const Frustum& f, std::span<const InstanceBounds> bounds) {
  std::vector<uint32_t> out;
  for (size_t i = 0; i < bounds.size(); ++i)
    if (bounds_in_frustum(f, bounds[i])) out.push_back(uint32_t(i));
  return out;
}

}  // namespace vkskin::cpu
