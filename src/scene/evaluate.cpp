#include "scene/evaluate.hpp"

#include "cpu/layers.hpp"
#include "model/error.hpp"

#include <algorithm>

namespace vkskin::scene {

namespace {

double speed_at(const Agent& agent, double t) { return sample_motion(agent.motion, t).speed; }

}  // namespace

SceneCursor start_scene(const Scene& scene) {
  SceneCursor c;
  c.phase.reserve(scene.agents.size());
  for (const Agent& a : scene.agents) c.phase.push_back(a.phase);
  return c;
}

double step_agent_phase(const Scene& scene, size_t agent, uint64_t frame, double phase) {
  const Agent& a = scene.agents[agent];
  const double dt = 1.0 / scene.fps;
  const double midpoint = frame_time(scene, frame) + 0.5 * dt;
  return step_phase(scene.characters[a.character].locomotion, phase, dt, speed_at(a, midpoint));
}

void step_scene(const Scene& scene, SceneCursor& cursor) {
  for (size_t i = 0; i < scene.agents.size() && i < cursor.phase.size(); ++i) {
    cursor.phase[i] = step_agent_phase(scene, i, cursor.frame, cursor.phase[i]);
  }
  ++cursor.frame;
}

double agent_phase_at(const Scene& scene, size_t agent, uint64_t frame) {
  double p = scene.agents.at(agent).phase;
  for (uint64_t n = 0; n < frame; ++n) p = step_agent_phase(scene, agent, n, p);
  return p;
}

AgentFrame agent_frame(const Scene& scene, size_t agent, uint64_t frame, double phase) {
  const Agent& a = scene.agents[agent];
  const Character& ch = scene.characters[a.character];
  AgentFrame f;
  f.agent = agent;
  f.frame = frame;
  f.time = frame_time(scene, frame);
  f.motion = sample_motion(a.motion, f.time);
  f.location = locate(a.path, f.motion.distance);
  f.position = path_position(a.path, f.location);
  f.direction = travel_direction(a.path, f.location, f.motion.direction, f.motion.travelled <= 0.0);
  f.world = agent_world(f.position, heading_rotation(ch.forward_xz, f.direction), ch.scale);
  f.phase = phase;
  f.blend = locomotion_blend(ch.locomotion, f.motion.speed);
  return f;
}

size_t weight_count(const Character& character) {
  return character.locomotion.clips.size() + (character.locomotion.idle ? 1 : 0);
}

uint32_t weight_clip(const Character& character, size_t k) {
  const BlendSpace& s = character.locomotion;
  return k < s.clips.size() ? s.clips[k].clip : s.idle->clip;
}

void agent_weights(const Scene& scene, const AgentFrame& frame, std::span<double> out) {
  const Character& ch = scene.characters[scene.agents[frame.agent].character];
  if (out.size() != weight_count(ch)) throw Error("agent weights", "output span of the wrong size");
  blend_weights(ch.locomotion, frame.blend, out);
}

void agent_layer_stack(const Scene& scene, const AgentFrame& frame, LayerStack& out) {
  const Agent& a = scene.agents[frame.agent];
  const BlendSpace& space = scene.characters[a.character].locomotion;
  out.layers.clear();
  Layer first;
  const LocomotionClip& c0 = space.clips[frame.blend.first];
  first.clip = c0.clip;
  first.time = frame.phase * c0.duration;
  first.wrap = WrapMode::Loop;
  first.weight = frame.blend.weight_first;
  out.layers.push_back(first);
  Layer second;
  if (frame.blend.second_is_idle) {
    second.clip = space.idle->clip;
    second.time = frame.time;  // idle loops in scene time
  } else {
    const LocomotionClip& c1 = space.clips[frame.blend.second];
    second.clip = c1.clip;
    second.time = frame.phase * c1.duration;
  }
  second.wrap = WrapMode::Loop;
  second.weight = frame.blend.weight_second;
  out.layers.push_back(second);
  for (const Layer& l : a.layers) {
    Layer layer = l;
    layer.time = frame.time;  // sampled at scene time * speed with its own wrap
    out.layers.push_back(layer);
  }
}

AgentPose evaluate_agent_pose(const Scene& scene, const AgentFrame& frame, bool skin) {
  const Agent& a = scene.agents[frame.agent];
  const Character& ch = scene.characters[a.character];
  const io::Asset& asset = scene.models[ch.model];
  LayerStack stack;
  agent_layer_stack(scene, frame, stack);
  AgentPose pose;
  pose.local = cpu::sample_layer_stack(asset.skeleton, asset.clips, ch.masks, stack);
  pose.joint_world = cpu::compose(asset.skeleton, pose.local, frame.world);
  pose.node_world.reserve(asset.joint_of_node.size());
  for (int32_t j : asset.joint_of_node) pose.node_world.push_back(pose.joint_world.at(size_t(j)));
  if (skin) {
    for (const io::SkinnedPrimitive& prim : asset.primitives) {
      const SkinnedMesh& mesh = asset.meshes.at(prim.mesh_index);
      pose.primitives.push_back(cpu::skin_linear_blend(mesh, cpu::skinning_matrices(mesh, pose.joint_world)));
    }
  }
  return pose;
}

}  // namespace vkskin::scene
