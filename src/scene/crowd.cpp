#include "scene/crowd.hpp"

#include "model/error.hpp"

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
  SplitMix64 rng{crowd.seed};
  agents.reserve(agents.size() + crowd.count);
  for (size_t i = 0; i < crowd.count; ++i) {
    Agent a;
    a.character = crowd.character;
    a.start = 0.0;
    a.end = crowd.end;
    a.phase = rng.uniform();
    a.speed = crowd.speed;
    a.speed.cruise = crowd.cruise.x + (crowd.cruise.y - crowd.cruise.x) * rng.uniform();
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
    agents.push_back(std::move(a));
  }
}

}  // namespace vkskin::scene
