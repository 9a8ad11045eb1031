// SPDX-License-Identifier: MIT
#include "vkskin/model/bounds.hpp"
#include "vkskin/model/text.hpp"

#include "vkskin/model/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>

namespace vkskin {
namespace {

// The float nearest above x (never below): stored radii must not shrink in rounding.
float round_up(double x) {
  float f = float(x);
  if (double(f) < x) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

}  // namespace

MeshBounds compute_mesh_bounds(const SkinnedMesh& mesh) {
  const std::string item = "mesh " + quoted_name(mesh.name);
  const size_t n = mesh.vertex_count();
  const size_t slots = mesh.influences_per_vertex;
  const size_t joints = mesh.skin_joints.size();
  if (mesh.joint_indices.size() != n * slots || mesh.weights.size() != n * slots)
    throw Error(item, "influence arrays do not match the vertex count");
  if (mesh.inverse_bind.size() != joints) throw Error(item, "inverse bind count differs from the joint count");

  // Pass 1: per joint the box of its joint-space points, whose midpoint becomes the centre.
  const glm::dvec3 inf(std::numeric_limits<double>::infinity());
  std::vector<glm::dvec3> lo(joints, inf), hi(joints, -inf);
  std::vector<glm::dmat4> inverse_bind(joints);
  for (size_t k = 0; k < joints; ++k) inverse_bind[k] = glm::dmat4(mesh.inverse_bind[k]);
  MeshBounds out;
  out.pivot_weight.assign(joints, -1.0f);
  double slack = 0.0, bind_radius = 0.0;
  std::set<std::pair<uint32_t, uint32_t>> pairs;
  for (size_t v = 0; v < n; ++v) {
    const glm::dvec4 p(glm::dvec3(mesh.positions[v]), 1.0);
    bind_radius = std::max(bind_radius, glm::length(glm::dvec3(p)));
    double sum = 0.0;
    int64_t pivot = -1;
    for (size_t i = v * slots; i < (v + 1) * slots; ++i) {
      const double w = mesh.weights[i];
      sum += w;
      if (!(w > 0.0)) continue;
      const uint32_t k = mesh.joint_indices[i];
      if (k >= joints) throw Error(item + " vertex " + std::to_string(v), "joint index out of range");
      const glm::dvec3 u(inverse_bind[k] * p);
      lo[k] = glm::min(lo[k], u);
      hi[k] = glm::max(hi[k], u);
      if (pivot < 0) {
        pivot = k;
        float& least = out.pivot_weight[k];
        least = least < 0.0f ? mesh.weights[i] : std::min(least, mesh.weights[i]);
      } else if (uint32_t(pivot) != k) {
        pairs.emplace(uint32_t(pivot), k);
      }
    }
    slack = std::max(slack, std::abs(sum - 1.0));
  }
  // Pass 2: the radius about the centre as stored in float.
  out.joints.resize(joints);
  std::vector<double> radius(joints, -1.0);
  for (size_t k = 0; k < joints; ++k) {
    out.joints[k].joint = mesh.skin_joints[k];
    if (lo[k].x <= hi[k].x) out.joints[k].centre = glm::vec3((lo[k] + hi[k]) * 0.5);
  }
  for (size_t v = 0; v < n; ++v) {
    const glm::dvec4 p(glm::dvec3(mesh.positions[v]), 1.0);
    for (size_t i = v * slots; i < (v + 1) * slots; ++i) {
      if (!(mesh.weights[i] > 0.0f)) continue;
      const uint32_t k = mesh.joint_indices[i];
      const glm::dvec3 u(inverse_bind[k] * p);
      radius[k] = std::max(radius[k], glm::length(u - glm::dvec3(out.joints[k].centre)));
    }
  }
  for (size_t k = 0; k < joints; ++k) {
    if (radius[k] >= 0.0) out.joints[k].radius = round_up(radius[k]);
    if (!std::isfinite(out.joints[k].radius)) throw Error(item + " skin joint " + std::to_string(k), "bounds overflow float");
  }
  out.weight_slack = round_up(slack);
  out.bind_radius = round_up(bind_radius);
  out.pivot_pairs.assign(pairs.begin(), pairs.end());
  return out;
}

}  // namespace vkskin
