// SPDX-License-Identifier: MIT
// The built-in character of workload W1 (SPEC section 5), generated deterministically.
#pragma once

#include "vkskin/model/clip.hpp"
#include "vkskin/model/mesh.hpp"
#include "vkskin/model/skeleton.hpp"

namespace vkskin {

struct Character {
  Skeleton skeleton;
  Clip clip;
  SkinnedMesh mesh;
};

Character make_w1_character();

/// W1 crowd rules: instance i at frame k samples t = fmod(0.37 i + k / 60, duration);
/// instances stand on a square grid 2 m apart (32 x 32 for 1024).
double w1_instance_time(size_t instance, size_t frame, double duration);
glm::mat4 w1_instance_world(size_t instance, size_t instance_count);

}  // namespace vkskin
