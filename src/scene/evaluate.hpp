// The CPU reference of a scene (SPEC 10), in double precision.
//
// A frame of an agent is computed in three steps, each a plain function of plain data:
//  1. its phase: the only quantity with history. SceneCursor holds every agent's phase at one
//     frame; step_scene() advances all of them by one frame (O(agents), no allocation), and
//     agent_phase_at() replays one agent from frame 0 (O(frame)).
//  2. agent_frame(): everything else in closed form at that frame: motion (distance, speed,
//     direction), heading and world transform, the locomotion blend. No allocation.
//  3. agent_layer_stack() / evaluate_agent_pose(): the SPEC 9 stack (2 locomotion slots, then the
//     agent's layers) and, through cpu::sample_layer_stack, the local pose, joint worlds (with the
//     agent's world applied) and skinned vertices in world space.
// A GPU stage can take steps 1 and 2 as they are (per agent: a phase, a MotionProfile and a path
// table), and the stack of step 3 as the layers it feeds the evaluator.
#pragma once

#include "cpu/reference.hpp"
#include "model/layers.hpp"
#include "scene/scene.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <span>
#include <vector>

namespace vkskin::scene {

// Every agent's phase at frame `frame` (phase[i] for scene.agents[i]).
struct SceneCursor {
  uint64_t frame = 0;
  std::vector<double> phase;
};

SceneCursor start_scene(const Scene& scene);  // frame 0: each agent's `phase`
void step_scene(const Scene& scene, SceneCursor& cursor);  // frame -> frame + 1

// p_{n+1} = frac(p_n + dt rate(v(t_n + dt / 2))) for one agent (SPEC 10).
double step_agent_phase(const Scene& scene, size_t agent, uint64_t frame, double phase);
// p_frame, replayed from p_0: O(frame).
double agent_phase_at(const Scene& scene, size_t agent, uint64_t frame);

struct AgentFrame {
  size_t agent = 0;
  uint64_t frame = 0;
  double time = 0.0;           // frame / fps
  MotionSample motion;         // distance on the path, travelled, speed, direction
  PathLocation location;       // u(distance)
  glm::dvec3 position{0.0};    // path(u(distance))
  glm::dvec2 direction{0.0};   // horizontal unit direction of travel (0: none anywhere)
  glm::dmat4 world{1.0};       // T(position) Ry(heading) S(scale)
  double phase = 0.0;
  LocomotionBlend blend;       // at motion.speed
};

AgentFrame agent_frame(const Scene& scene, size_t agent, uint64_t frame, double phase);

// Weights of every locomotion clip (sorted order, as Character::locomotion) then idle, zeros
// included; out.size() == weight_count(). Clip names: weight_clip(k).
size_t weight_count(const Character& character);
uint32_t weight_clip(const Character& character, size_t k);  // clip index into the model's clips
void agent_weights(const Scene& scene, const AgentFrame& frame, std::span<double> out);

// The SPEC 9 stack of the frame: slot 0 the blend's first clip, slot 1 its second (weight 0 when
// unused; both sample at phase * duration, looping; idle samples at scene time, looping), then
// the agent's layers at scene time * speed with their own wrap. Clips index the character's
// model, masks the character's masks. `out` keeps its capacity across calls.
void agent_layer_stack(const Scene& scene, const AgentFrame& frame, LayerStack& out);

struct AgentPose {
  cpu::LocalPose local;
  std::vector<glm::dmat4> joint_world;  // skeleton order, world space (agent world applied)
  std::vector<glm::dmat4> node_world;   // file node order (SPEC 4 "nodes")
  std::vector<cpu::SkinnedVertices> primitives;  // per Asset::primitives entry, world space
};

// Step 3 in full (allocates; this is the reference, not the fast path). skin = false leaves
// `primitives` empty (the joint worlds are what foot slide and baking need).
AgentPose evaluate_agent_pose(const Scene& scene, const AgentFrame& frame, bool skin = true);

// Foot slide of a run (SPEC 10): per agent and foot f, the world positions
// joint_world[character.feet[f]] of evaluate_agent_pose over the frames and the agent's speeds go
// to collect_foot_slide with this tolerance (2% of the character's height, times its scale);
// summarize_foot_slide then gives the medians and 95th percentiles.
inline double plant_tolerance(const Character& character) { return 0.02 * character.height * character.scale; }

}  // namespace vkskin::scene
