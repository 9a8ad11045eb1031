// SPDX-License-Identifier: MIT
// The `crowd` generator of a scene (SPEC 10): `count` agents with random paths and cruise speeds
// from `seed`, the same crowd for the same seed on every platform (docs/scenes.md, "Scenes").
//
// One SplitMix64 stream (Steele, Lea & Flood 2014) seeded with `seed`; a uniform number in [0, 1)
// is the top 53 bits of a draw times 2^-53. Agent by agent, in order, the draws are: phase, then
// cruise = lo + (hi - lo) u, then for each of the path_points points x = (u - 1/2) w, then
// z = (u - 1/2) d (y = 0). Every crowd agent starts at time 0 with the crowd's path type, ramp,
// ease times and end mode. In a file, besides SPEC 10's fields, `crowd` takes `path_type`
// ("catmull-rom" (default) or "polyline", open paths), `ease_in` / `ease_out` (default 1 s),
// `ramp` (default "sine") and `end` (default "stop"). SPEC 10's limits: count <= 10^6,
// path_points <= 256, and the memory the agents hold within 64 MiB + 4 KiB per agent + 64 bytes
// per path point.
#pragma once

#include "vkskin/scene/scene.hpp"

#include <cstdint>

namespace vkskin::scene {

struct SplitMix64 {
  uint64_t state = 0;
  uint64_t next();
  double uniform();  ///< [0, 1), 53 bits
};

/// The crowd's agents (path tables built), appended to `agents`. Throws vkskin::Error("crowd", ...)
/// if a drawn path is outside the limits or the agents outgrow the memory budget.
void generate_crowd(const CrowdSpec& crowd, std::vector<Agent>& agents);

}  // namespace vkskin::scene
