// SPDX-License-Identifier: MIT
// Locomotion (SPEC 10): blend weights, phase rate and recurrence, agent layers in the stack,
// `auto` root speed on hand-made clips, foot slide statistics.
#include "vkskin/cpu/layers.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/scene/evaluate.hpp"
#include "test_util.hpp"

#include <cmath>

using namespace vkskin;
using namespace vkskin::scene;
using namespace vkskin::scene_test;

namespace {

BlendSpace space(bool idle) {
  BlendSpace s;
  s.clips = {{1, 1.0, 0.7, false}, {2, 2.2, 1.2, false}, {3, 4.0, 0.5, false}};
  if (idle) s.idle = IdleClip{0, 3.0};
  return s;
}

TEST(SceneLocomotion, BlendWeightsBelowBetweenAndAbove) {
  const BlendSpace s = space(true);
  std::vector<double> w(4);
  auto weights = [&](const BlendSpace& sp, double v) {
    std::vector<double> out(sp.clips.size() + (sp.idle ? 1 : 0));
    blend_weights(sp, locomotion_blend(sp, v), out);
    return out;
  };
  EXPECT_EQ(weights(s, 0.0), (std::vector<double>{0, 0, 0, 1}));     // idle alone at rest
  EXPECT_EQ(weights(s, 0.25), (std::vector<double>{0.25, 0, 0, 0.75}));
  EXPECT_EQ(weights(s, 1.0), (std::vector<double>{1, 0, 0, 0}));
  const std::vector<double> mid = weights(s, 1.6);  // a = 0.6 / 1.2 = 0.5
  EXPECT_NEAR(mid[0], 0.5, 1e-15);
  EXPECT_NEAR(mid[1], 0.5, 1e-15);
  EXPECT_NEAR(weights(s, 3.1)[2], 0.5, 1e-15);
  EXPECT_EQ(weights(s, 4.0), (std::vector<double>{0, 0, 1, 0}));
  EXPECT_EQ(weights(s, 9.0), (std::vector<double>{0, 0, 1, 0}));
  // Without idle, the slowest alone below its speed.
  EXPECT_EQ(weights(space(false), 0.3), (std::vector<double>{1, 0, 0}));
}

TEST(SceneLocomotion, PhaseRateIsOneOverDurationAtEachClipsSpeed) {
  const BlendSpace s = space(true);
  for (const LocomotionClip& c : s.clips) EXPECT_NEAR(phase_rate(s, c.speed), 1.0 / c.duration, 1e-15) << c.speed;
  // Between: v over the blended stride; below: v / (s_0 dur_0); above: v / (s_n dur_n).
  EXPECT_NEAR(phase_rate(s, 1.6), 1.6 / (0.5 * 1.0 * 0.7 + 0.5 * 2.2 * 1.2), 1e-15);
  EXPECT_NEAR(phase_rate(s, 0.5), 0.5 / 0.7, 1e-15);
  EXPECT_NEAR(phase_rate(s, 8.0), 8.0 / (4.0 * 0.5), 1e-15);
  EXPECT_EQ(phase_rate(s, 0.0), 0.0);
  // The recurrence wraps into [0, 1).
  EXPECT_NEAR(step_phase(s, 0.9, 0.5, 1.0), std::fmod(0.9 + 0.5 / 0.7, 1.0), 1e-15);
  EXPECT_EQ(step_phase(s, 0.25, 0.7, 1.0), 0.25);  // exactly one cycle
  // frac of a sum just below an integer would round to 1.0: the phase stays in [0, 1).
  EXPECT_EQ(step_phase(s, -1e-20, 1.0, 0.0), 0.0);
}

const char* kFoxScene = R"({ "format": "vkskin-scene/1", "fps": 30,
  "characters": { "fox": { "model": "Fox.glb", "scale": 0.02,
      "locomotion": [ {"clip": "Walk", "speed": 1.0}, {"clip": "Run", "speed": 2.2} ], "idle": "Survey" } },
  "agents": [
    { "character": "fox", "start": 0.5, "phase": 0.3, "end": "loop",
      "path": { "type": "polyline", "points": [[0, 0, 0], [100, 0, 0]] },
      "speed": { "cruise": 2.2, "ease_in": 0.0 } },
    { "character": "fox", "end": "loop",
      "path": { "type": "polyline", "points": [[0, 0, 0], [100, 0, 0]] },
      "speed": { "cruise": 1.0 },
      "layers": [ { "clip": "Survey", "weight": 0.5, "speed": 0.5 } ] },
    { "character": "fox", "phase": 0.6,
      "path": { "type": "catmull-rom", "points": [[0, 0, 0], [3, 0, 1], [5, 0, -2]] },
      "speed": { "cruise": 1.7, "ease_in": 1.0, "ease_out": 1.0, "ramp": "sine" } },
    { "character": "fox", "start": 10.0,
      "path": { "type": "polyline", "points": [[0, 0, 0], [1, 0, 0]] }, "speed": { "cruise": 1.0 } } ] })";

