// SPDX-License-Identifier: MIT
// Scenes (SPEC 10) on both backends for the commands: the adapter from scene::Scene (the double
// precision CPU reference in src/scene) to the GPU's plain agent inputs (gpu/agents.hpp) and its
// resident batch, one agent's frame as `eval` reports it, and the GPU-vs-CPU check of a scene.
// gpu knows nothing of scenes; this file is the only place where both meet.
#pragma once

#include "vkskin/runtime/compare.hpp"
#include "vkskin/runtime/evaluate.hpp"
#include "vkskin/cpu/bounds.hpp"
#include "vkskin/gpu/agents.hpp"
#include "vkskin/gpu/evaluator.hpp"
#include "vkskin/scene/evaluate.hpp"
#include "vkskin/scene/scene.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vkskin {

/// The scene's camera as a frustum for culling (docs/gpu.md, "Culling and LOD"): SPEC 10's eye, target
/// and fov_y_deg, SPEC 12's 1280 x 720 image (aspect 16:9), near 0.1 m and far 10 km (decided
/// here: the file has no clip range). Throws vkskin::Error "<scene>: camera: ..." for a camera
/// make_frustum refuses, or when the scene has no camera. fov_y_deg replaces the camera's.
cpu::Frustum scene_frustum(const scene::Scene& scene, std::optional<double> fov_y_deg = std::nullopt);

/// The GPU's float copy of a path (scene::Path).
gpu::AgentPath to_agent_path(const scene::Path& path);

/// Device bytes one agent of `character` takes in a resident batch (frame outputs with the
/// storage alignment, instance, chunk and layer records, the agent stage's share); `align` is
/// minStorageBufferOffsetAlignment (at least 16).
uint64_t agent_device_bytes(const scene::Scene& scene, size_t agent, uint64_t align, bool skin);
/// How many agents of the given per-agent sizes fit `free_bytes`, taken in order.
size_t agents_that_fit(const std::vector<uint64_t>& bytes_per_agent, uint64_t free_bytes);

/// A scene resident on the GPU: every model uploaded once, one instance per skinned primitive per
/// agent, each agent's stack [locomotion clips, idle, own layers] planned once, the agent stage.
class GpuScene {
 public:
  /// Throws vkskin::Error "<scene>: agents: N agents need X MiB ...: at most M fit" when the crowd
  /// does not fit the device (checked before anything is allocated), else as the evaluator does.
  /// cull: frustum culling of every frame (FrameOptions::cull), e.g. scene_frustum(scene).
  /// [agent_first, agent_end): the agents uploaded and run (eval --agents A:B runs only those),
  /// widened to every agent one of them looks at (agent_first() / agent_end() say what ran).
  GpuScene(gpu::Evaluator& evaluator, const scene::Scene& scene, bool skin = true, const cpu::Frustum* cull = nullptr,
           size_t agent_first = 0, size_t agent_end = SIZE_MAX);
  ~GpuScene();

  /// Runs frame `frame`: the agents' motion and phases from the double reference (the next frame
  /// one step from the last, any other in O(log frame) + ramp frames per agent), the rest on the
  /// GPU. Throws vkskin::Error "<scene>: gpu frame N: <status>" when the frame fails, and for a
  /// frame past SPEC 10's limit.
  void run_frame(uint64_t frame);
  uint64_t next_frame() const { return next_frame_; }
  size_t agent_first() const { return first_; }
  size_t agent_end() const { return end_; }
  /// Culling from the next frame on (nullptr: off); throws vkskin::Error when the evaluator refuses.
  void set_cull(const cpu::Frustum* cull);

  /// states()[a - agent_first()] is scene agent a's.
  std::vector<gpu::AgentState> states() const { return stage_->read_state(); }
  uint32_t first_instance(size_t agent) const { return first_instance_[agent - first_]; }
  /// Agent `agent`'s node worlds and primitives (Asset::meshes order) of the last frame.
  AssetPose read_pose(size_t agent) const;
  /// Agent `agent`'s foot locks after the last frame (one per leg of its character's foot_lock).
  std::vector<gpu::FootLockState> foot_locks(size_t agent) const;
  uint64_t vertices_per_frame() const { return vertices_; }
  uint64_t joints_per_frame() const { return joints_; }
  const gpu::Evaluator& evaluator() const { return evaluator_; }

