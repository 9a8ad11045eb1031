// SPDX-License-Identifier: MIT
#include "vkskin/gpu/conformance.hpp"

#include "vkskin/cpu/layers.hpp"
#include "vkskin/cpu/reference.hpp"
#include "vkskin/model/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace vkskin::gpu {

void QuantityError::add(double error, double tolerance, uint32_t instance, uint32_t item) {
  ++count;
  double ratio;
  if (!std::isfinite(error) || !std::isfinite(tolerance)) {
    ++non_finite;
    error = INFINITY;
    ratio = INFINITY;
  } else if (tolerance > 0.0) {
    ratio = error / tolerance;
  } else {
    ratio = error > 0.0 ? INFINITY : 0.0;
  }
  sum += error;
  mean = sum / double(count);
  if (error > max) max = error;
  if (ratio > worst_ratio || worst_instance == UINT32_MAX) {
    worst_ratio = ratio;
    worst_error = error;
    worst_tolerance = tolerance;
    worst_instance = instance;
    worst_item = item;
  }
}

double component_error(double reference, double result) {
  if (!std::isfinite(reference) || !std::isfinite(result)) return INFINITY;
  return std::abs(reference - result);
}

double matrix_error(const glm::dmat4& reference, const glm::dmat4& result) {
  double e = 0.0;
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) e = std::max(e, component_error(reference[c][r], result[c][r]));
  }
  return e;
}

double vector_error(const glm::dvec3& reference, const glm::dvec3& result) {
  double e = 0.0;
  for (int c = 0; c < 3; ++c) e = std::max(e, component_error(reference[c], result[c]));
  return e;
}

double joint_tolerance(std::span<const glm::dmat4> reference_world) {
  double largest = 0.0;
  for (const glm::dmat4& m : reference_world) {
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(m[3][c])) return NAN;
      largest = std::max(largest, std::abs(m[3][c]));
    }
  }
  return 1e-5 * (1.0 + largest);
}

double position_tolerance(const SkinnedMesh& mesh) { return 2e-5 * std::max(bbox_diagonal(mesh), 1e-30); }

void compare_joints(QuantityError& q, std::span<const glm::dmat4> reference, std::span<const glm::dmat4> result,
                    uint32_t instance) {
  const double tolerance = joint_tolerance(reference);
  const size_t n = std::max(reference.size(), result.size());
  for (size_t k = 0; k < n; ++k) {
    const double e = k < reference.size() && k < result.size() ? matrix_error(reference[k], result[k]) : INFINITY;
    q.add(e, tolerance, instance, uint32_t(k));
  }
}

void compare_vectors(QuantityError& q, std::span<const glm::dvec3> reference, std::span<const glm::dvec3> result,
                     double tolerance, uint32_t instance) {
  const size_t n = std::max(reference.size(), result.size());
  for (size_t k = 0; k < n; ++k) {
    const double e = k < reference.size() && k < result.size() ? vector_error(reference[k], result[k]) : INFINITY;
    q.add(e, tolerance, instance, uint32_t(k));
  }
}

void compare_positions(QuantityError& q, std::span<const glm::dvec3> reference, std::span<const glm::dvec3> result,
                       double tolerance, uint32_t instance) {
  const size_t n = std::max(reference.size(), result.size());
  for (size_t k = 0; k < n; ++k) {
    if (k >= reference.size() || k >= result.size()) {
      q.add(INFINITY, tolerance, instance, uint32_t(k));
      continue;
    }
    q.add(vector_error(reference[k], result[k]), tolerance + kFarPositionTolerance * glm::length(reference[k]), instance,
          uint32_t(k));
  }
}

std::string describe_max_mean(const QuantityError& q) {
  char buf[160];
  if (!q.finite()) {
    std::snprintf(buf, sizeof buf, "not finite (%llu of %llu items with NaN or Inf)",
                  static_cast<unsigned long long>(q.non_finite), static_cast<unsigned long long>(q.count));
  } else {
    std::snprintf(buf, sizeof buf, "max %.3g mean %.3g", q.max, q.mean);
  }
  return buf;
}

namespace {

std::string line(const char* name, const QuantityError& q, const char* item) {
  if (q.count == 0) return std::string(name) + ": not compared\n";
  char buf[320];
  if (!q.finite()) {
    std::snprintf(buf, sizeof(buf), "%s: %s; first at instance %u %s %u FAIL\n", name, describe_max_mean(q).c_str(),
                  q.worst_instance, item, q.worst_item);
  } else {
    std::snprintf(buf, sizeof(buf),
                  "%s: %s over %llu; worst instance %u %s %u: error %.3g, tolerance %.3g (%.2f of it) %s\n", name,
                  describe_max_mean(q).c_str(), static_cast<unsigned long long>(q.count), q.worst_instance, item,
                  q.worst_item, q.worst_error, q.worst_tolerance, q.worst_ratio, q.pass() ? "PASS" : "FAIL");
  }
  return buf;
}

std::vector<glm::dvec3> widen(const std::vector<glm::vec3>& v) { return {v.begin(), v.end()}; }

}  // namespace