TEST(SceneLocomotion, PhaseAtCruiseAdvancesDtOverDurationAndWaitsForTheStart) {
  const Scene s = parse(kFoxScene);
  const double dur = s.characters[0].locomotion.clips[1].duration;  // Run, cruise at its speed
  // Before the start (0.5 s = frame 15) the phase does not move.
  EXPECT_EQ(agent_phase_at(s, 0, 15), 0.3);
  const double p100 = agent_phase_at(s, 0, 115);
  const double expect = std::fmod(0.3 + 100.0 / 30.0 / dur, 1.0);
  EXPECT_NEAR(p100, expect, 1e-12);
  // Stepping all agents and replaying one agree bit for bit.
  SceneCursor c = start_scene(s);
  for (int f = 0; f < 115; ++f) step_scene(s, c);
  EXPECT_EQ(c.frame, 115u);
  for (size_t i = 0; i < s.agents.size(); ++i) EXPECT_EQ(c.phase[i], agent_phase_at(s, i, 115)) << i;
}

TEST(SceneLocomotion, MidpointRuleOnARamp) {
  // Agent 2 ramps in (sine) from rest below Walk (1.0 m/s) with idle: rate = v / (s_0 dur_0) with
  // v at each frame's midpoint; its first 10 frames by hand.
  const Scene s = parse(kFoxScene);
  const double dur = s.characters[0].locomotion.clips[0].duration;
  double p = 0.6;
  for (int n = 0; n < 10; ++n) {
    const double tm = (n + 0.5) / 30.0;
    const double v = 1.7 * 0.5 * (1.0 - std::cos(M_PI * tm));
    const double rate = v < 1.0 ? v / (1.0 * dur) : 0.0;
    p = p + rate / 30.0;
    p -= std::floor(p);
  }
  EXPECT_NEAR(agent_phase_at(s, 2, 10), p, 1e-15);
}

TEST(SceneLocomotion, NormalAgentLayerEndsAtWOverOnePlusW) {
  const Scene s = parse(kFoxScene);
  const io::Asset& fox = s.models[0];
  const AgentFrame f = agent_frame(s, 1, 45, agent_phase_at(s, 1, 45));
  ASSERT_DOUBLE_EQ(f.motion.speed, 1.0);  // Walk alone
  LayerStack stack;
  agent_layer_stack(s, f, stack);
  ASSERT_EQ(stack.layers.size(), 3u);
  EXPECT_EQ(stack.layers[0].clip, ClipId(1));  // Walk at phase * duration
  EXPECT_DOUBLE_EQ(stack.layers[0].time, f.phase * fox.clips[1].duration);
  EXPECT_EQ(stack.layers[2].clip, ClipId(0));  // Survey at scene time x its speed
  EXPECT_DOUBLE_EQ(stack.layers[2].time, 1.5);
  EXPECT_DOUBLE_EQ(stack.layers[2].speed, 0.5);
  const cpu::LocalPose got = cpu::sample_layer_stack(fox.skeleton, fox.clips, s.characters[0].masks, stack);
  const cpu::LocalPose walk = cpu::sample_clip(fox.skeleton, &fox.clips[1], stack.layers[0].time, WrapMode::Loop);
  const cpu::LocalPose survey = cpu::sample_clip(fox.skeleton, &fox.clips[0], 0.75, WrapMode::Clamp);
  // w = 0.5: Walk ends at 1 / 1.5, Survey at 0.5 / 1.5 = 1/3.
  for (size_t j = 0; j < fox.skeleton.joint_count(); ++j) {
    const glm::dvec3 want = walk.translation[j] * (2.0 / 3.0) + survey.translation[j] * (1.0 / 3.0);
    EXPECT_LT(glm::length(got.translation[j] - want), 1e-9 * (1.0 + glm::length(want))) << j;
  }
}

