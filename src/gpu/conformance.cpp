#include "gpu/conformance.hpp"

#include "cpu/reference.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace vkskin::gpu {
namespace {

struct Accumulator {
  QuantityError& q;
  double sum = 0.0;
  void add(double error, double tolerance, uint32_t instance, uint32_t item) {
    if (!std::isfinite(error)) error = INFINITY;
    ++q.count;
    sum += error;
    q.max = std::max(q.max, error);
    const double ratio = error / tolerance;
    if (ratio > q.worst_ratio || q.worst_instance == UINT32_MAX) {
      q.worst_ratio = ratio;
      q.worst_error = error;
      q.worst_tolerance = tolerance;
      q.worst_instance = instance;
      q.worst_item = item;
    }
  }
  void finish() { q.mean = q.count ? sum / double(q.count) : 0.0; }
};

void compare_vectors(Accumulator& acc, const std::vector<glm::dvec3>& ref, const float* gpu, size_t stride,
                     double tolerance, uint32_t instance) {
  for (size_t v = 0; v < ref.size(); ++v) {
    for (int c = 0; c < 3; ++c) acc.add(std::abs(ref[v][c] - double(gpu[v * stride + c])), tolerance, instance, uint32_t(v));
  }
}

std::string line(const char* name, const QuantityError& q, const char* item) {
  if (q.count == 0) return std::string(name) + ": not compared\n";
  char buf[320];
  std::snprintf(buf, sizeof(buf),
                "%s: max %.3g mean %.3g over %llu; worst instance %u %s %u: error %.3g, tolerance %.3g (%.2f of it) %s\n",
                name, q.max, q.mean, static_cast<unsigned long long>(q.count), q.worst_instance, item, q.worst_item,
                q.worst_error, q.worst_tolerance, q.worst_ratio, q.pass() ? "PASS" : "FAIL");
  return buf;
}

}  // namespace

std::string ConformanceReport::format() const {
  if (!status.ok()) return "GPU frame failed: " + describe(status) + "\n";
  return line("joint world", joints, "joint") + line("positions", positions, "vertex") +
         line("normals", normals, "vertex") + line("tangents", tangents, "vertex");
}

ConformanceReport run_conformance(Evaluator& evaluator, std::span<const Instance> instances,
                                  const ConformanceOptions& options) {
  ConformanceReport report;
  report.status = evaluator.evaluate(instances, options.frame);
  if (!report.status.ok()) return report;
  Accumulator joints{report.joints}, positions{report.positions}, normals{report.normals}, tangents{report.tangents};
  const uint32_t stride = std::max<uint32_t>(1, options.instance_stride);
  for (uint32_t i = 0; i < instances.size(); i += stride) {
    const Instance& inst = instances[i];
    const Skeleton& skeleton = evaluator.skeleton(inst.skeleton);
    const Clip* clip = inst.clip == kNoClip ? nullptr : &evaluator.clip(inst.clip);
    const double t = clip ? double(clip_local_time(inst, clip->duration)) : 0.0;
    const cpu::LocalPose pose = cpu::sample_clip(skeleton, clip, t, inst.wrap);
    const std::vector<glm::dmat4> world = cpu::compose(skeleton, pose, glm::dmat4(inst.world));

    double largest = 0.0;
    for (const glm::dmat4& m : world) {
      for (int c = 0; c < 3; ++c) largest = std::max(largest, std::abs(m[3][c]));
    }
    const double joint_tol = 1e-5 * (1.0 + largest);
    const std::vector<glm::mat4> gpu_world = evaluator.joint_world(i);  // caller order
    const std::vector<int32_t>& old_to_new = evaluator.joint_order(inst.skeleton);
    for (size_t old = 0; old < gpu_world.size(); ++old) {
      const glm::dmat4& ref = world[old_to_new[old]];
      double e = 0.0;
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) e = std::max(e, std::abs(ref[c][r] - double(gpu_world[old][c][r])));
      joints.add(e, joint_tol, i, uint32_t(old));
    }

    if (options.frame.skin_vertices && inst.mesh != kNoMesh) {
      const SkinnedMesh& mesh = evaluator.mesh(inst.mesh);
      const std::vector<glm::dmat4> jm = cpu::skinning_matrices(mesh, world);
      const cpu::SkinnedVertices ref = options.frame.skinning == SkinningMethod::DualQuaternion
                                           ? cpu::skin_dual_quaternion(mesh, jm)
                                           : cpu::skin_linear_blend(mesh, jm);
      const SkinnedOutput gpu = evaluator.skinned_vertices(i);
      const double pos_tol = 2e-5 * std::max(bbox_diagonal(mesh), 1e-30);
      compare_vectors(positions, ref.positions, &gpu.positions.data()->x, 3, pos_tol, i);
      if (!ref.normals.empty()) compare_vectors(normals, ref.normals, &gpu.normals.data()->x, 3, 1e-4, i);
      if (!ref.tangents.empty()) compare_vectors(tangents, ref.tangents, &gpu.tangents.data()->x, 4, 1e-4, i);
    }
    ++report.instances_checked;
  }
  joints.finish();
  positions.finish();
  normals.finish();
  tangents.finish();
  return report;
}

}  // namespace vkskin::gpu
