// SPDX-License-Identifier: MIT
// SPEC 10's limits (scene/limits.hpp): each violation is an error naming the field; the phase at a
// late frame without replaying every earlier one (PhaseSchedule), equal to the replay; `auto`
// speeds measured once per (model, clip, feet, forward).
#include "vkskin/scene/build.hpp"
#include "vkskin/scene/evaluate.hpp"
#include "test_util.hpp"

#include <cmath>

using namespace vkskin;
using namespace vkskin::scene;
using namespace vkskin::scene_test;

namespace {

std::string replace_first(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

std::string scene_text(const std::string& agent, const std::string& fps = "30", const std::string& extra = "") {
  return R"({ "format": "vkskin-scene/1", "fps": )" + fps + R"(,
    "characters": { "fox": { "model": "Fox.glb", "scale": 0.02,
        "locomotion": [ {"clip": "Walk", "speed": 1.0}, {"clip": "Run", "speed": 2.2} ] } },
    "agents": [ )" + agent + " ]" + extra + " }";
}

std::string agent_text(const std::string& points = "[[0, 0, 0], [4, 0, 0]]", const std::string& speed = "\"cruise\": 1.5",
                       const std::string& extra = "") {
  return R"({ "character": "fox", "path": { "type": "polyline", "points": )" + points + R"( }, "speed": { )" + speed +
         " }" + extra + " }";
}