TEST(SceneLocomotion, IdleLoopsInSceneTime) {
  // Agent 0 sets off at 0.5 s: at 0.2 s it stands, the idle clip (Survey) alone at scene time.
  const Scene s = parse(kFoxScene);
  const io::Asset& fox = s.models[0];
  const AgentFrame f = agent_frame(s, 0, 6, agent_phase_at(s, 0, 6));
  EXPECT_EQ(f.motion.speed, 0.0);
  std::vector<double> w(weight_count(s.characters[0]));
  agent_weights(s, f, w);
  EXPECT_EQ(w, (std::vector<double>{0, 0, 1}));
  EXPECT_EQ(weight_clip(s.characters[0], 2), 0u);  // Survey
  LayerStack stack;
  agent_layer_stack(s, f, stack);
  ASSERT_EQ(stack.layers.size(), 2u);
  EXPECT_EQ(stack.layers[1].clip, ClipId(0));
  EXPECT_DOUBLE_EQ(stack.layers[1].time, 0.2);
  EXPECT_EQ(stack.layers[1].wrap, WrapMode::Loop);
  const cpu::LocalPose got = cpu::sample_layer_stack(fox.skeleton, fox.clips, s.characters[0].masks, stack);
  const cpu::LocalPose idle = cpu::sample_clip(fox.skeleton, &fox.clips[0], 0.2, WrapMode::Loop);
  for (size_t j = 0; j < fox.skeleton.joint_count(); ++j) EXPECT_EQ(got.translation[j], idle.translation[j]) << j;
  // Past the idle clip's end it loops: agent 3 still stands at 4.0 s (Survey lasts 3.42 s).
  const AgentFrame late = agent_frame(s, 3, 120, agent_phase_at(s, 3, 120));
  agent_layer_stack(s, late, stack);
  const cpu::LocalPose looped = cpu::sample_layer_stack(fox.skeleton, fox.clips, s.characters[0].masks, stack);
  const double wrapped = 4.0 - double(fox.clips[0].duration);
  const cpu::LocalPose want = cpu::sample_clip(fox.skeleton, &fox.clips[0], wrapped, WrapMode::Clamp);
  for (size_t j = 0; j < fox.skeleton.joint_count(); ++j) {
    EXPECT_LT(glm::length(looped.translation[j] - want.translation[j]), 1e-9) << j;
  }
}

// Two joints: a root and a foot whose translation track is given.
struct FootRig {
  Skeleton skeleton;
  Clip clip;
};

FootRig foot_rig(std::vector<float> times, std::vector<glm::vec3> foot, glm::vec3 rest_foot) {
  FootRig r;
  r.skeleton.names = {"root", "foot"};
  r.skeleton.parents = {-1, 0};
  r.skeleton.rest = {Transform{}, Transform{rest_foot, glm::quat(1, 0, 0, 0), glm::vec3(1)}};
  validate_skeleton(r.skeleton);
  r.clip.name = "Step";
  r.clip.joints.resize(2);
  r.clip.joints[1].translation.times = KeyArray<float>(std::move(times));
  r.clip.joints[1].translation.values = KeyArray<glm::vec3>(std::move(foot));
  validate_clip(r.clip, r.skeleton);
  return r;
}

TEST(SceneLocomotion, AutoSpeedOfAFootSlidingBackOnTheGround) {
  // The foot stays on the ground (planted everywhere) and moves 2 units along -forward in 1 s:
  // speed 2 x scale.
  const FootRig r = foot_rig({0.0f, 1.0f}, {{0, 0, 1}, {0, 0, -1}}, {0, 3, 0});
  const uint32_t feet[] = {1};
  EXPECT_NEAR(auto_root_speed(r.skeleton, r.clip, feet, {0, 0, 1}, 3.0, 0.5), 1.0, 1e-12);
  // The same against another forward: the displacement projected on it.
  EXPECT_NEAR(auto_root_speed(r.skeleton, r.clip, feet, {0, 0, 2}, 3.0, 1.0), 2.0, 1e-12);
}

TEST(SceneLocomotion, AutoSpeedCountsOnlyPlantedSteps) {
  // Half a second on the ground moving back 1 unit, then lifted 1 unit (in 0.1 ms) and moving
  // forward: the planted samples are t_0..t_500; steps 0..499 add 0.002 each, step 500 (planted at
  // 0.5, lifted at 0.501) adds the lifted foot's forward move -(0.501 - t_l) / (1 - t_l), t_l the
  // key at 0.5001: 501 steps in all, about 1.9924 units/s where the planted half alone gives 2.
  const FootRig r = foot_rig({0.0f, 0.5f, 0.5001f, 1.0f}, {{0, 0, 0.5f}, {0, 0, -0.5f}, {0, 1, -0.5f}, {0, 1, 0.5f}},
                             {0, 2, 0});
  const uint32_t feet[] = {1};
  const double tl = double(0.5001f);
  const double expect = (1.0 - (0.501 - tl) / (1.0 - tl)) / (501 * 0.001);
  EXPECT_NEAR(auto_root_speed(r.skeleton, r.clip, feet, {0, 0, 1}, 2.0, 1.0), expect, 1e-9);
}

