// SPDX-License-Identifier: MIT
// Scenes built in code: make_character's checks and SPEC 12's W5 crowd.
#include "vkskin/scene/build.hpp"
#include "vkskin/scene/evaluate.hpp"
#include "test_util.hpp"

#include <cmath>

using namespace vkskin;
using namespace vkskin::scene;
using namespace vkskin::scene_test;

namespace {

TEST(SceneBuild, W5IsTheSpecsCrowd) {
  const Scene s = make_w5_scene(10000);
  ASSERT_EQ(s.agents.size(), 10000u);
  const Character& ch = s.characters.at(0);
  ASSERT_EQ(ch.locomotion.clips.size(), 2u);
  EXPECT_EQ(ch.locomotion.clips[0].clip, 0u);  // the W1 clip, twice
  EXPECT_EQ(ch.locomotion.clips[1].clip, 0u);
  EXPECT_EQ(ch.locomotion.clips[0].speed, 1.2);
  EXPECT_EQ(ch.locomotion.clips[1].speed, 3.0);
  EXPECT_EQ(s.camera->eye, glm::dvec3(0, 40, -120));
  EXPECT_EQ(s.camera->fov_y_deg, 40.0);
  // Seed 1, area 200 x 200, 6 points, cruise in [0.8, 3.5]: the documented draws.
  SplitMix64 rng{1};
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(s.agents[i].phase, rng.uniform());
    EXPECT_EQ(s.agents[i].speed.cruise, 0.8 + 2.7 * rng.uniform());
    ASSERT_EQ(s.agents[i].path.spec.points.size(), 6u);
    for (const glm::dvec3& p : s.agents[i].path.spec.points) {
      EXPECT_EQ(p.x, (rng.uniform() - 0.5) * 200.0);
      EXPECT_EQ(p.z, (rng.uniform() - 0.5) * 200.0);
    }
  }
  for (const Agent& a : s.agents) {
    EXPECT_GE(a.speed.cruise, 0.8);
    EXPECT_LT(a.speed.cruise, 3.5);
    EXPECT_EQ(a.path.spec.type, PathType::CatmullRom);
  }
  // Agent 5 after 2 s: a finite skinned pose on its path.
  const AgentFrame f = agent_frame(s, 5, 60, agent_phase_at(s, 5, 60));
  EXPECT_GT(f.motion.distance, 0.0);
  const AgentPose pose = evaluate_agent_pose(s, f);
  ASSERT_EQ(pose.primitives.size(), 1u);
  ASSERT_EQ(pose.primitives[0].positions.size(), 5000u);
  for (const glm::dvec3& p : pose.primitives[0].positions) ASSERT_TRUE(std::isfinite(p.x + p.y + p.z));
  EXPECT_THROW(make_w5_scene(0), Error);
}

TEST(SceneBuild, MakeCharacterChecksItsSpec) {
  Scene s = parse(R"({ "format": "vkskin-scene/1", "fps": 30,
    "characters": { "fox": { "model": "Fox.glb", "locomotion": [ {"clip": "Walk", "speed": 1} ] } },
    "agents": [ { "character": "fox", "path": { "type": "polyline", "points": [[0, 0, 0], [1, 0, 0]] },
                  "speed": { "cruise": 1 } } ] })");
  auto problem = [&s](CharacterSpec spec) -> std::string {
    try {
      make_character(s, spec);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  CharacterSpec ok;
  ok.locomotion = {{1, 1.0}, {2, 2.5}};
  EXPECT_EQ(problem(ok), "");
  CharacterSpec up = ok;
  up.forward = {0, 1, 0};
  EXPECT_EQ(problem(up), "forward: has no horizontal part (the heading turns it about +Y)");
  CharacterSpec autos = ok;
  autos.locomotion[1].speed.reset();
  EXPECT_EQ(problem(autos), "feet: needed by an \"auto\" locomotion speed (missing)");
  CharacterSpec same = ok;
  same.locomotion[1].speed = 1.0;
  EXPECT_EQ(problem(same), "locomotion: two clips have the same speed 1 m/s; a blend space needs distinct speeds");
  CharacterSpec far = ok;
  far.locomotion[0].clip = 3;
  EXPECT_EQ(problem(far), "locomotion[0].clip: clip index out of range");
  CharacterSpec none = ok;
  none.locomotion.clear();
  EXPECT_EQ(problem(none), "locomotion: needs at least one clip");
  // Sorted by speed, whatever the order given.
  CharacterSpec rev;
  rev.locomotion = {{2, 2.5}, {1, 1.0}};
  EXPECT_EQ(make_character(s, rev).locomotion.clips[0].clip, 1u);
}

}  // namespace
