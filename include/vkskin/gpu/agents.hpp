// SPDX-License-Identifier: MIT
// The GPU agent stage (SPEC 10 on the device; docs/scenes.md, "Agent stage"): agents moving along paths,
// their state (distance, speed, heading, blend weights) resident in device memory and computed by
// shaders/agents.comp, recorded before the pose stage in the evaluator's own submit
// (Evaluator::prepare_resident / evaluate_resident). Per frame the host gives the frame time and
// each agent's motion and phase (AgentFrameMotion, from the double-precision reference: the phase
// is a recurrence over all earlier frames, and float32 loses it within minutes of scene time);
// the stage places the agents on their paths and writes their instance world matrices and the
// time and weight of their layer records straight into the tables the pose stage reads.
//
// gpu knows nothing of scenes: the inputs below are plain float data (the app converts a
// scene::Scene, whose double-precision CPU reference the conformance tests hold this stage to).
// An agent's layer stack, as the caller planned it with prepare_resident (one per instance of the
// agent), is
//   [locomotion clip 0 .. n-1 (sorted by speed), idle (if any), the agent's own layers]
// (at most kMaxInstanceLayers): the stage sets the locomotion and idle weights (SPEC 10's blend,
// zeros included) and every layer's clip-local time; the own layers keep their planned weights.
#pragma once

#include "vkskin/gpu/evaluator.hpp"

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace vkskin::gpu {

/// A path as cubic Bezier segments with its arc-length table (scene::Path in float).
struct AgentPath {
  std::vector<std::array<glm::vec3, 4>> segments;
  std::vector<float> segment_size;         ///< control polygon length (scale of the zero-direction test)
  std::vector<glm::vec4> segment_still;    ///< per segment: still_forward (x, z), still_backward (x, z)
  std::vector<uint32_t> piece_segment;     ///< arc-length table: piece i lies on segment piece_segment[i]
  std::vector<float> piece_u0, piece_u1;   ///< its parameter range
  std::vector<float> piece_end_length;     ///< length from the path start to its end (increasing)
};

enum class AgentRamp : uint32_t { Linear = 0, Sine = 1, SmoothStep = 2 };
enum class AgentEnd : uint32_t { Stop = 0, Loop = 1, PingPong = 2 };

/// scene::MotionProfile in float.
struct AgentMotion {
  float length = 0.0f, start = 0.0f, cruise = 0.0f, ease_in = 0.0f, ease_out = 0.0f, cruise_time = 0.0f;
  AgentRamp ramp = AgentRamp::Linear;
  AgentEnd end = AgentEnd::Stop;
};

/// A character's locomotion blend space and placement.
struct AgentCharacter {
  std::vector<float> clip_speed;     ///< strictly increasing, > 0
  std::vector<float> clip_duration;  ///< > 0
  bool has_idle = false;
  float idle_duration = 0.0f;
  glm::vec2 forward_xz{0.0f, 1.0f};  ///< unit horizontal forward axis (model space)
  float scale = 1.0f;
};

/// An agent's own layer: sampled at wrap(scene time * speed) of its clip.
struct AgentLayerTime {
  float speed = 1.0f;
  float duration = 0.0f;
  WrapMode wrap = WrapMode::Clamp;
};

struct AgentInput {
  uint32_t character = 0;  ///< index into AgentScene::characters
  uint32_t path = 0;       ///< index into AgentScene::paths
  AgentMotion motion;
  float phase = 0.0f;      ///< p_0 in [0, 1)
  uint32_t instance_first = 0, instance_count = 1;  ///< the agent's instances (one per skinned primitive)
  std::vector<AgentLayerTime> own_layers;           ///< after locomotion and idle
  /// Per instance of the agent, per layer of its stack: the GpuLayer record the evaluator wrote it
  /// to (Evaluator::resident_layer_record); instance_count x stack size entries.
  std::vector<uint32_t> layer_records;
};

struct AgentScene {
  std::vector<AgentPath> paths;
  std::vector<AgentCharacter> characters;
  std::vector<AgentInput> agents;
  float fps = 30.0f;
};

/// One agent's motion at one frame, from the host (scene::sample_motion and the phase recurrence).
struct AgentFrameMotion {
  float distance = 0.0f;   ///< on the path, [0, length]
  float speed = 0.0f;      ///< >= 0
  float travelled = 0.0f;  ///< since the start; <= 0 before it (the heading looks ahead then)
  float direction = 1.0f;  ///< +1 along the path, -1 on a pingpong return
  float phase = 0.0f;      ///< [0, 1)
  /// Clip-local times (gpu::clip_local_time of the scene time) of the stack's layers after the
  /// locomotion clips: the idle (if any), then the own layers.
  std::array<float, 7> later_times{};
};

/// One agent's state as the stage last computed it (read back for eval and the conformance checks).
struct AgentState {
  float phase = 0.0f;  ///< the phase of the frame computed last
  float distance = 0.0f, speed = 0.0f, travelled = 0.0f;
  glm::vec3 position{0.0f};
  glm::vec2 heading{1.0f, 0.0f};  ///< (cos, sin) of the rotation about +Y
  uint32_t segment = 0;
  float u = 0.0f;
  uint32_t first = 0, second = 0;  ///< blend terms: clip indices; second == clip count: idle
  float weight_first = 1.0f, weight_second = 0.0f;
};

/// Loop iterations the stage's kernel runs per agent and frame at most: checked against kLoopBudget
/// when the stage is built.
uint32_t agent_frame_cost(const AgentScene& scene);

/// Bytes of device memory the stage holds per agent (parameters and state) and for the whole scene.
uint64_t agent_stage_bytes(const AgentScene& scene);

class AgentStage final : public FrameStage {
 public:
  /// Validates the scene (indices, counts, finite values, loop budget; throws vkskin::Error naming the
  /// item), uploads the paths, characters and agent parameters once, and the state at frame 0.
  /// `tables`: the evaluator's resident tables (Evaluator::resident_tables after prepare_resident).
  AgentStage(vk::Context& ctx, const AgentScene& scene, const ResidentTables& tables);
  ~AgentStage() override;
  AgentStage(const AgentStage&) = delete;
  AgentStage& operator=(const AgentStage&) = delete;

  /// The frame the next evaluate_resident(&stage) computes, with every agent's motion at it
  /// (motion.size() == agents; written to host-visible memory the kernel reads, so call it only
  /// between frames). Throws vkskin::Error for a wrong count or a frame past 2^32 - 1.
  void set_frame(uint64_t frame, std::span<const AgentFrameMotion> motion);
  uint64_t frame() const { return frame_; }

  /// FrameStage: records the agent kernel for frame().
  void record(VkCommandBuffer cmd) const override;
  void frame_done() override {}

  /// Readback (slow; tests and the CLI).
  std::vector<AgentState> read_state() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  uint64_t frame_ = 0;
};

}  // namespace vkskin::gpu
