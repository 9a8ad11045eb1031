// SPDX-License-Identifier: MIT
// The GPU agent stage over whole scenes against the CPU reference of src/scene (double): agent
// state (distance, speed, world, phase, weights) frame after frame, then poses and skinned
// vertices within SPEC 6; the arc-length accuracy of the GPU's u(d); the capacity refusal.
#include "vkskin/runtime/scene_gpu.hpp"
#include "vkskin/scene/evaluate.hpp"
#include "vkskin/scene/foot_lock.hpp"
#include "vkskin/vk/context.hpp"

#include "vkskin/model/error.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

using namespace vkskin;

namespace {

std::filesystem::path oracle_scene() { return std::filesystem::path(VKSKIN_ORACLE_DIR) / "scenes/paths_fox.json"; }
std::filesystem::path example(const char* name) { return std::filesystem::path(VKSKIN_SCENES_DIR) / name; }

class SceneGpu : public ::testing::Test {
 public:
  void SetUp() override {
    vk::ContextOptions o;
    o.validation = vk::Validation::Required;
    ctx = std::make_unique<vk::Context>(o);
    evaluator = std::make_unique<gpu::Evaluator>(*ctx);
  }
  void TearDown() override {
    evaluator.reset();
    EXPECT_EQ(ctx->validation_message_count(), 0u) << ctx->last_validation_message();
  }
  std::unique_ptr<vk::Context> ctx;
  std::unique_ptr<gpu::Evaluator> evaluator;
};

// Every agent's state every `every` frames over `frames` frames, and the poses of all agents at
// a few of them.
void check_whole_scene(SceneGpu& t, const scene::Scene& s, uint64_t frames, uint64_t every, double& worst_locate) {
  vkskin::GpuScene gpu(*t.evaluator, s);
  scene::SceneCursor cursor = scene::start_scene(s);
  vkskin::AgentStateErrors state;
  // SPEC 13: the foot locks stepped on the device against the reference's, every frame.
  std::vector<std::vector<scene::FootLockState>> locks(s.agents.size());
  for (size_t a = 0; a < s.agents.size(); ++a) locks[a] = scene::initial_foot_locks(s, a);
  size_t lock_checks = 0, locked = 0;
  double lock_target = 0.0, lock_weight = 0.0;
  for (uint64_t f = 0; f < frames; ++f) {
    gpu.run_frame(f);
    for (size_t a = 0; a < s.agents.size(); ++a) {
      if (locks[a].empty()) continue;
      const scene::AgentFrame af = scene::agent_frame(s, a, f, cursor.phase[a]);
      scene::evaluate_agent_pose_ik(s, af, locks[a], false);
      const std::vector<gpu::FootLockState> g = gpu.foot_locks(a);
      ASSERT_EQ(g.size(), locks[a].size());
      for (size_t k = 0; k < g.size(); ++k) {
        EXPECT_EQ(g[k].locked, locks[a][k].locked) << "frame " << f << " agent " << a << " leg " << k;
        EXPECT_EQ(g[k].planted, locks[a][k].planted) << "frame " << f << " agent " << a << " leg " << k;
        lock_weight = std::max(lock_weight, std::abs(double(g[k].weight) - locks[a][k].weight));
        if (locks[a][k].weight > 0.0) {
          lock_target = std::max(lock_target, glm::distance(glm::dvec3(g[k].target), locks[a][k].target));
        }
        locked += locks[a][k].locked ? 1 : 0;
        ++lock_checks;
      }
    }
    if (f % every == 0 || f + 1 == frames) {
      const std::vector<gpu::AgentState> st = gpu.states();
      for (size_t a = 0; a < s.agents.size(); ++a) {
        const scene::AgentFrame af = scene::agent_frame(s, a, f, cursor.phase[a]);
        vkskin::compare_agent_state(s, a, st[a], af, state);
        // SPEC 10's arc-length rule, on the GPU's own (segment, u), measured by the CPU's table.
        const scene::Path& path = s.agents[a].path;
        const double len = scene::length_to(path, {st[a].segment, double(st[a].u)});
        worst_locate = std::max(worst_locate, std::abs(len - af.motion.distance) / path.length);
      }
      if (f % (4 * every) == 0) {
        const vkskin::ConformanceReport poses = vkskin::check_scene_agents(s, gpu, f, uint32_t(s.agents.size()));
        EXPECT_TRUE(poses.pass()) << "frame " << f;
        if (!poses.pass()) poses.print(stdout);
      }
    }
    scene::step_scene(s, cursor);
  }
  EXPECT_TRUE(state.pass()) << state.worst << " ratio " << state.worst_ratio;
  EXPECT_LE(lock_weight, 1e-5);
  EXPECT_LE(lock_target, 1e-5 * 20.0);  // SPEC 6's translation rule (1 + |p|, p within 20 m here)
  if (lock_checks > 0) {
    std::printf("[ %s foot locks ] %zu leg frames (%zu locked): weight %.2e, target %.2e m worst\n", s.file_name.c_str(),
                lock_checks, locked, lock_weight, lock_target);
  }
  std::printf("[ %s on the GPU, %lu frames ] agent state worst: distance %.2e m, speed %.2e m/s, world %.2e m / "
              "%.2e, phase %.2e cycles (limit at the end %.2e), weights %.2e; %.2f x limit (%s)\n",
              s.file_name.c_str(), frames, state.distance, state.speed, state.translation, state.rotation, state.phase,
              vkskin::phase_tolerance(frames), state.weight, state.worst_ratio, state.worst.c_str());
}

TEST_F(SceneGpu, OracleSceneMatchesTheCpuReferenceFrameAfterFrame) {
  const scene::Scene s = scene::load_scene(oracle_scene());
  double locate = 0.0;
  check_whole_scene(*this, s, 270, 5, locate);
  std::printf("  |length(0, u_gpu(d)) - d| / L worst %.2e\n", locate);
  EXPECT_LE(locate, 1e-6);  // SPEC 10's bound, here for the float stage
}

// Every path type, stop / loop / pingpong, idle, additive and masked agent layers, auto speeds.
TEST_F(SceneGpu, ExampleScenesMatchTheCpuReference) {
  const scene::Scene s = scene::load_scene(example("fox_paths.json"));
  double locate = 0.0;
  check_whole_scene(*this, s, 400, 7, locate);
  std::printf("  |length(0, u_gpu(d)) - d| / L worst %.2e\n", locate);
  EXPECT_LE(locate, 1e-6);
}

// A crowd whose agents look at the next one (docs/ik.md, the crowd's look_at) and lock their
// feet with `follow`: lock states every frame, poses (heads turned to agents of the crowd) every
// 28 frames within SPEC 6 on the GPU.
TEST_F(SceneGpu, CrowdLookAtAndFollowingFootLocksMatchTheCpuReference) {
  const std::string text = R"({"format": "vkskin-scene/1", "fps": 30,
    "characters": {"fox": {"model": "Fox.glb", "scale": 0.02, "forward": [0, 0, 1],
      "locomotion": [{"clip": "Walk", "speed": "auto"}, {"clip": "Run", "speed": "auto"}],
      "feet": ["b_LeftFoot02_018", "b_RightFoot02_022"],
      "foot_lock": {"legs": [["b_LeftLeg01_015", "b_LeftLeg02_016", "b_LeftFoot02_018"],
                             ["b_RightLeg01_019", "b_RightLeg02_020", "b_RightFoot02_022"]], "reach": 0.98, "follow": true}}},
    "crowd": {"character": "fox", "count": 5, "seed": 3, "area": [10, 10], "path_points": 4, "cruise": [0.8, 2.5],
      "look_at": {"target": "next", "joint": "b_Head_05", "forward": [1, 0, 0], "up": [0, 1, 0], "limit_deg": 60}}})";
  const scene::Scene s = scene::parse_scene(text, "crowd_look.json", VKSKIN_MODELS_DIR);
  ASSERT_EQ(s.agents.size(), 5u);
  ASSERT_TRUE(s.agents[4].look_at && s.agents[4].look_at->agent);
  EXPECT_EQ(*s.agents[4].look_at->agent, 0u);
  double locate = 0.0;
  check_whole_scene(*this, s, 120, 7, locate);
}