std::string ConformanceReport::format() const {
  if (!status.ok()) return "GPU frame failed: " + describe(status) + "\n";
  return line("joint world", joints, "joint") + line("positions", positions, "vertex") +
         line("normals", normals, "vertex") + line("tangents", tangents, "vertex");
}

cpu::LocalPose reference_local_pose(const Evaluator& evaluator, const Instance& inst, std::span<const Layer> layers) {
  const Skeleton& skeleton = evaluator.skeleton(inst.skeleton);
  if (inst.layer_count == 0) {
    const Clip* clip = inst.clip == kNoClip ? nullptr : &evaluator.clip(inst.clip);
    const double t = clip ? double(clip_local_time(inst, clip->duration)) : 0.0;
    return cpu::sample_clip(skeleton, clip, t, inst.wrap);
  }
  if (inst.layer_first > layers.size() || inst.layer_count > layers.size() - inst.layer_first) {
    throw Error("instance layers", "outside the layer span");
  }
  // The stack over local lists of the clips, masks and references it uses.
  std::vector<Clip> clips;
  std::vector<ClipId> clip_ids;
  std::vector<JointMask> masks;
  auto local_clip = [&](ClipId id) {
    for (uint32_t k = 0; k < clip_ids.size(); ++k) {
      if (clip_ids[k] == id) return ClipId(k);
    }
    clips.push_back(evaluator.clip(id));
    clip_ids.push_back(id);
    return ClipId(uint32_t(clips.size() - 1));
  };
  LayerStack stack;
  for (uint32_t k = inst.layer_first; k < inst.layer_first + inst.layer_count; ++k) {
    const Layer& g = layers[k];
    Layer c;
    c.clip = local_clip(g.clip);
    c.time = double(clip_local_time(float(g.time), float(g.speed), g.wrap, evaluator.clip(g.clip).duration));
    c.speed = 1.0;
    c.wrap = g.wrap;
    c.weight = double(float(g.weight));
    c.mode = g.mode;
    if (g.mask != kNoMask) {
      masks.push_back(evaluator.mask(g.mask));
      c.mask = MaskId(uint32_t(masks.size() - 1));
    }
    if (g.reference != kNoReference) {
      const LayerReference r = evaluator.reference(g.reference);
      stack.references.push_back({local_clip(r.clip), r.time});
      c.reference = ReferenceId(uint32_t(stack.references.size() - 1));
    }
    stack.layers.push_back(c);
  }
  return cpu::sample_layer_stack(skeleton, clips, masks, stack);
}

ConformanceReport run_conformance(Evaluator& evaluator, std::span<const Instance> instances,
                                  const ConformanceOptions& options) {
  return run_conformance(evaluator, instances, {}, options);
}

ConformanceReport run_conformance(Evaluator& evaluator, std::span<const Instance> instances,
                                  std::span<const Layer> layers, const ConformanceOptions& options) {
  ConformanceReport report;
  report.status = evaluator.evaluate(instances, layers, options.frame);
  if (!report.status.ok()) return report;
  const uint32_t stride = std::max<uint32_t>(1, options.instance_stride);
  for (uint32_t i = 0; i < instances.size(); i += stride) {
    const Instance& inst = instances[i];
    const Skeleton& skeleton = evaluator.skeleton(inst.skeleton);
    const cpu::LocalPose pose = reference_local_pose(evaluator, inst, layers);
    const std::vector<glm::dmat4> world = cpu::compose(skeleton, pose, glm::dmat4(inst.world));

    // The GPU reports joints in caller order, the reference in its validated order.
    const std::vector<glm::mat4> gpu_world = evaluator.joint_world(i);
    const std::vector<int32_t>& old_to_new = evaluator.joint_order(inst.skeleton);
    std::vector<glm::dmat4> reference(gpu_world.size()), result(gpu_world.size());
    for (size_t old = 0; old < gpu_world.size(); ++old) {
      reference[old] = world[old_to_new[old]];
      result[old] = glm::dmat4(gpu_world[old]);
    }
    // The tolerance scales with the whole reference pose, whatever order it is in.
    compare_joints(report.joints, reference, result, i);

    if (options.frame.skin_vertices && inst.mesh != kNoMesh) {
      const SkinnedMesh& mesh = evaluator.mesh(inst.mesh);
      const std::vector<glm::dmat4> jm = cpu::skinning_matrices(mesh, world);
      const cpu::SkinnedVertices ref = options.frame.skinning == SkinningMethod::DualQuaternion
                                           ? cpu::skin_dual_quaternion(mesh, jm)
                                           : cpu::skin_linear_blend(mesh, jm);
      const SkinnedOutput gpu = evaluator.skinned_vertices(i);
      compare_positions(report.positions, ref.positions, widen(gpu.positions), position_tolerance(mesh), i);
      if (!ref.normals.empty()) compare_vectors(report.normals, ref.normals, widen(gpu.normals), kNormalTolerance, i);
      if (!ref.tangents.empty()) {
        std::vector<glm::dvec3> tangents;
        for (const glm::vec4& t4 : gpu.tangents) tangents.emplace_back(t4.x, t4.y, t4.z);
        compare_vectors(report.tangents, ref.tangents, tangents, kNormalTolerance, i);
      }
    }
    ++report.instances_checked;
  }
  return report;
}

}  // namespace vkskin::gpu
