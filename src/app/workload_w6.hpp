// SPDX-License-Identifier: MIT
// Workload W6 (SPEC 14): W1's crowd with 32 morph targets on its mesh, each moving a random 10% of
// the vertices, 8 of them non-zero per instance with weights varying by instance and time.
#pragma once

#include "vkskin/model/mesh.hpp"

#include <cstdint>
#include <vector>

namespace vkskin::app {

constexpr uint32_t kW6Targets = 32, kW6ActiveTargets = 8;

// The W1 mesh with W6's targets (fixed seed): target k moves a random 10% of the vertices by
// position, normal and tangent deltas (the deltas the mesh has attributes for).
SkinnedMesh w6_mesh(const SkinnedMesh& w1_mesh);

// Character c at frame k, t = w1_instance_time(c, k): targets (c + 4 j) % 32, j = 0..7, weight
// 0.55 + 0.45 sin(2.1 t + 0.7 c + j) (never 0); the others 0. Written into `out` in place
// (characters * kW6Targets, character-major).
void w6_weights(uint32_t characters, uint32_t frame, double duration, std::vector<float>& out);

}  // namespace vkskin::app