// fox_paths with `follow` at reach 1: a planted lock beyond reach is held on the reach sphere, a
// straight leg, where the knee's float law of cosines (L - d: rounding) turned the knee by ~1e-3
// rad, 1.1-4.8x SPEC 6 at 12 of 28 frames between 140 and 400. The step now flags P on the sphere
// and the solve takes d = reach L (shaders/ik.glsl, IK_LOCK_ON_REACH). Poses every 20 frames.
TEST_F(SceneGpu, FollowingFootLocksAtFullReachMatchTheCpuReference) {
  std::ifstream in(example("fox_paths.json"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string shipped = R"("reach": 1.0 })";
  const size_t at = text.find(shipped);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, shipped.size(), R"("reach": 1.0, "follow": true })");
  const scene::Scene s = scene::parse_scene(text, "fox_follow.json", VKSKIN_SCENES_DIR);
  double locate = 0.0;
  check_whole_scene(*this, s, 241, 5, locate);
}

TEST_F(SceneGpu, PlazaCrowdAgentStateAndPoses) {
  const scene::Scene s = scene::load_scene(example("plaza.json"));
  ASSERT_EQ(s.agents.size(), 2000u);
  vkskin::GpuScene gpu(*evaluator, s);
  const uint64_t frame = 75;
  gpu.run_frame(frame);  // the phases there from the host's closed form, then the frame
  scene::SceneCursor cursor = scene::start_scene(s);
  while (cursor.frame < frame) scene::step_scene(s, cursor);
  const std::vector<gpu::AgentState> st = gpu.states();
  vkskin::AgentStateErrors state;
  for (size_t a = 0; a < s.agents.size(); ++a) {
    vkskin::compare_agent_state(s, a, st[a], scene::agent_frame(s, a, frame, cursor.phase[a]), state);
  }
  EXPECT_EQ(state.agents, 2000u);
  EXPECT_TRUE(state.pass()) << state.worst << " ratio " << state.worst_ratio;
  std::printf("[ plaza, 2000 agents, frame %lu ] distance %.2e m, world %.2e m, phase %.2e, weights %.2e\n", frame,
              state.distance, state.translation, state.phase, state.weight);
  const vkskin::ConformanceReport poses = vkskin::check_scene_agents(s, gpu, frame, 9);
  poses.print(stdout);
  EXPECT_TRUE(poses.pass());
  EXPECT_EQ(poses.cases, 9u);
}

// Running frame N directly (the phases from the closed form) lands where N frames run one after
// the other do, and the poses follow.
TEST_F(SceneGpu, SkippingAheadMatchesRunningEveryFrame) {
  const scene::Scene s = scene::load_scene(example("fox_paths.json"));
  vkskin::GpuScene stepped(*evaluator, s);
  for (uint64_t f = 0; f <= 120; ++f) stepped.run_frame(f);
  const std::vector<gpu::AgentState> a = stepped.states();
  gpu::Evaluator other(*ctx);
  vkskin::GpuScene skipped(other, s);
  skipped.run_frame(120);
  const std::vector<gpu::AgentState> b = skipped.states();
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_NEAR(a[k].phase, b[k].phase, 1e-5) << k;
    EXPECT_EQ(a[k].distance, b[k].distance) << k;
  }
  // And back to frame 30.
  skipped.run_frame(30);
  EXPECT_EQ(skipped.next_frame(), 31u);
  const scene::AgentFrame ref = scene::agent_frame(s, 1, 30, scene::agent_phase_at(s, 1, 30));
  EXPECT_NEAR(skipped.states()[1].distance, ref.motion.distance, 1e-5);
}