TEST(SceneLocomotion, AutoSpeedPlantsEachFootAgainstItsOwnLowest) {
  // Foot 0 rises from y = 0 to 4 in place; foot 1 stays at y = 3 sliding back 1 unit per second.
  // Height 10.5 (rest origins 0 .. 10.5): tolerance 0.21. Steps 0..52 (4t <= 0.21) foot 0 is the
  // lowest and planted, moving 0; from t = 0.75 on (a tie at 0.75 goes to foot 0, not planted)
  // foot 1 is the lowest and planted at its own lowest 3: steps 751..999 add 0.001 each.
  Skeleton sk;
  sk.names = {"root", "foot0", "foot1"};
  sk.parents = {-1, 0, 0};
  sk.rest = {Transform{}, Transform{}, Transform{{0, 10.5f, 0}, glm::quat(1, 0, 0, 0), glm::vec3(1)}};
  validate_skeleton(sk);
  Clip clip;
  clip.name = "TwoFeet";
  clip.joints.resize(3);
  clip.joints[1].translation.times = KeyArray<float>(std::vector<float>{0.0f, 1.0f});
  clip.joints[1].translation.values = KeyArray<glm::vec3>(std::vector<glm::vec3>{{0, 0, 0}, {0, 4, 0}});
  clip.joints[2].translation.times = KeyArray<float>(std::vector<float>{0.0f, 1.0f});
  clip.joints[2].translation.values = KeyArray<glm::vec3>(std::vector<glm::vec3>{{0, 3, 0.5f}, {0, 3, -0.5f}});
  validate_clip(clip, sk);
  ASSERT_DOUBLE_EQ(character_height(sk), 10.5);
  const uint32_t feet[] = {1, 2};
  EXPECT_NEAR(auto_root_speed(sk, clip, feet, {0, 0, 1}, 10.5, 1.0), 0.249 / (302 * 0.001), 1e-9);
}

TEST(SceneLocomotion, AutoSpeedWithoutAPlantedStepNamesTheClip) {
  // The foot reaches its lowest y only at the clip's end (t_1000): no step i -> i + 1 counts.
  const FootRig r = foot_rig({0.0f, 1.0f}, {{0, 10, 0}, {0, 0, 0}}, {0, 0.3f, 0});
  const uint32_t feet[] = {1};
  try {
    auto_root_speed(r.skeleton, r.clip, feet, {0, 0, 1}, character_height(r.skeleton), 1.0);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "clip 'Step': no planted foot step, so `auto` cannot measure its speed");
  }
}

TEST(SceneLocomotion, FoxAutoSpeedsArePositiveAndOrdered) {
  const Scene s = load_scene(scenes_dir() / "fox_paths.json");
  const BlendSpace& b = s.characters[0].locomotion;
  ASSERT_EQ(b.clips.size(), 2u);
  EXPECT_TRUE(b.clips[0].auto_speed && b.clips[1].auto_speed);
  EXPECT_EQ(s.models[0].clips[b.clips[0].clip].name, "Walk");
  EXPECT_EQ(s.models[0].clips[b.clips[1].clip].name, "Run");
  EXPECT_GT(b.clips[0].speed, 0.5);
  EXPECT_GT(b.clips[1].speed, b.clips[0].speed);
  std::printf("[ auto ] Fox at scale 0.02: Walk %.4f m/s, Run %.4f m/s (height %.3f model units)\n", b.clips[0].speed,
              b.clips[1].speed, s.characters[0].height);
}

TEST(SceneLocomotion, FootSlideStatistics) {
  // A foot planted (y = 0) on frames 0-3, sliding 0.1 m per frame at 30 fps (3 m/s) on frames 1-2;
  // lifted on 4-5. Agent speed 2 m/s except 0 on frame 0.
  const std::vector<glm::dvec3> foot = {{0, 0, 0}, {0, 0, 0}, {0.1, 0, 0}, {0.2, 0.001, 0}, {0.2, 1, 0}, {0.3, 1, 0}};
  const std::vector<double> speed = {0, 2, 2, 2, 2, 2};
  FootSlideSamples samples;
  collect_foot_slide(foot, speed, 30.0, 0.01, samples);
  // Samples: frames 0 (0 m/s), 1 (3 m/s), 2 (3 m/s), 3 (0 m/s horizontally: lifted straight up).
  ASSERT_EQ(samples.speeds.size(), 4u);
  EXPECT_EQ(samples.fractions.size(), 3u);  // frame 0 has agent speed 0
  const FootSlide r = summarize_foot_slide(samples);
  EXPECT_NEAR(r.median_mps, 1.5, 1e-12);        // sorted 0, 0, 3, 3
  EXPECT_NEAR(r.p95_mps, 3.0, 1e-12);
  EXPECT_NEAR(r.median_fraction, 1.5, 1e-12);   // sorted 0, 1.5, 1.5
  EXPECT_NEAR(r.p95_fraction, 1.5, 1e-12);
}

}  // namespace