TEST(SceneLimits, EachBoundIsAnErrorNamingTheField) {
  EXPECT_EQ(parse_error(scene_text(agent_text(), "1e-40")), "test.json: fps: must be in [1, 1000], got 1e-40");
  EXPECT_EQ(parse_error(scene_text(agent_text(), "0.5")), "test.json: fps: must be in [1, 1000], got 0.5");
  EXPECT_EQ(parse_error(scene_text(agent_text(), "1000.5")), "test.json: fps: must be in [1, 1000], got 1000.5");
  EXPECT_EQ(parse(scene_text(agent_text(), "1")).fps, 1.0);
  EXPECT_EQ(parse(scene_text(agent_text(), "1000")).fps, 1000.0);

  EXPECT_EQ(parse_error(scene_text(agent_text("[[0, 0, 0], [2e7, 0, 0]]"))),
            "test.json: agents[0].path.points[1]: is farther than SPEC 10's limit of 1e7 m from the origin");
  // 1e20 m of path needs points beyond 1e7 m; 2e7 m within them is too long all the same.
  EXPECT_EQ(parse_error(scene_text(agent_text("[[0, 0, 0], [1e20, 0, 0]]"))),
            "test.json: agents[0].path.points[1]: is farther than SPEC 10's limit of 1e7 m from the origin");
  EXPECT_EQ(parse_error(scene_text(agent_text("[[-5e6, 0, 0], [5e6, 0, 0], [-5e6, 0, 0]]"))),
            "test.json: agents[0].path.points: the path is 20000000 m long, outside SPEC 10's limits [0.001, 1e7] m");
  EXPECT_EQ(parse_error(scene_text(agent_text("[[0, 0, 0], [1e-30, 0, 0]]"))),
            "test.json: agents[0].path.points: the path is 1e-30 m long, outside SPEC 10's limits [0.001, 1e7] m");
  EXPECT_EQ(parse(scene_text(agent_text("[[0, 0, 0], [0.001, 0, 0]]"))).agents[0].path.length, 0.001);
  std::string many = "[[0, 0, 0]";
  for (size_t k = 1; k <= kMaxPathPoints; ++k) many += ", [" + std::to_string(k % 2) + ", 0, 0]";
  EXPECT_EQ(parse_error(scene_text(agent_text(many + "]"))),
            "test.json: agents[0].path.points: 65537 points, more than SPEC 10's limit of 65536");

  EXPECT_EQ(parse_error(scene_text(agent_text("[[0, 0, 0], [4, 0, 0]]", "\"cruise\": 1e10"))),
            "test.json: agents[0].speed.cruise: must be in [0.001, 1000], got 1e+10");
  EXPECT_EQ(parse_error(scene_text(agent_text("[[0, 0, 0], [4, 0, 0]]", "\"cruise\": 1e-4"))),
            "test.json: agents[0].speed.cruise: must be in [0.001, 1000], got 0.0001");
  EXPECT_EQ(parse_error(scene_text(agent_text("[[0, 0, 0], [4, 0, 0]]", "\"cruise\": 1, \"ease_in\": 2e4"))),
            "test.json: agents[0].speed.ease_in: must be in [0, 10000], got 20000");
  EXPECT_EQ(parse_error(scene_text(agent_text("[[0, 0, 0], [4, 0, 0]]", "\"cruise\": 1, \"ease_out\": 1e5"))),
            "test.json: agents[0].speed.ease_out: must be in [0, 10000], got 100000");
  EXPECT_EQ(parse_error(scene_text(agent_text("[[0, 0, 0], [4, 0, 0]]", "\"cruise\": 1", ", \"start\": 1e9"))),
            "test.json: agents[0].start: must be in [0, 10000], got 1e+09");
  EXPECT_EQ(parse_error(scene_text(agent_text("[[0, 0, 0], [4, 0, 0]]", "\"cruise\": 1",
                                              ", \"layers\": [ {\"clip\": \"Survey\", \"speed\": 1e10} ]"))),
            "test.json: agents[0].layers[0].speed: must be in [-1000, 1000] (SPEC 10's limit), got 1e+10");
  EXPECT_EQ(parse(scene_text(agent_text("[[0, 0, 0], [4, 0, 0]]", "\"cruise\": 1",
                                        ", \"layers\": [ {\"clip\": \"Survey\", \"speed\": -1000} ]")))
                .agents[0]
                .layers[0]
                .speed,
            -1000.0);
  const std::string fast_clip = replace_first(scene_text(agent_text()), "\"speed\": 2.2", "\"speed\": 2000");
  EXPECT_EQ(parse_error(fast_clip),
            "test.json: characters.fox.locomotion[1].speed: must be in (0, 1000] m/s (SPEC 10's limit), got 2000");

  const std::string crowd = R"(, "crowd": { "character": "fox", "count": 1000001, "seed": 1, "area": [10, 10],
      "path_points": 6, "cruise": [1, 2] })";
  EXPECT_EQ(parse_error(scene_text(agent_text(), "30", crowd)),
            "test.json: crowd.count: must be an integer in 1..1000000, got 1000001");
  EXPECT_EQ(parse_error(scene_text(agent_text(), "30", replace_first(replace_first(crowd, "1000001", "3"), "\"path_points\": 6",
                                                                        "\"path_points\": 257"))),
            "test.json: crowd.path_points: must be an integer in 2..256, got 257");
  EXPECT_EQ(parse_error(scene_text(agent_text(), "30", replace_first(replace_first(crowd, "1000001", "3"), "[10, 10]",
                                                                        "[3e7, 10]"))),
            "test.json: crowd.area: both sides must be in (0, 1e7] m, got [30000000, 10]");
  EXPECT_EQ(parse_error(scene_text(agent_text(), "30", replace_first(replace_first(crowd, "1000001", "3"), "[1, 2]",
                                                                        "[1, 2000]"))),
            "test.json: crowd.cruise: must be [lo, hi] with 0.001 <= lo <= hi <= 1000 m/s (SPEC 10's limits)");
  // A crowd in a 1 mm square draws paths shorter than 1e-3 m: the generator's own check.
  const std::string tiny = parse_error(
      scene_text(agent_text(), "30", replace_first(replace_first(crowd, "1000001", "3"), "[10, 10]", "[1e-4, 1e-4]")));
  EXPECT_EQ(tiny.rfind("test.json: crowd: agent 0: points: the path is ", 0), 0u) << tiny;

  // Frames: at most 2^24.
  const Scene s = parse(scene_text(agent_text()));
  EXPECT_NO_THROW(check_frame(s, kMaxFrame));
  try {
    check_frame(s, kMaxFrame + 1, "--frame");
    ADD_FAILURE() << "frame 2^24 + 1 accepted";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "test.json: --frame 16777217: beyond SPEC 10's limit of 2^24 = 16777216 frames");
  }
  EXPECT_THROW(agent_phase_at(s, 0, uint64_t(4294967294)), Error);
}