// SPEC 10: both backends conform for every frame of the first hour (108,000 frames at 30 fps).
// Float32 scene time and a float phase recurrence lost 1.2e-4 at frame 30,000 of this scene
// (SPEC 6 allows 2.9e-5); late frames are reached without replaying the earlier ones.
TEST_F(SceneGpu, LateFramesOfAnHourConform) {
  const scene::Scene s = scene::load_scene(example("fox_paths.json"));
  ASSERT_EQ(s.fps, 30.0);
  vkskin::GpuScene gpu(*evaluator, s);
  for (uint64_t frame : {30000u, 107999u}) {
    gpu.run_frame(frame);
    vkskin::AgentStateErrors state;
    const vkskin::ConformanceReport poses =
        vkskin::check_scene_agents(s, gpu, frame, uint32_t(s.agents.size()), &state);
    std::printf("[ %s frame %lu ] agent state %.2f x limit (%s), poses:\n", s.file_name.c_str(), frame,
                state.worst_ratio, state.worst.c_str());
    poses.print(stdout);
    EXPECT_TRUE(state.pass()) << frame << ": " << state.worst << " ratio " << state.worst_ratio;
    EXPECT_TRUE(poses.pass()) << frame;
    EXPECT_EQ(poses.cases, s.agents.size());
  }
  // Frames past SPEC 10's limit are refused.
  EXPECT_THROW(gpu.run_frame(scene::kMaxFrame + 1), Error);
}

