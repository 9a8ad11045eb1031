// SPDX-License-Identifier: MIT
#include "app/ik_random.hpp"

#include "vkskin/cpu/ik.hpp"
#include "vkskin/gpu/conformance.hpp"
#include "vkskin/math/quat.hpp"
#include "vkskin/math/rotation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <span>

namespace vkskin::app {
namespace {

// The corrections a request makes (two_bone: start and mid; aim: the joint, mid identity).
struct Corrections {
  glm::dquat top{1.0, 0.0, 0.0, 0.0};
  glm::dquat mid{1.0, 0.0, 0.0, 0.0};
};

Corrections solve(const IkRequest& r, const std::vector<glm::dmat4>& world) {
  if (r.type == IkType::TwoBone) {
    const cpu::TwoBoneCorrection c = cpu::solve_two_bone(r, world[r.start], world[r.mid], world[r.end]);
    return {c.start, c.mid};
  }
  return {cpu::solve_aim(r, world[r.joint]).joint, glm::dquat(1.0, 0.0, 0.0, 0.0)};
}

// The largest origin on the joint's path from the root: what its float origin is rounded against.
double path_scale(const Skeleton& sk, const std::vector<glm::dmat4>& world, uint32_t joint) {
  double largest = 0.0;
  for (int32_t j = int32_t(joint); j >= 0; j = sk.parents[size_t(j)]) {
    largest = std::max(largest, glm::length(glm::dvec3(world[size_t(j)][3])));
  }
  return largest;
}

glm::dmat4 turned(const glm::dmat4& m, int axis, double angle) { return m * glm::dmat4(axis_rotation_matrix(axis, angle)); }

// The corrections' change (rad, root-sum-square over the rounding directions) under the pose's
// float rounding: the chain moved as a whole against the target by its path's rounding (the
// errors of the joints above it, which start, mid and end share), each input origin alone by the
// rounding of its own stored value, each input 3x3 turned by its rounding; and under the solve's
// rounding of the request's own directions (pole, mid_axis, forward, up), each turned by
// kPoseRotationUlps: a float cross product of nearly parallel vectors keeps their angle only to
// that (up nearly opposite forward left the Fox's seed 38 at 0.64x where the pose predicted 0.04).
double rounding_turn(const io::Asset& asset, const std::vector<glm::dmat4>& world, const IkRequest& r) {
  const Corrections base = solve(r, world);
  const bool two_bone = r.type == IkType::TwoBone;
  const std::vector<uint32_t> inputs = two_bone ? std::vector<uint32_t>{r.start, r.mid, r.end} : std::vector<uint32_t>{r.joint};
  const double chain = two_bone ? glm::length(glm::dvec3(world[r.mid][3] - world[r.start][3])) +
                                      glm::length(glm::dvec3(world[r.end][3] - world[r.mid][3]))
                                : 0.0;
  const double shared = kPosePositionUlps * kUnitRoundoff * std::max(path_scale(asset.skeleton, world, inputs[0]), chain);
  const double angle = kPoseRotationUlps * kUnitRoundoff;
  std::vector<glm::dmat4> moved = world;
  IkRequest moved_request = r;
  double sum = 0.0;
  // One rounding direction: the larger change of the two signs, squared into the sum.
  const auto add = [&](auto&& move) {
    double worst = 0.0;
    for (double sign : {-1.0, 1.0}) {
      moved = world;
      moved_request = r;
      move(sign);
      const Corrections c = solve(moved_request, moved);
      worst = std::max(worst, quat_rotation_angle_between(c.top, base.top) + quat_rotation_angle_between(c.mid, base.mid));
    }
    sum += worst * worst;
  };
  std::vector<glm::dvec3 IkRequest::*> directions = {&IkRequest::pole};
  if (two_bone) {
    directions.push_back(&IkRequest::mid_axis);
  } else {
    directions.insert(directions.end(), {&IkRequest::forward, &IkRequest::up});
  }
  for (int axis = 0; axis < 3; ++axis) {
    add([&](double sign) {
      for (uint32_t j : inputs) moved[j][3][axis] += sign * shared;
    });
    for (uint32_t j : inputs) {
      const double own = kUnitRoundoff * std::max(glm::length(glm::dvec3(world[j][3])), chain);
      add([&](double sign) { moved[j][3][axis] += sign * own; });
      add([&](double sign) { moved[j] = turned(world[j], axis, sign * angle); });
    }
    for (glm::dvec3 IkRequest::*v : directions) {
      add([&](double sign) { moved_request.*v = glm::dvec3(turned(glm::dmat4(1.0), axis, sign * angle) * glm::dvec4(r.*v, 0.0)); });
    }
  }
  return std::sqrt(sum);
}

}  // namespace

IkRequest float_request(IkRequest r) {
  const auto f = [](glm::dvec3 v) { return glm::dvec3(glm::vec3(v)); };
  r.target = f(r.target);
  r.pole = f(r.pole);
  r.mid_axis = f(r.mid_axis);
  r.forward = f(r.forward);
  r.up = f(r.up);
  r.offset = f(r.offset);
  r.weight = double(float(r.weight));
  r.soften = double(float(r.soften));
  return r;
}

double ik_condition(const io::Asset& asset, const std::vector<glm::dmat4>& world, const IkRequest& request) {
  const Corrections c = solve(request, world);
  // An identity correction leaves the pose bit for bit: nothing to round.
  const glm::dquat identity(1.0, 0.0, 0.0, 0.0);
  if (c.top == identity && c.mid == identity) return 0.0;
  const double turn = std::hypot(rounding_turn(asset, world, request), kSolveRotationUlps * kUnitRoundoff);
  if (std::isnan(turn)) return INFINITY;
  const Skeleton& sk = asset.skeleton;
  const uint32_t top = ik_top_joint(request);
  const glm::dvec3 origin(world[top][3]);
  std::vector<bool> inside(sk.joint_count(), false);
  // Joints: a turn of the subtree moves each origin by turn x its distance and each 3x3 element by
  // turn x the joint's scale (SPEC 6's joint tolerance holds for both).
  double lever = 0.0;
  for (uint32_t j = top; j < sk.joint_count(); ++j) {
    if (j != top && (sk.parents[j] < 0 || !inside[size_t(sk.parents[j])])) continue;
    inside[j] = true;
    lever = std::max(lever, glm::length(glm::dvec3(world[j][3]) - origin));
    for (int c = 0; c < 3; ++c) lever = std::max(lever, glm::length(glm::dvec3(world[j][c])));
  }
  double ratio = turn * lever / gpu::joint_tolerance(world);
  // Skinned vertices: moved by turn x their distance from the turned joint, per influence weight;
  // normals by the turn itself.
  for (const SkinnedMesh& mesh : asset.meshes) {
    const double tolerance = gpu::position_tolerance(mesh);
    bool touched = false;
    for (size_t v = 0; v < mesh.vertex_count(); ++v) {
      double vertex_lever = 0.0;
      for (uint32_t k = 0; k < mesh.influences_per_vertex; ++k) {
        const size_t slot = v * mesh.influences_per_vertex + k;
        const float w = mesh.weights[slot];
        const int32_t joint = mesh.skin_joints[mesh.joint_indices[slot]];
        if (!(w > 0.0f) || joint < 0 || !inside[size_t(joint)]) continue;
        const glm::dvec3 p(world[size_t(joint)] * glm::dmat4(mesh.inverse_bind[mesh.joint_indices[slot]]) *
                           glm::dvec4(glm::dvec3(mesh.positions[v]), 1.0));
        vertex_lever += double(w) * glm::length(p - origin);
        touched = true;
      }
      ratio = std::max(ratio, turn * vertex_lever / tolerance);
    }
    if (touched && !mesh.normals.empty()) ratio = std::max(ratio, turn / gpu::kNormalTolerance);
  }
  return ratio;
}

std::vector<IkRequest> random_ik_requests(const io::Asset& asset, const cpu::LocalPose& pose,
                                          const std::vector<glm::dmat4>& world, std::mt19937& rng) {
  auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  auto unit = [&] {
    glm::dvec3 v;
    do v = glm::dvec3(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
    while (glm::length(v) < 0.1 || glm::length(v) > 1.0);
    return glm::normalize(v);
  };
  const Skeleton& sk = asset.skeleton;
  std::vector<uint32_t> chains;  // end joints of chains
  for (uint32_t j = 0; j < sk.joint_count(); ++j) {
    const int32_t p = sk.parents[j];
    if (p < 0 || sk.parents[size_t(p)] < 0) continue;
    const uint32_t g = uint32_t(sk.parents[size_t(p)]);
    const double l1 = glm::length(glm::dvec3(world[p][3] - world[g][3]));
    const double l2 = glm::length(glm::dvec3(world[j][3] - world[p][3]));
    if (l1 > 1e-6 && l2 > 1e-6) chains.push_back(j);
  }
  // The pose each request is drawn on: the one the requests before it leave.
  cpu::LocalPose corrected_pose = pose;
  std::vector<glm::dmat4> corrected = world;
  const auto draw = [&] {
    IkRequest r;
    r.pole = unit();
    r.weight = uniform(0, 1) < 0.6 ? 1.0 : uniform(0.0, 1.0);
    r.twist = uniform(0, 1) < 0.5 ? 0.0 : uniform(-3.0, 3.0);
    if (!chains.empty() && uniform(0, 1) < 0.7) {
      r.type = IkType::TwoBone;
      r.end = chains[std::uniform_int_distribution<size_t>(0, chains.size() - 1)(rng)];
      r.mid = uint32_t(sk.parents[r.end]);
      r.start = uint32_t(sk.parents[r.mid]);
      const glm::dvec3 s(corrected[r.start][3]);
      const double l1 = glm::length(glm::dvec3(corrected[r.mid][3]) - s);
      const double l2 = glm::length(glm::dvec3(corrected[r.end][3]) - glm::dvec3(corrected[r.mid][3]));
      r.soften = uniform(0, 1) < 0.5 ? 1.0 : uniform(0.5, 1.0);
      const double lo = std::abs(l1 - l2) + 0.05 * (l1 + l2), hi = 0.95 * r.soften * (l1 + l2);
      const double d = uniform(0, 1) < 0.6 && lo < hi ? uniform(lo, hi) : uniform(1.1, 1.6) * (l1 + l2);
      r.target = s + unit() * d;
      r.has_mid_axis = true;
      r.mid_axis = unit();
    } else {
      r.type = IkType::Aim;
      r.joint = uint32_t(std::uniform_int_distribution<size_t>(0, sk.joint_count() - 1)(rng));
      const glm::dvec3 at(corrected[r.joint][3]);
      const double reach = 1.0 + glm::length(at);
      r.target = at + unit() * reach * uniform(0.2, 1.0);
      r.forward = unit();
      r.up = unit();
      if (uniform(0, 1) < 0.5) r.offset = unit() * reach * 0.01;
    }
    return float_request(r);
  };
  std::vector<IkRequest> out;
  const size_t count = 1 + std::uniform_int_distribution<size_t>(0, 3)(rng);
  for (size_t k = 0; k < count; ++k) {
    for (int attempt = 0; attempt < 32; ++attempt) {
      const IkRequest r = draw();
      if (!(ik_condition(asset, corrected, r) <= kIkConditionLimit)) continue;
      out.push_back(r);
      cpu::apply_ik(sk, corrected_pose, corrected, std::span<const IkRequest>(&out.back(), 1));
      break;
    }
  }
  return out;
}

}  // namespace vkskin::app
