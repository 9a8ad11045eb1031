// SPDX-License-Identifier: MIT
#include "vkskin/model/mesh.hpp"
#include "vkskin/model/text.hpp"

#include "vkskin/model/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vkskin {
namespace {

template <int N>
bool finite(const glm::vec<N, float>& v) {
  for (int i = 0; i < N; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

std::string mesh_item(const SkinnedMesh& m) { return "mesh " + quoted_name(m.name); }

void validate_morph_targets(const SkinnedMesh& mesh, const std::string& item, size_t skeleton_joint_count) {
  const size_t n = mesh.vertex_count();
  if (mesh.morph_weights.size() != mesh.morph_targets.size()) {
    throw Error(item, std::to_string(mesh.morph_weights.size()) + " default morph weights for " +
                          std::to_string(mesh.morph_targets.size()) + " morph targets");
  }
  if (mesh.morph_joint >= 0 ? size_t(mesh.morph_joint) >= skeleton_joint_count : mesh.morph_joint != -1) {
    throw Error(item, "morph joint " + std::to_string(mesh.morph_joint) + " out of range [0, " +
                          std::to_string(skeleton_joint_count) + ")");
  }
  for (size_t k = 0; k < mesh.morph_targets.size(); ++k) {
    const MorphTarget& t = mesh.morph_targets[k];
    const std::string target = item + ": morph target " + std::to_string(k);
    if (!std::isfinite(mesh.morph_weights[k])) throw Error(target, "default weight is not finite");
    const size_t m = t.vertices.size();
    if (t.positions.size() != m || (!t.normals.empty() && t.normals.size() != m) ||
        (!t.tangents.empty() && t.tangents.size() != m)) {
      throw Error(target, "delta arrays do not match its " + std::to_string(m) + " vertices");
    }
    if (!t.normals.empty() && mesh.normals.empty()) throw Error(target, "has normal deltas but the mesh has no normals");
    if (!t.tangents.empty() && mesh.tangents.empty()) throw Error(target, "has tangent deltas but the mesh has no tangents");
    for (size_t e = 0; e < m; ++e) {
      if (t.vertices[e] >= n || (e > 0 && t.vertices[e] <= t.vertices[e - 1])) {
        throw Error(target, "vertex " + std::to_string(t.vertices[e]) + " at " + std::to_string(e) +
                                " is out of range or not ascending");
      }
      if (!finite(t.positions[e]) || (!t.normals.empty() && !finite(t.normals[e])) ||
          (!t.tangents.empty() && !finite(t.tangents[e]))) {
        throw Error(target + ": vertex " + std::to_string(t.vertices[e]), "delta is not finite");
      }
    }
  }
}

}  // namespace

MeshValidation validate_mesh(SkinnedMesh& mesh, size_t skeleton_joint_count) {
  const std::string item = mesh_item(mesh);
  const size_t n = mesh.vertex_count();
  const size_t k = mesh.influences_per_vertex;
  if (mesh.skin_joints.empty()) throw Error(item, "skin has no joints");
  if (n > 0 && k == 0) throw Error(item, "vertices have no joint influences");
  if (!mesh.normals.empty() && mesh.normals.size() != n) {
    throw Error(item, std::to_string(mesh.normals.size()) + " normals for " + std::to_string(n) + " vertices");
  }
  if (!mesh.tangents.empty() && mesh.tangents.size() != n) {
    throw Error(item, std::to_string(mesh.tangents.size()) + " tangents for " + std::to_string(n) + " vertices");
  }
  if (mesh.joint_indices.size() != n * k || mesh.weights.size() != n * k) {
    throw Error(item, "influence arrays hold " + std::to_string(mesh.joint_indices.size()) + " joints and " +
                          std::to_string(mesh.weights.size()) + " weights, expected " + std::to_string(n * k));
  }
  for (size_t i = 0; i < mesh.indices.size(); ++i) {
    if (mesh.indices[i] >= n) {
      throw Error(item + ": index " + std::to_string(i), "vertex " + std::to_string(mesh.indices[i]) +
                                                             " out of range [0, " + std::to_string(n) + ")");
    }
  }
  if (mesh.inverse_bind.empty()) mesh.inverse_bind.assign(mesh.skin_joints.size(), glm::mat4(1.0f));
  if (mesh.inverse_bind.size() != mesh.skin_joints.size()) {
    throw Error(item, std::to_string(mesh.inverse_bind.size()) + " inverse bind matrices for " +
                          std::to_string(mesh.skin_joints.size()) + " skin joints");
  }
  for (size_t s = 0; s < mesh.skin_joints.size(); ++s) {
    const int32_t joint = mesh.skin_joints[s];
    if (joint < 0 || size_t(joint) >= skeleton_joint_count) {
      throw Error(item + ": skin joint " + std::to_string(s),
                  "skeleton joint " + std::to_string(joint) + " out of range [0, " +
                      std::to_string(skeleton_joint_count) + ")");
    }
    for (int c = 0; c < 4; ++c) {
      if (!finite(mesh.inverse_bind[s][c])) {
        throw Error(item + ": skin joint " + std::to_string(s), "inverse bind matrix is not finite");
      }
    }
  }

  validate_morph_targets(mesh, item, skeleton_joint_count);

  MeshValidation result;
  for (size_t v = 0; v < n; ++v) {
    const std::string vertex = item + ": vertex " + std::to_string(v);
    if (!finite(mesh.positions[v])) throw Error(vertex, "position is not finite");
    if (!mesh.normals.empty() && !finite(mesh.normals[v])) throw Error(vertex, "normal is not finite");
    if (!mesh.tangents.empty() && !finite(mesh.tangents[v])) throw Error(vertex, "tangent is not finite");
    double sum = 0.0;
    for (size_t i = v * k; i < (v + 1) * k; ++i) {
      const float w = mesh.weights[i];
      if (!std::isfinite(w) || w < 0.0f) {
        throw Error(vertex, "weight " + std::to_string(i - v * k) + " is " + std::to_string(w) +
                                " (must be finite and >= 0)");
      }
      if (mesh.joint_indices[i] >= mesh.skin_joints.size()) {
        throw Error(vertex, "joint index " + std::to_string(mesh.joint_indices[i]) + " out of range [0, " +
                                std::to_string(mesh.skin_joints.size()) + ")");
      }
      sum += w;
    }
    // SPEC 3: weights divided by their sum (in double, rounded once), so that skinning commutes
    // with moving the character; a zero sum takes weight 1 on its first listed joint (three.js).
    if (!(sum > 0.0)) {
      for (size_t i = v * k; i < (v + 1) * k; ++i) mesh.weights[i] = i == v * k ? 1.0f : 0.0f;
      ++result.zero_weight_vertices;
      continue;
    }
    if (std::abs(sum - 1.0) > 1e-3) ++result.renormalized_vertices;
    for (size_t i = v * k; i < (v + 1) * k; ++i) mesh.weights[i] = float(double(mesh.weights[i]) / sum);
  }
  return result;
}

size_t SkinnedMesh::morph_entries() const {
  size_t n = 0;
  for (const MorphTarget& t : morph_targets) n += t.vertices.size();
  return n;
}

void remap_mesh(SkinnedMesh& mesh, const std::vector<int32_t>& old_to_new) {
  if (mesh.morph_joint >= 0) {
    if (size_t(mesh.morph_joint) >= old_to_new.size()) {
      throw Error(mesh_item(mesh), "morph joint " + std::to_string(mesh.morph_joint) + " out of range for the joint remap");
    }
    mesh.morph_joint = old_to_new[size_t(mesh.morph_joint)];
  }
  for (int32_t& joint : mesh.skin_joints) {
    if (joint < 0 || size_t(joint) >= old_to_new.size()) {
      throw Error(mesh_item(mesh), "skin joint " + std::to_string(joint) + " out of range for the joint remap");
    }
    joint = old_to_new[joint];
  }
}

double bbox_diagonal(const SkinnedMesh& mesh) {
  if (mesh.positions.empty()) return 0.0;
  glm::dvec3 lo(std::numeric_limits<double>::max());
  glm::dvec3 hi(-std::numeric_limits<double>::max());
  for (const glm::vec3& p : mesh.positions) {
    lo = glm::min(lo, glm::dvec3(p));
    hi = glm::max(hi, glm::dvec3(p));
  }
  return glm::length(hi - lo);
}

}  // namespace vkskin
