// SPDX-License-Identifier: MIT
// Scenes built in code rather than read from a file (a workload, a test, a tool): the same checks
// and derived data as the parser (which uses make_character itself).
//
//   Scene s;
//   s.models.push_back(asset);  s.model_paths.push_back("W1");
//   s.characters.push_back(make_character(s, spec));
//   generate_crowd(crowd, s.agents);        // or push_back Agents with build_path + make_motion_profile
#pragma once

#include "vkskin/scene/crowd.hpp"
#include "vkskin/scene/scene.hpp"

#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

namespace vkskin::scene {

struct LocomotionSpec {
  uint32_t clip = 0;             ///< index into the model's clips
  std::optional<double> speed;   ///< m/s in scene units; none: `auto` (needs feet)
};

struct CharacterSpec {
  std::string name;
  uint32_t model = 0;  ///< index into Scene::models
  glm::dvec3 forward{0, 0, 1};
  double scale = 1.0;
  std::vector<LocomotionSpec> locomotion;
  std::optional<uint32_t> idle;
  std::vector<uint32_t> feet;  ///< skeleton joints
};

/// `auto` speeds at scale 1 by (model, clip, feet, forward): characters sharing a model and clip
/// measure it once (a scene of 1,000 identical characters measured it 1,000 times).
struct AutoSpeedKey {
  uint32_t model = 0, clip = 0;
  std::vector<uint32_t> feet;
  glm::dvec3 forward{0.0};
  bool operator<(const AutoSpeedKey& o) const {
    return std::tie(model, clip, feet, forward.x, forward.y, forward.z) <
           std::tie(o.model, o.clip, o.feet, o.forward.x, o.forward.y, o.forward.z);
  }
};
using AutoSpeedCache = std::map<AutoSpeedKey, double>;

/// Checks the spec against its model and completes it: forward with a horizontal part, scale > 0,
/// clip and joint indices in range, locomotion clips of duration > 0, `auto` speeds measured
/// (auto_root_speed), clips sorted by speed with distinct speeds, the height. Throws vkskin::Error
/// whose item is the field ("forward", "feet", "locomotion", "locomotion[1].speed", ...).
/// `cache` (optional) keeps measured `auto` speeds across calls.
Character make_character(const Scene& scene, const CharacterSpec& spec, AutoSpeedCache* cache = nullptr);

/// SPEC 12 W5: `count` agents of the built-in W1 character (model/w1.hpp; forward +z, scale 1) from
/// crowd {seed 1, area 200 x 200, 6-point Catmull-Rom paths, cruise 0.8-3.5 m/s; the crowd
/// defaults: sine ramps of 1 s, stop}, locomotion over the W1 clip listed twice at 1.2 and 3.0 m/s,
/// camera eye (0, 40, -120) looking at the origin, fov 40 degrees, 30 fps.
Scene make_w5_scene(size_t count = 10000);

}  // namespace vkskin::scene
