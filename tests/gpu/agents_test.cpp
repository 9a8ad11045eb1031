// SPDX-License-Identifier: MIT
// The agent stage (gpu/agents.hpp, shaders/agents.comp) on its own plain inputs: the host's motion
// placed on a straight line, the heading, the blend weights, the phase and layer times passed
// through, input checks, and the resident batch rules.
#include "vkskin/gpu/agents.hpp"
#include "test_util.hpp"

#include "vkskin/model/error.hpp"

#include <cmath>

using namespace vkskin;
using namespace vkskin::test;

namespace {

// A straight polyline from (0, 0, 0) to (length, 0, 0) as the scene library builds it: one
// segment with control points at 1/3 and 2/3, so u = d / length; a table of 8 equal pieces.
gpu::AgentPath straight_path(float length) {
  gpu::AgentPath p;
  p.segments.push_back({glm::vec3(0), glm::vec3(length / 3, 0, 0), glm::vec3(2 * length / 3, 0, 0), glm::vec3(length, 0, 0)});
  p.segment_size.push_back(length);
  p.segment_still.emplace_back(1, 0, -1, 0);
  for (int k = 0; k < 8; ++k) {
    p.piece_segment.push_back(0);
    p.piece_u0.push_back(k / 8.0f);
    p.piece_u1.push_back((k + 1) / 8.0f);
    p.piece_end_length.push_back(length * (k + 1) / 8.0f);
  }
  return p;
}

// Clip speeds 1 and 3 m/s, durations 1 and 0.5 s, an idle of 2 s; forward +z, scale 0.5.
gpu::AgentCharacter walker(bool idle) {
  gpu::AgentCharacter c;
  c.clip_speed = {1.0f, 3.0f};
  c.clip_duration = {1.0f, 0.5f};
  c.has_idle = idle;
  c.idle_duration = 2.0f;
  c.forward_xz = {0.0f, 1.0f};
  c.scale = 0.5f;
  return c;
}

class AgentStageTest : public GpuTest {
 protected:
  // A resident batch of `agents` W1 instances (pose only), each with a stack of `layers` layers of
  // the W1 clip.
  gpu::ResidentTables prepare(size_t agents, uint32_t layers) {
    gpu::Evaluator& ev = make_evaluator();
    const Character w1 = make_w1_character();
    const SkeletonId skeleton = ev.add_skeleton(w1.skeleton);
    const ClipId clip = ev.add_clip(skeleton, w1.clip);
    std::vector<gpu::Instance> instances(agents);
    std::vector<Layer> stack(agents * layers);
    for (size_t a = 0; a < agents; ++a) {
      instances[a].skeleton = skeleton;
      instances[a].layer_first = uint32_t(a * layers);
      instances[a].layer_count = layers;
      for (uint32_t k = 0; k < layers; ++k) {
        stack[a * layers + k].clip = clip;
        stack[a * layers + k].wrap = WrapMode::Loop;
        stack[a * layers + k].weight = 0.0f;
      }
    }
    gpu::FrameOptions options;
    options.skin_vertices = false;
    const gpu::Status s = ev.prepare_resident(instances, stack, options);
    EXPECT_TRUE(s.ok()) << gpu::describe(s);
    layers_per_agent = layers;
    return ev.resident_tables();
  }
  // The records of agent a's stack (its one instance a), as the evaluator placed them.
  std::vector<uint32_t> records(uint32_t a) const {
    std::vector<uint32_t> r;
    for (uint32_t j = 0; j < layers_per_agent; ++j) r.push_back(evaluator->resident_layer_record(a, j));
    return r;
  }
  uint32_t layers_per_agent = 0;
};

TEST_F(AgentStageTest, StraightLineMotionHeadingAndWeightsInClosedForm) {
  const gpu::ResidentTables tables = prepare(2, 3);
  gpu::AgentScene scene;
  scene.fps = 30.0f;
  scene.paths.push_back(straight_path(20.0f));
  scene.characters.push_back(walker(true));
  for (uint32_t a = 0; a < 2; ++a) {
    gpu::AgentInput in;
    in.motion = {20.0f, a == 0 ? 0.0f : 1.0f, 2.0f, 1.0f, 0.0f, 0.0f, gpu::AgentRamp::Linear, gpu::AgentEnd::Loop};
    in.phase = 0.25f;
    in.instance_first = a;
    in.layer_records = records(a);
    scene.agents.push_back(in);
  }
  gpu::AgentStage stage(*ctx, scene, tables);
  gpu::Evaluator& ev = *evaluator;
  for (uint64_t frame : {0u, 15u, 30u, 45u, 90u}) {
    // The host's motion: a linear ramp over 1 s to 2 m/s, d = tau^2 while ramping, then 1 + 2 (tau - 1).
    std::vector<gpu::AgentFrameMotion> motion(2);
    for (size_t a = 0; a < 2; ++a) {
      const double tau = double(frame) / 30.0 - (a == 0 ? 0.0 : 1.0);
      motion[a].distance = float(tau <= 0 ? 0.0 : tau < 1.0 ? tau * tau : 1.0 + 2.0 * (tau - 1.0));
      motion[a].speed = float(tau <= 0 ? 0.0 : tau < 1.0 ? 2.0 * tau : 2.0);
      motion[a].travelled = motion[a].distance;
      motion[a].phase = 0.25f + 0.01f * float(frame);
    }
    stage.set_frame(frame, motion);
    ASSERT_TRUE(ev.evaluate_resident(&stage).ok());
    EXPECT_EQ(stage.frame(), frame);
    const std::vector<gpu::AgentState> st = stage.read_state();
    for (size_t a = 0; a < 2; ++a) {
      SCOPED_TRACE("frame " + std::to_string(frame) + " agent " + std::to_string(a));
      // Linear ramp over 1 s to 2 m/s: d = tau^2 while ramping, then 1 + 2 (tau - 1).
      const double tau = double(frame) / 30.0 - (a == 0 ? 0.0 : 1.0);
      const double d = tau <= 0 ? 0.0 : tau < 1.0 ? tau * tau : 1.0 + 2.0 * (tau - 1.0);
      const double v = tau <= 0 ? 0.0 : tau < 1.0 ? 2.0 * tau : 2.0;
      EXPECT_EQ(st[a].phase, 0.25f + 0.01f * float(frame));
      EXPECT_NEAR(st[a].distance, d, 2e-6);
      EXPECT_NEAR(st[a].speed, v, 2e-6);
      EXPECT_NEAR(st[a].position.x, d, 2e-6);
      EXPECT_EQ(st[a].position.z, 0.0f);
      // forward +z turned onto +x: a quarter turn, (cos, sin) = (0, 1).
      EXPECT_NEAR(st[a].heading.x, 0.0, 1e-6);
      EXPECT_NEAR(st[a].heading.y, 1.0, 1e-6);
      // The blend: below 1 m/s walk and idle share v; between 1 and 3, walk 1 - a and run a.
      if (v < 1.0) {
        EXPECT_EQ(st[a].first, 0u);
        EXPECT_EQ(st[a].second, 2u);  // the idle slot
        EXPECT_NEAR(st[a].weight_first, v, 1e-6);
        EXPECT_NEAR(st[a].weight_second, 1.0 - v, 1e-6);
      } else {
        EXPECT_EQ(st[a].first, 0u);
        EXPECT_EQ(st[a].second, 1u);
        EXPECT_NEAR(st[a].weight_second, (v - 1.0) / 2.0, 1e-6);
      }
    }
    // The instance world the pose stage composed from: the root joint's world is the agent's.
    const glm::mat4 root = ev.joint_world(0)[0];
    const std::vector<gpu::AgentState> s0 = stage.read_state();
    EXPECT_NEAR(root[3].x, s0[0].position.x + 0.5f * make_w1_character().skeleton.rest[0].translation.z, 0.05);
  }
}

TEST_F(AgentStageTest, RejectsInputsItCannotRun) {
  const gpu::ResidentTables tables = prepare(2, 3);
  gpu::AgentScene base;
  base.paths.push_back(straight_path(10.0f));
  base.characters.push_back(walker(true));
  gpu::AgentInput in;
  in.motion = {10.0f, 0.0f, 1.0f, 0.0f, 0.0f, 9.0f, gpu::AgentRamp::Linear, gpu::AgentEnd::Stop};
  in.layer_records = records(0);
  base.agents.push_back(in);
  auto rejects = [&](const gpu::AgentScene& s, const std::string& text) {
    try {
      gpu::AgentStage stage(*ctx, s, tables);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  {
    gpu::AgentStage ok(*ctx, base, tables);
    std::vector<gpu::AgentFrameMotion> two(2);
    EXPECT_THROW(ok.set_frame(0, two), Error);  // one agent, two motions
  }
  gpu::AgentScene s = base;
  s.agents[0].own_layers.resize(6);  // 2 clips + idle + 6 = 9 layers
  s.agents[0].layer_records.resize(9);
  rejects(s, "the GPU stack holds 8");
  s = base;
  s.agents[0].layer_records[2] = 6;  // 6 records planned
  rejects(s, "layers outside the resident batch");
  s = base;
  s.agents[0].layer_records.pop_back();
  rejects(s, "one layer record per instance and stack layer");
  s = base;
  s.agents[0].instance_first = 2;
  rejects(s, "instances outside the resident batch");
  s = base;
  s.characters[0].clip_speed = {3.0f, 1.0f};
  rejects(s, "increasing");
  s = base;
  s.agents[0].motion.cruise = std::nanf("");
  rejects(s, "finite");
  s = base;
  s.agents[0].path = 1;
  rejects(s, "unknown character or path");
  s = base;
  s.paths[0].piece_end_length[3] = 0.5f;
  rejects(s, "lengths not increasing");
}

TEST_F(AgentStageTest, ResidentBatchRules) {
  const gpu::ResidentTables tables = prepare(3, 2);
  EXPECT_EQ(tables.instance_count, 3u);
  EXPECT_EQ(tables.layer_count, 6u);
  // Each instance has its own records, in stack order here (normal layers only).
  for (uint32_t a = 0; a < 3; ++a) EXPECT_EQ(records(a), (std::vector<uint32_t>{2 * a, 2 * a + 1}));
  EXPECT_EQ(evaluator->resident_layer_record(3, 0), UINT32_MAX);
  EXPECT_EQ(evaluator->resident_layer_record(0, 2), UINT32_MAX);
  gpu::Evaluator& ev = *evaluator;
  const uint64_t uploaded = ev.asset_upload_bytes();
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(ev.evaluate_resident().ok());
  EXPECT_EQ(ev.asset_upload_bytes(), uploaded);  // frames upload nothing
  EXPECT_EQ(ev.timings().upload_ms, 0.0);
  // evaluate() takes the tables over: the resident batch is gone.
  std::vector<gpu::Instance> one(1);
  ASSERT_TRUE(ev.evaluate(one).ok());
  EXPECT_EQ(ev.evaluate_resident().code, gpu::StatusCode::NoResidentBatch);
  EXPECT_EQ(ev.resident_tables().instances, VkBuffer(VK_NULL_HANDLE));
}

TEST(AgentCost, FrameCostStaysInsideTheLoopBudget) {
  gpu::AgentScene s;
  gpu::AgentCharacter c;
  for (int k = 0; k < 256; ++k) {
    c.clip_speed.push_back(1.0f + float(k));
    c.clip_duration.push_back(1.0f);
  }
  s.characters.push_back(c);
  gpu::AgentInput in;
  in.instance_count = 256;
  in.own_layers.resize(6);
  s.agents.push_back(in);
  EXPECT_LT(gpu::agent_frame_cost(s), gpu::kLoopBudget / 8);
}

}  // namespace