// SPEC 6's 4e-7 |p| term (issue 20, class 8): a crowd 1 km from the origin, where float32 world
// positions are good to about 6e-5 m, conforms on the GPU; Fox at scale 0.02 alone would allow
// only 2e-5 x its 3 m diagonal.
TEST_F(SceneGpu, CrowdOneKilometreOutConforms) {
  const std::string text = R"({"format": "vkskin-scene/1", "fps": 30,
    "characters": {"fox": {"model": "Fox.glb", "scale": 0.02, "locomotion": [{"clip": "Walk", "speed": 1.0}]}},
    "agents": [
      {"character": "fox", "path": {"type": "polyline", "points": [[1000, 0, 0], [1000, 0, 40]]}, "speed": {"cruise": 1.0}},
      {"character": "fox", "path": {"type": "catmull-rom", "points": [[-700, 0, 700], [-690, 0, 705], [-680, 0, 700]]},
       "speed": {"cruise": 1.5, "ease_in": 1.0}}]})";
  const scene::Scene s = scene::parse_scene(text, "far.json", VKSKIN_MODELS_DIR);
  vkskin::GpuScene gpu(*evaluator, s);
  for (uint64_t f : {0u, 45u, 90u}) {
    gpu.run_frame(f);
    const vkskin::ConformanceReport report = vkskin::check_scene_agents(s, gpu, f, 2);
    EXPECT_TRUE(report.pass()) << "frame " << f << ": positions worst " << report.positions.worst_error << " of "
                               << report.positions.worst_tolerance;
    EXPECT_GT(report.positions.count, 1000u);
  }
}

