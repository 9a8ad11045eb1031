// SPDX-License-Identifier: MIT
#include "app/workload_w6.hpp"

#include "vkskin/model/w1.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace vkskin::app {

SkinnedMesh w6_mesh(const SkinnedMesh& w1_mesh) {
  SkinnedMesh mesh = w1_mesh;
  std::mt19937 rng(14);
  std::uniform_real_distribution<float> delta(-0.05f, 0.05f);
  const uint32_t n = uint32_t(mesh.vertex_count());
  std::vector<uint32_t> all(n);
  for (uint32_t v = 0; v < n; ++v) all[v] = v;
  mesh.morph_targets.clear();
  for (uint32_t k = 0; k < kW6Targets; ++k) {
    std::shuffle(all.begin(), all.end(), rng);
    MorphTarget t;
    t.vertices.assign(all.begin(), all.begin() + n / 10);
    std::sort(t.vertices.begin(), t.vertices.end());
    for (size_t e = 0; e < t.vertices.size(); ++e) {
      t.positions.emplace_back(delta(rng), delta(rng), delta(rng));
      if (!mesh.normals.empty()) t.normals.emplace_back(delta(rng), delta(rng), delta(rng));
      if (!mesh.tangents.empty()) t.tangents.emplace_back(delta(rng), delta(rng), delta(rng));
    }
    mesh.morph_targets.push_back(std::move(t));
  }
  mesh.morph_weights.assign(kW6Targets, 0.0f);
  mesh.morph_joint = -1;
  return mesh;
}

void w6_weights(uint32_t characters, uint32_t frame, double duration, std::vector<float>& out) {
  out.assign(size_t(characters) * kW6Targets, 0.0f);
  for (uint32_t c = 0; c < characters; ++c) {
    const double t = w1_instance_time(c, frame, duration);
    for (uint32_t j = 0; j < kW6ActiveTargets; ++j) {
      out[size_t(c) * kW6Targets + (c + 4 * j) % kW6Targets] = float(0.55 + 0.45 * std::sin(2.1 * t + 0.7 * c + j));
    }
  }
}

}  // namespace vkskin::app
