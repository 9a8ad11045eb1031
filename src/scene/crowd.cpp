// SPDX-License-Identifier: MIT
#include "vkskin/scene/crowd.hpp"

#include "vkskin/model/error.hpp"

#include <string>

namespace vkskin::scene {

uint64_t SplitMix64::next() {
  state += 0x9E3779B97F4A7C15ull;
  uint64_t z = state;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double SplitMix64::uniform() { return double(next() >> 11) * 0x1.0p-53; }

void generate_crowd(const CrowdSpec& crowd, std::vector<Agent>& agents) {
  if (crowd.count > kMaxCrowdCount || crowd.path_points > kMaxCrowdPathPoints) {
    throw Error("crowd", "count " + std::to_string(crowd.count) + " or path_points " + std::to_string(crowd.path_points) +
                             " beyond SPEC 10's limits (10^6 agents, 256 points)");
  }
  SplitMix64 rng{crowd.seed};
  const size_t first = agents.size();
  agents.reserve(agents.size() + crowd.count);
  // SPEC 10's memory budget for the crowd: 64 MiB + 4 KiB per agent + 64 bytes per path point,
  // against what the agents really hold (the vector's slots and each path's tables). Checked as
  // they are made, and from the first 16 on projected to the whole count, so that a crowd over
  // budget fails after a small part of the work.
  const uint64_t budget = kSceneBaseBytes + crowd.count * (kSceneBytesPerAgent + kSceneBytesPerPoint * crowd.path_points);
  const uint64_t slots = uint64_t(crowd.count) * sizeof(Agent);
  uint64_t tables = 0;
  auto over_budget = [&](size_t made, uint64_t need) {
    return Error("crowd", std::to_string(crowd.count) + " agents of " + std::to_string(crowd.path_points) +
                              " path points need about " + std::to_string(need >> 20) + " MiB, more than SPEC 10's budget of " +
                              std::to_string(budget >> 20) + " MiB (64 MiB + 4 KiB per agent + 64 bytes per path point; " +
                              "seen after " + std::to_string(made) + " agents): lower crowd.count or crowd.path_points");
  };
  for (size_t i = 0; i < crowd.count; ++i) {
    Agent a;
    a.character = crowd.character;
    a.start = 0.0;
    a.end = crowd.end;
    a.phase = rng.uniform();
    a.speed = crowd.speed;
    a.speed.cruise = crowd.cruise.x + (crowd.cruise.y - crowd.cruise.x) * rng.uniform();
    // The look-at draws nothing from the stream: a crowd with one is the same crowd without it.
    a.look_at = crowd.look_at;
    if (a.look_at && crowd.look_at_next) a.look_at->agent = uint32_t(first + (i + 1) % crowd.count);
    PathSpec spec;
    spec.type = crowd.path_type;
    spec.points.reserve(crowd.path_points);
    for (size_t k = 0; k < crowd.path_points; ++k) {
      const double x = (rng.uniform() - 0.5) * crowd.area.x;
      const double z = (rng.uniform() - 0.5) * crowd.area.y;
      spec.points.emplace_back(x, 0.0, z);
    }
    try {
      a.path = build_path(std::move(spec));
      a.motion = make_motion_profile(a.speed, a.end, a.start, a.path.length);
    } catch (const Error& e) {
      throw Error("crowd: agent " + std::to_string(i) + ": " + e.item(), e.problem(), e.code());
    }
    tables += path_bytes(a.path);
    const uint64_t projected = slots + tables / (i + 1) * crowd.count;
    if (slots + tables > budget || (i + 1 >= 16 && projected > budget)) throw over_budget(i + 1, std::max(projected, slots + tables));
    agents.push_back(std::move(a));
  }
}

}  // namespace vkskin::scene