// An additive agent layer listed before a normal one: the pose kernel reads normal layers first, so
// the records are not in stack order; two primitives-worth of instances are not needed for that,
// but two agents of different stacks share the batch.
TEST_F(SceneGpu, AgentLayersOutOfKernelOrder) {
  const std::string text = R"({"format": "vkskin-scene/1", "fps": 25,
      "characters": {"fox": {"model": "Fox.glb", "scale": 0.02, "idle": "Survey",
          "locomotion": [{"clip": "Walk", "speed": 1.0}, {"clip": "Run", "speed": 2.6}]}},
      "agents": [
        {"character": "fox", "path": {"type": "polyline", "points": [[0, 0, 0], [6, 0, 1]]},
         "speed": {"cruise": 1.8, "ease_in": 1.0, "ease_out": 1.0, "ramp": "sine"},
         "layers": [{"clip": "Survey", "weight": 0.6, "mode": "additive", "mask": "b_Spine01_02", "wrap": "loop"},
                    {"clip": "Run", "weight": 0.3, "speed": 1.3, "wrap": "loop"},
                    {"clip": "Walk", "weight": 0.5, "mode": "additive", "reference": {"clip": "Run", "time": 0.2}}]},
        {"character": "fox", "start": 0.4, "phase": 0.3, "end": "pingpong",
         "path": {"type": "catmull-rom", "points": [[0, 0, 3], [3, 0, 5], [6, 0, 3]]},
         "speed": {"cruise": 0.7, "ease_in": 0.5}}]})";
  const scene::Scene s = scene::parse_scene(text, "order.json", VKSKIN_MODELS_DIR);
  vkskin::GpuScene gpu(*evaluator, s);
  // Agent 0: Walk, Run, Survey (idle) normal; Survey additive, Run normal, Walk additive: the
  // normal own layer is written before both additive ones.
  const uint32_t base = evaluator->resident_layer_record(0, 0);
  EXPECT_EQ(evaluator->resident_layer_record(0, 4), base + 3);
  EXPECT_EQ(evaluator->resident_layer_record(0, 3), base + 4);
  EXPECT_EQ(evaluator->resident_layer_record(0, 5), base + 5);
  for (uint64_t f = 0; f < 200; ++f) {
    gpu.run_frame(f);
    if (f % 20 != 0) continue;
    const vkskin::ConformanceReport poses = vkskin::check_scene_agents(s, gpu, f, 2);
    EXPECT_TRUE(poses.pass()) << "frame " << f;
    if (!poses.pass()) poses.print(stdout);
  }
}

// The feet for foot slide: read_joints gathers chosen joints of many instances in one readback;
// against the CPU reference's joint worlds at the GPU's phase, then the summaries of both.
TEST_F(SceneGpu, FeetForFootSlideMatchTheReference) {
  const scene::Scene s = scene::load_scene(oracle_scene());
  vkskin::GpuScene gpu(*evaluator, s);
  std::vector<gpu::Evaluator::JointRef> refs;
  std::vector<size_t> agent_of;
  for (size_t a = 0; a < s.agents.size(); ++a) {
    for (uint32_t j : s.characters[s.agents[a].character].feet) {
      refs.push_back({gpu.first_instance(a), j});
      agent_of.push_back(a);
    }
  }
  ASSERT_EQ(refs.size(), 8u);
  std::vector<glm::mat4> feet(refs.size());
  std::vector<std::vector<glm::dvec3>> gpu_track(refs.size()), cpu_track(refs.size());
  std::vector<std::vector<double>> speed(s.agents.size());
  double worst = 0.0;
  for (uint64_t f = 0; f < 60; ++f) {
    gpu.run_frame(f);
    evaluator->read_joints(refs, feet);
    const std::vector<gpu::AgentState> st = gpu.states();
    for (size_t a = 0; a < s.agents.size(); ++a) speed[a].push_back(st[a].speed);
    for (size_t k = 0; k < refs.size(); ++k) {
      const size_t a = agent_of[k];
      const scene::AgentPose pose = scene::evaluate_agent_pose(s, scene::agent_frame(s, a, f, double(st[a].phase)), false);
      const glm::dvec3 want(pose.joint_world.at(refs[k].joint)[3]);
      gpu_track[k].push_back(glm::dvec3(feet[k][3]));
      cpu_track[k].push_back(want);
      worst = std::max(worst, glm::length(gpu_track[k].back() - want));
    }
  }
  EXPECT_LE(worst, 1e-4);  // metres; SPEC 6's joint rule is 1e-5 (1 + |t|) per element
  scene::FootSlideSamples g, c;
  for (size_t k = 0; k < refs.size(); ++k) {
    const scene::Character& ch = s.characters[s.agents[agent_of[k]].character];
    scene::collect_foot_slide(gpu_track[k], speed[agent_of[k]], s.fps, scene::plant_tolerance(ch), g);
    scene::collect_foot_slide(cpu_track[k], speed[agent_of[k]], s.fps, scene::plant_tolerance(ch), c);
  }
  const scene::FootSlide gs = scene::summarize_foot_slide(g), cs = scene::summarize_foot_slide(c);
  EXPECT_GT(gs.samples, 0u);
  EXPECT_EQ(gs.samples, cs.samples);
  EXPECT_NEAR(gs.median_mps, cs.median_mps, 1e-3);
  EXPECT_NEAR(gs.p95_mps, cs.p95_mps, 1e-3);
  std::printf("[ feet ] worst %.2e m over 60 frames; foot slide median %.4f / %.4f m/s (GPU / CPU)\n", worst,
              gs.median_mps, cs.median_mps);
}

