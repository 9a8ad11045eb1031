// SPDX-License-Identifier: MIT
#include "vkskin/scene/evaluate.hpp"

#include "vkskin/cpu/layers.hpp"
#include "vkskin/cpu/morph.hpp"
#include "vkskin/model/error.hpp"

#include <algorithm>
#include <cmath>

namespace vkskin::scene {

namespace {

double speed_at(const Agent& agent, double t) { return sample_motion(agent.motion, t).speed; }

}  // namespace

void check_frame(const Scene& scene, uint64_t frame, const std::string& what) {
  if (frame <= kMaxFrame) return;
  throw Error(scene.file_name + ": " + what + " " + std::to_string(frame),
              "beyond SPEC 10's limit of 2^24 = " + std::to_string(kMaxFrame) + " frames");
}

double wrap_phase(double x) {
  const double f = x - std::floor(x);
  // x just below an integer can round to 1.0; the phase stays in [0, 1).
  return f < 1.0 ? f : 0.0;
}

PhaseSchedule phase_schedule(const Scene& scene, size_t agent) {
  const Agent& a = scene.agents.at(agent);
  const double dt = 1.0 / scene.fps;
  // The first frame whose midpoint stage is at least `stage` (binary search: the stage never
  // decreases with the frame).
  auto first_frame = [&](MotionStage stage) {
    uint64_t lo = 0, hi = kMaxFrame + 1;
    while (lo < hi) {
      const uint64_t mid = lo + (hi - lo) / 2;
      if (motion_stage(a.motion, frame_time(scene, mid) + 0.5 * dt) >= stage) {
        hi = mid;
      } else {
        lo = mid + 1;
      }
    }
    return lo;
  };
  PhaseSchedule p;
  p.ramp_in = first_frame(MotionStage::RampIn);
  p.cruise = first_frame(MotionStage::Cruise);
  p.ramp_out = first_frame(MotionStage::RampOut);
  p.arrived = first_frame(MotionStage::Arrived);
  p.cruise_step = dt * phase_rate(scene.characters[a.character].locomotion, a.motion.cruise);
  return p;
}

SceneCursor start_scene(const Scene& scene) {
  SceneCursor c;
  c.phase.reserve(scene.agents.size());
  c.schedule.reserve(scene.agents.size());
  for (size_t i = 0; i < scene.agents.size(); ++i) {
    c.phase.push_back(scene.agents[i].phase);
    c.schedule.push_back(phase_schedule(scene, i));
  }
  c.cruise_phase = c.phase;
  return c;
}

SceneCursor cursor_at(const Scene& scene, uint64_t frame) {
  check_frame(scene, frame);
  SceneCursor c = start_scene(scene);
  c.frame = frame;
  for (size_t i = 0; i < scene.agents.size(); ++i) {
    const PhaseSchedule& p = c.schedule[i];
    c.phase[i] = agent_phase_at(scene, i, frame, p);
    if (frame > p.cruise) c.cruise_phase[i] = agent_phase_at(scene, i, p.cruise, p);
  }
  return c;
}

double step_agent_phase(const Scene& scene, size_t agent, uint64_t frame, double phase) {
  const Agent& a = scene.agents[agent];
  const double dt = 1.0 / scene.fps;
  const double midpoint = frame_time(scene, frame) + 0.5 * dt;
  return step_phase(scene.characters[a.character].locomotion, phase, dt, speed_at(a, midpoint));
}

double next_phase(const Scene& scene, size_t agent, const PhaseSchedule& p, uint64_t n, double phase,
                  double& cruise_phase) {
  if (n < p.ramp_in || n >= p.arrived) return phase;  // standing: the phase does not move
  if (n >= p.cruise && n < p.ramp_out) {
    if (n == p.cruise) cruise_phase = phase;
    return wrap_phase(cruise_phase + double(n + 1 - p.cruise) * p.cruise_step);
  }
  return step_agent_phase(scene, agent, n, phase);
}

void step_scene(const Scene& scene, SceneCursor& cursor) {
  for (size_t i = 0; i < scene.agents.size() && i < cursor.phase.size(); ++i) {
    cursor.phase[i] = next_phase(scene, i, cursor.schedule[i], cursor.frame, cursor.phase[i], cursor.cruise_phase[i]);
  }
  ++cursor.frame;
}

double agent_phase_at(const Scene& scene, size_t agent, uint64_t frame) {
  return agent_phase_at(scene, agent, frame, phase_schedule(scene, agent));
}

double agent_phase_at(const Scene& scene, size_t agent, uint64_t frame, const PhaseSchedule& p) {
  check_frame(scene, frame);
  double phase = scene.agents.at(agent).phase;
  // Ramp in, stepped; cruise in closed form; ramp out, stepped; standing frames change nothing.
  for (uint64_t n = p.ramp_in; n < std::min(frame, p.cruise); ++n) phase = step_agent_phase(scene, agent, n, phase);
  if (frame > p.cruise && p.ramp_out > p.cruise) {
    phase = wrap_phase(phase + double(std::min(frame, p.ramp_out) - p.cruise) * p.cruise_step);
  }
  for (uint64_t n = p.ramp_out; n < std::min(frame, p.arrived); ++n) phase = step_agent_phase(scene, agent, n, phase);
  return phase;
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
  out.references = scene.characters[a.character].references;
  Layer first;
  const LocomotionClip& c0 = space.clips[frame.blend.first];
  first.clip = ClipId(c0.clip);
  first.time = frame.phase * c0.duration;
  first.wrap = WrapMode::Loop;
  first.weight = frame.blend.weight_first;
  out.layers.push_back(first);
  Layer second;
  if (frame.blend.second_is_idle) {
    second.clip = ClipId(space.idle->clip);
    second.time = frame.time;  // idle loops in scene time
  } else {
    const LocomotionClip& c1 = space.clips[frame.blend.second];
    second.clip = ClipId(c1.clip);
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
  finish_agent_pose(scene, frame, pose, skin);
  return pose;
}

void agent_morph_weights(const Scene& scene, const AgentFrame& frame, const LayerStack& stack, size_t mesh,
                         std::span<double> out, std::span<double> scratch) {
  const Character& ch = scene.characters[scene.agents[frame.agent].character];
  const io::Asset& asset = scene.models[ch.model];
  cpu::sample_layer_morph_weights(asset.meshes.at(mesh), asset.clips, ch.masks, stack, out, scratch);
}

void finish_agent_pose(const Scene& scene, const AgentFrame& frame, AgentPose& pose, bool skin) {
  const Character& ch = scene.characters[scene.agents[frame.agent].character];
  const io::Asset& asset = scene.models[ch.model];
  pose.node_world.clear();
  pose.primitives.clear();
  pose.morph_weights.clear();
  pose.node_world.reserve(asset.joint_of_node.size());
  for (int32_t j : asset.joint_of_node) pose.node_world.push_back(pose.joint_world.at(size_t(j)));
  if (!skin) return;
  LayerStack stack;
  agent_layer_stack(scene, frame, stack);
  validate_layer_stack(stack, asset.skeleton, asset.clips, ch.masks);
  for (const SkinnedMesh& mesh : asset.meshes) {
    const size_t n = mesh.morph_targets.size();
    std::vector<double> weights(n), scratch(2 * n);
    cpu::sample_layer_morph_weights(mesh, asset.clips, ch.masks, stack, weights, scratch);
    pose.morph_weights.push_back(std::move(weights));
  }
  for (const io::SkinnedPrimitive& prim : asset.primitives) {
    const SkinnedMesh& mesh = asset.meshes.at(prim.mesh_index);
    // SPEC 14 then SPEC 3: morphed bind vertices (skipped when every weight is 0), linear blend.
    pose.primitives.push_back(cpu::skin_morphed(mesh, cpu::skinning_matrices(mesh, pose.joint_world),
                                                pose.morph_weights.at(prim.mesh_index), false));
  }
}

}  // namespace vkskin::scene
