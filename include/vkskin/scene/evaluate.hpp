// SPDX-License-Identifier: MIT
// The CPU reference of a scene (SPEC 10), in double precision.
//
// A frame of an agent is computed in three steps, each a plain function of plain data:
//  1. its phase: the only quantity with history. Its per-frame increment depends only on the
//     speed at the frame's midpoint, which is constant (0 or cruise) outside the ramps: there the
//     phase is the closed form frac(p + k dt rate), and only the ramps' frames are stepped one by
//     one (PhaseSchedule). SceneCursor holds every agent's phase at one frame; step_scene()
//     advances all of them by one frame (O(agents), no allocation), and agent_phase_at() reaches
//     any frame of one agent in O(log frames) + its ramp frames, with the same values.
//  2. agent_frame(): everything else in closed form at that frame: motion (distance, speed,
//     direction), heading and world transform, the locomotion blend. No allocation.
//  3. agent_layer_stack() / evaluate_agent_pose(): the SPEC 9 stack (2 locomotion slots, then the
//     agent's layers) and, through cpu::sample_layer_stack, the local pose, joint worlds (with the
//     agent's world applied) and skinned vertices in world space.
// A GPU stage can take steps 1 and 2 as they are (per agent: a phase, a MotionProfile and a path
// table), and the stack of step 3 as the layers it feeds the evaluator.
#pragma once

#include "vkskin/cpu/reference.hpp"
#include "vkskin/model/layers.hpp"
#include "vkskin/scene/scene.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <span>
#include <vector>