 private:
  gpu::Evaluator& evaluator_;
  const scene::Scene& scene_;
  std::vector<uint32_t> first_instance_;
  std::unique_ptr<gpu::AgentStage> stage_;
  size_t first_ = 0, end_ = 0;
  /// The range's phases of frame next_frame_ (host, double; scene::next_phase steps them).
  uint64_t next_frame_ = UINT64_MAX;
  std::vector<scene::PhaseSchedule> schedule_;
  std::vector<double> phase_, cruise_phase_;
  std::vector<gpu::AgentFrameMotion> motion_;  ///< what the stage gets per frame
  std::vector<double> weights_;                ///< scratch: one agent's blend weights
  uint64_t vertices_ = 0, joints_ = 0;
  /// SPEC 14: the batch's morph weights (FrameOptions::morph_weights), rewritten before each frame
  /// by write_morph_weights; per agent the first of its meshes' weights (Asset::meshes order).
  std::vector<float> morph_weights_;
  std::vector<size_t> agent_morph_first_;
  std::vector<double> morph_out_, morph_scratch_;  ///< scratch: one mesh's weights
  LayerStack stack_;                               ///< scratch: one agent's stack
  void write_morph_weights(uint64_t frame, double t);
};

/// One agent at one frame as `eval` writes it (SPEC 10): primitives per Asset::primitives entry.
struct SceneAgentResult {
  size_t agent = 0;
  glm::dmat4 world{1.0};
  double distance = 0.0, speed = 0.0, phase = 0.0;
  std::vector<double> weights;  ///< scene::weight_count order: locomotion clips (sorted), then idle
  std::vector<glm::dmat4> node_world;
  std::vector<PrimitiveResult> primitives;
  struct Foot {
    uint32_t joint = 0;  ///< the leg's ankle (skeleton joint)
    bool locked = false;
    double weight = 0.0;
  };
  std::vector<Foot> feet;  ///< SPEC 13: per leg of the character's foot_lock
};

/// The CPU reference (double; the phase, and the foot locks, replayed from frame 0).
SceneAgentResult cpu_scene_agent(const scene::Scene& scene, size_t agent, uint64_t frame);
/// The GPU's agent after gpu.run_frame(frame): state and pose read back.
SceneAgentResult gpu_scene_agent(const scene::Scene& scene, const GpuScene& gpu, const gpu::AgentState& state,
                                 size_t agent);

/// The GPU agent world from its state, as agents.comp builds it (float).
glm::mat4 gpu_agent_world(const scene::Scene& scene, size_t agent, const gpu::AgentState& state);
/// The SPEC 10 weights of a GPU state (every locomotion clip, then idle).
std::vector<double> gpu_agent_weights(const scene::Scene& scene, size_t agent, const gpu::AgentState& state);

/// Agent state of the GPU against the CPU reference after the same frames (the scene conformance
/// check): distance, speed and world translation in metres, phase in cycles (circular), weights.
/// Tolerances (docs/scenes.md, "Agent stage"): distance 1e-5 (1 + L) m, speed 1e-5 (1 + cruise) m/s,
/// world translation 1e-5 (1 + |translation|) m (SPEC 6's joint rule), world 3x3 / scale 1e-5,
/// weights 1e-5, phase phase_tolerance(frames) cycles (the host's double phase rounded to float). worst_ratio is the largest error / tolerance.
struct AgentStateErrors {
  double distance = 0.0, speed = 0.0, translation = 0.0, rotation = 0.0, phase = 0.0, weight = 0.0;
  double worst_ratio = 0.0;
  std::string worst;  ///< "agent 3 phase"
  size_t agents = 0;
  uint64_t frames = 0;
  bool finite = true;
  bool pass() const { return finite && worst_ratio <= 1.0; }
};
/// The phase tolerance (cycles): 1e-6 at every frame (the phase no longer accumulates in float).
double phase_tolerance(uint64_t frames);
void compare_agent_state(const scene::Scene& scene, size_t agent, const gpu::AgentState& gpu,
                         const scene::AgentFrame& cpu, AgentStateErrors& errors);

/// Poses of `count` agents spread over the scene (first and last included) of the GPU's frame
/// `frame`, against the CPU reference (its own phase); positions are held to SPEC 6 times the
/// character's scale.
[[nodiscard]] ConformanceReport check_scene_agents(const scene::Scene& scene, const GpuScene& gpu, uint64_t frame,
                                                   uint32_t count, AgentStateErrors* state_errors = nullptr);

}  // namespace vkskin