TEST(SceneCapacity, AgentsThatFit) {
  EXPECT_EQ(vkskin::agents_that_fit({10, 10, 10}, 25), 2u);
  EXPECT_EQ(vkskin::agents_that_fit({10, 10, 10}, 30), 3u);
  EXPECT_EQ(vkskin::agents_that_fit({10, 10, 10}, 9), 0u);
  EXPECT_EQ(vkskin::agents_that_fit({}, 0), 0u);
}

// A crowd beyond the device is refused before anything is allocated, saying how many fit.
TEST_F(SceneGpu, CrowdBeyondTheDeviceIsRefusedUpFront) {
  const double heap = double(ctx->device_local_heap_size());
  const std::string base =
      R"({"format": "vkskin-scene/1", "fps": 30, "characters": {"fox": {"model": "Fox.glb", "scale": 0.02,
          "locomotion": [{"clip": "Walk", "speed": 1.0}]}},
          "crowd": {"character": "fox", "seed": 3, "area": [50, 50], "path_points": 2, "path_type": "polyline",
                    "cruise": [1, 2], "count": 1}})";
  const scene::Scene one = scene::parse_scene(base, "one.json", VKSKIN_MODELS_DIR);
  const uint64_t align = ctx->properties().limits.minStorageBufferOffsetAlignment;
  const uint64_t per_agent = vkskin::agent_device_bytes(one, 0, align, true);
  ASSERT_GT(per_agent, 1728u * 16u);  // Fox's 1728 positions at least
  const double count = 1.25 * heap / double(per_agent);
  if (count > double(scene::kMaxAgents)) GTEST_SKIP() << "the device holds every crowd a scene may have";
  std::string text = base;
  text.replace(text.find("\"count\": 1"), 10, "\"count\": " + std::to_string(uint64_t(count)));
  const scene::Scene big = scene::parse_scene(text, "big.json", VKSKIN_MODELS_DIR);
  const uint64_t before = evaluator->device_memory_bytes();
  try {
    vkskin::GpuScene gpu(*evaluator, big);
    ADD_FAILURE() << "a crowd of " << big.agents.size() << " agents was accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("big.json: agents"), std::string::npos) << m;
    // Fox's assets were uploaded first (under 1 MiB), so the count may be a few below this one.
    const size_t fit = size_t((ctx->device_local_heap_size() - before) / per_agent);
    const size_t at = m.find("at most ");
    ASSERT_NE(at, std::string::npos) << m;
    const size_t said = std::stoul(m.substr(at + 8));
    EXPECT_LE(said, fit) << m;
    EXPECT_GE(said + 64, fit) << m;
    EXPECT_LT(said, big.agents.size());
    EXPECT_NE(m.find(" agents fit"), std::string::npos) << m;
  }
  // Nothing of the batch was allocated.
  EXPECT_LE(evaluator->device_memory_bytes(), before + (1u << 20));
}

}  // namespace