// The frames where the stage of the midpoint changes, found by search, are where stepping every
// frame sees them change.
TEST(SceneLimits, PhaseScheduleIsWhereTheStageChanges) {
  const Scene s = load_scene(scenes_dir() / "fox_paths.json");
  for (size_t a = 0; a < s.agents.size(); ++a) {
    const PhaseSchedule p = phase_schedule(s, a);
    uint64_t first[5] = {kMaxFrame + 1, kMaxFrame + 1, kMaxFrame + 1, kMaxFrame + 1, kMaxFrame + 1};
    first[0] = 0;
    for (uint64_t n = 0; n < 20000; ++n) {
      const auto stage = size_t(motion_stage(s.agents[a].motion, frame_time(s, n) + 0.5 / s.fps));
      for (size_t k = 1; k <= stage; ++k) first[k] = std::min(first[k], n);
    }
    EXPECT_EQ(p.ramp_in, first[1]) << a;
    EXPECT_EQ(p.cruise, first[2]) << a;
    EXPECT_EQ(p.ramp_out, first[3]) << a;
    EXPECT_EQ(p.arrived, first[4]) << a;
  }
}

// The closed form against the replay of every frame (the definition, p_n+1 = frac(p_n + dt rate)),
// up to the replay's own rounding, over 40,000 frames (22 minutes); bit for bit through the ramp in.
TEST(SceneLimits, LatePhaseEqualsTheReplay) {
  for (const char* name : {"fox_paths.json", "plaza.json"}) {
    const Scene s = load_scene(scenes_dir() / name);
    const size_t agents = std::min<size_t>(s.agents.size(), 12);
    double worst = 0.0;
    for (size_t a = 0; a < agents; ++a) {
      const PhaseSchedule sched = phase_schedule(s, a);
      double replay = s.agents[a].phase;
      for (uint64_t n = 0; n <= 40000; ++n) {
        if (n % 997 == 0 || n == 40000 || n <= sched.cruise + 1) {
          const double fast = agent_phase_at(s, a, n, sched);
          if (n <= sched.cruise + 1) EXPECT_EQ(fast, replay) << name << " agent " << a << " frame " << n;
          double e = std::abs(fast - replay);
          worst = std::max(worst, std::min(e, 1.0 - e));
        }
        replay = step_agent_phase(s, a, n, replay);
      }
    }
    std::printf("[ %s ] closed-form phase vs the frame-by-frame replay over 40,000 frames: worst %.2e cycles\n", name,
                worst);
    EXPECT_LT(worst, 1e-9);
  }
  // The cursor jumps there with the same values as stepping.
  const Scene s = load_scene(scenes_dir() / "fox_paths.json");
  SceneCursor stepped = start_scene(s);
  for (int n = 0; n < 5000; ++n) step_scene(s, stepped);
  SceneCursor jumped = cursor_at(s, 4000);
  for (int n = 4000; n < 5000; ++n) step_scene(s, jumped);
  for (size_t a = 0; a < s.agents.size(); ++a) EXPECT_EQ(stepped.phase[a], jumped.phase[a]) << a;
}

// Characters sharing model, clip, feet and forward measure `auto` once; a scale scales the result
// exactly as measuring at that scale does.
TEST(SceneLimits, AutoSpeedsAreCachedAndScaleExactly) {
  const Scene s = load_scene(scenes_dir() / "fox_paths.json");
  const io::Asset& fox = s.models[0];
  CharacterSpec spec;
  spec.model = 0;
  spec.feet = s.characters[0].feet;
  spec.forward = s.characters[0].forward;
  ASSERT_FALSE(spec.feet.empty());
  spec.locomotion = {{s.characters[0].locomotion.clips[0].clip, std::nullopt}};
  AutoSpeedCache cache;
  for (double scale : {0.02, 0.05, 1.0}) {
    spec.scale = scale;
    const Character ch = make_character(s, spec, &cache);
    const Clip& clip = fox.clips[spec.locomotion[0].clip];
    const double direct =
        auto_root_speed(fox.skeleton, clip, spec.feet, spec.forward, character_height(fox.skeleton), scale);
    EXPECT_EQ(ch.locomotion.clips[0].speed, direct) << scale;
  }
  EXPECT_EQ(cache.size(), 1u);
}

}  // namespace