namespace vkskin::scene {

/// Where the phase recurrence of one agent has a closed form. Frame n's step uses the motion stage
/// at its midpoint t_n + dt / 2 (motion_stage), non-decreasing in n; frames [0, ramp_in) wait
/// (speed 0: the phase stands), [ramp_in, cruise) ramp in (stepped), [cruise, ramp_out) cruise
/// (p_n = frac(p_cruise + (n - cruise) cruise_step)), [ramp_out, arrived) ramp out (stepped),
/// [arrived, ...) stand. Frame numbers past kMaxFrame + 1 are kept as kMaxFrame + 1.
struct PhaseSchedule {
  uint64_t ramp_in = 0, cruise = 0, ramp_out = 0, arrived = 0;
  double cruise_step = 0.0;  ///< dt * rate(cruise)
};
PhaseSchedule phase_schedule(const Scene& scene, size_t agent);

/// Every agent's phase at frame `frame` (phase[i] for scene.agents[i]).
struct SceneCursor {
  uint64_t frame = 0;
  std::vector<double> phase;
  std::vector<PhaseSchedule> schedule;
  std::vector<double> cruise_phase;  ///< the phase at schedule.cruise, once reached
};

SceneCursor start_scene(const Scene& scene);  ///< frame 0: each agent's `phase`
/// The cursor at `frame` without stepping there: O(agents (log frame + ramp frames)).
SceneCursor cursor_at(const Scene& scene, uint64_t frame);
void step_scene(const Scene& scene, SceneCursor& cursor);  ///< frame -> frame + 1

/// p_{n+1} from p_n = phase for one agent, as step_scene() does it: standing frames keep it,
/// cruise frames take the closed form from cruise_phase (set here at frame p.cruise), ramp frames
/// step. A caller starting past p.cruise sets cruise_phase = agent_phase_at(p.cruise) first.
double next_phase(const Scene& scene, size_t agent, const PhaseSchedule& p, uint64_t frame, double phase,
                  double& cruise_phase);
/// p_{n+1} = frac(p_n + dt rate(v(t_n + dt / 2))) for one agent (SPEC 10).
double step_agent_phase(const Scene& scene, size_t agent, uint64_t frame, double phase);
/// p_frame: O(log frame) + the ramp frames before it. Throws vkskin::Error past kMaxFrame.
double agent_phase_at(const Scene& scene, size_t agent, uint64_t frame);
double agent_phase_at(const Scene& scene, size_t agent, uint64_t frame, const PhaseSchedule& schedule);
/// frac(x) in [0, 1), as the recurrence takes it.
double wrap_phase(double x);

struct AgentFrame {
  size_t agent = 0;
  uint64_t frame = 0;
  double time = 0.0;           ///< frame / fps
  MotionSample motion;         ///< distance on the path, travelled, speed, direction
  PathLocation location;       ///< u(distance)
  glm::dvec3 position{0.0};    ///< path(u(distance))
  glm::dvec2 direction{0.0};   ///< horizontal unit direction of travel (0: none anywhere)
  glm::dmat4 world{1.0};       ///< T(position) Ry(heading) S(scale)
  double phase = 0.0;
  LocomotionBlend blend;       ///< at motion.speed
};

AgentFrame agent_frame(const Scene& scene, size_t agent, uint64_t frame, double phase);

/// Weights of every locomotion clip (sorted order, as Character::locomotion) then idle, zeros
/// included; out.size() == weight_count(). Clip names: weight_clip(k).
size_t weight_count(const Character& character);
uint32_t weight_clip(const Character& character, size_t k);  ///< clip index into the model's clips
void agent_weights(const Scene& scene, const AgentFrame& frame, std::span<double> out);

/// The SPEC 9 stack of the frame: slot 0 the blend's first clip, slot 1 its second (weight 0 when
/// unused; both sample at phase * duration, looping; idle samples at scene time, looping), then
/// the agent's layers at scene time * speed with their own wrap. Clips index the character's
/// model, masks the character's masks. `out` keeps its capacity across calls.
void agent_layer_stack(const Scene& scene, const AgentFrame& frame, LayerStack& out);

struct AgentPose {
  cpu::LocalPose local;
  std::vector<glm::dmat4> joint_world;  ///< skeleton order, world space (agent world applied)
  std::vector<glm::dmat4> node_world;   ///< file node order (SPEC 4 "nodes")
  std::vector<cpu::SkinnedVertices> primitives;  ///< per Asset::primitives entry, world space
  /// SPEC 14: per Asset::meshes entry its effective morph weights (empty without targets), the
  /// stack's weights channels blended like translations (agent_morph_weights); filled with skin.
  std::vector<std::vector<double>> morph_weights;
};

/// The agent's morph weights of mesh `mesh` (an Asset::meshes index of its model) at the frame:
/// `stack` is agent_layer_stack(frame), blended by cpu::sample_layer_morph_weights (SPEC 9 / 14:
/// normal layers weighted with the mesh's defaults as rest term, then the additive ones). `out`
/// holds one entry per target, `scratch` two; nothing is allocated (the GPU scene's path).
void agent_morph_weights(const Scene& scene, const AgentFrame& frame, const LayerStack& stack, size_t mesh,
                         std::span<double> out, std::span<double> scratch);

/// Step 3 in full (allocates; this is the reference, not the fast path): morph (SPEC 14) then
/// skin, in double. skin = false leaves `primitives` and `morph_weights` empty (the joint worlds are what foot slide and baking need).
/// Without IK: foot_lock.hpp's evaluate_agent_pose_ik adds foot locking and look-at.
AgentPose evaluate_agent_pose(const Scene& scene, const AgentFrame& frame, bool skin = true);
/// node_world and (skin) primitives from pose.joint_world.
void finish_agent_pose(const Scene& scene, const AgentFrame& frame, AgentPose& pose, bool skin);

/// Foot slide of a run (SPEC 10): per agent and foot f, the world positions
/// joint_world[character.feet[f]] of evaluate_agent_pose over the frames and the agent's speeds go
/// to collect_foot_slide with this tolerance (2% of the character's height, times its scale);
/// summarize_foot_slide then gives the medians and 95th percentiles.
inline double plant_tolerance(const Character& character) { return 0.02 * character.height * character.scale; }

}  // namespace vkskin::scene
