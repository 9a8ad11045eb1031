// SPDX-License-Identifier: MIT
#include "vkskin/runtime/scene_gpu.hpp"

#include "vkskin/gpu/conformance.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/scene/foot_lock.hpp"
#include "vkskin/scene/locomotion.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace vkskin {
namespace {

uint64_t align_up(uint64_t v, uint64_t a) { return (v + a - 1) / a * a; }

std::string mib(uint64_t bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f MiB", double(bytes) / (1024.0 * 1024.0));
  return text;
}

size_t stack_size(const scene::Scene& s, size_t agent) {
  const scene::Agent& a = s.agents[agent];
  const scene::Character& ch = s.characters[a.character];
  return ch.locomotion.clips.size() + (ch.locomotion.idle ? 1 : 0) + a.layers.size();
}

gpu::AgentRamp to_ramp(scene::Ramp r) { return gpu::AgentRamp(uint32_t(r)); }
gpu::AgentEnd to_end(scene::EndMode e) { return gpu::AgentEnd(uint32_t(e)); }

// The pose's cpu::SkinnedVertices per Asset::primitives entry -> PrimitiveResult per Asset::meshes
// entry, with the mesh's morph weights.
std::vector<PrimitiveResult> by_mesh(const io::Asset& asset, const scene::AgentPose& pose) {
  const std::vector<cpu::SkinnedVertices>& per_primitive = pose.primitives;
  std::vector<PrimitiveResult> out(asset.meshes.size());
  std::vector<bool> done(asset.meshes.size(), false);
  for (size_t p = 0; p < asset.primitives.size() && p < per_primitive.size(); ++p) {
    const size_t m = asset.primitives[p].mesh_index;
    if (m >= out.size() || done[m]) continue;
    out[m] = {per_primitive[p].positions, per_primitive[p].normals, {}, {}};
    if (m < pose.morph_weights.size()) out[m].morph_weights = pose.morph_weights[m];
    done[m] = true;
  }
  return out;
}

std::vector<PrimitiveResult> mesh_to_primitives(const io::Asset& asset, const std::vector<PrimitiveResult>& per_mesh) {
  std::vector<PrimitiveResult> out;
  out.reserve(asset.primitives.size());
  for (const io::SkinnedPrimitive& p : asset.primitives) out.push_back(per_mesh.at(p.mesh_index));
  return out;
}

}  // namespace

gpu::AgentPath to_agent_path(const scene::Path& path) {
  gpu::AgentPath out;
  for (size_t k = 0; k < path.segments.size(); ++k) {
    const scene::BezierSegment& b = path.segments[k];
    out.segments.push_back({glm::vec3(b[0]), glm::vec3(b[1]), glm::vec3(b[2]), glm::vec3(b[3])});
    out.segment_size.push_back(float(glm::distance(b[0], b[1]) + glm::distance(b[1], b[2]) + glm::distance(b[2], b[3])));
    out.segment_still.emplace_back(glm::vec2(path.still_forward[k]), glm::vec2(path.still_backward[k]));
  }
  out.piece_segment = path.piece_segment;
  for (size_t k = 0; k < path.piece_end_length.size(); ++k) {
    out.piece_u0.push_back(float(path.piece_u0[k]));
    out.piece_u1.push_back(float(path.piece_u1[k]));
    out.piece_end_length.push_back(float(path.piece_end_length[k]));
  }
  return out;
}

uint64_t agent_device_bytes(const scene::Scene& s, size_t agent, uint64_t align, bool skin) {
  const io::Asset& asset = s.models[s.characters[s.agents[agent].character].model];
  const uint64_t a = std::max<uint64_t>(16, align);
  const size_t instances = std::max<size_t>(1, asset.meshes.size());
  uint64_t bytes = align_up(64ull * asset.skeleton.joint_count(), a) * instances;
  bytes += instances * (128 + 48);
  bytes += 32ull * stack_size(s, agent);
  bytes += 128 + 16ull * 5 * s.agents[agent].path.segments.size() + 16ull * s.agents[agent].path.piece_end_length.size();
  if (skin) {
    for (const SkinnedMesh& m : asset.meshes) {
      bytes += align_up(48ull * m.skin_joints.size(), a);
      const uint64_t stride = 16ull * (1 + (m.normals.empty() ? 0 : 1) + (m.tangents.empty() ? 0 : 1));
      bytes += align_up(stride * m.vertex_count(), a);
      bytes += 16ull * m.morph_targets.size();  // SPEC 14: one chunk-table texel per weight
    }
  }
  return bytes;
}

size_t agents_that_fit(const std::vector<uint64_t>& bytes_per_agent, uint64_t free_bytes) {
  uint64_t used = 0;
  for (size_t k = 0; k < bytes_per_agent.size(); ++k) {
    if (bytes_per_agent[k] > free_bytes - used) return k;
    used += bytes_per_agent[k];
  }
  return bytes_per_agent.size();
}

cpu::Frustum scene_frustum(const scene::Scene& s, std::optional<double> fov_y_deg) {
  if (!s.camera) throw Error(s.file_name + ": camera", "the scene has none to cull with");
  cpu::Camera c;
  c.eye = s.camera->eye;
  c.target = s.camera->target;
  c.fov_y_deg = fov_y_deg ? *fov_y_deg : s.camera->fov_y_deg;
  c.aspect = 1280.0 / 720.0;
  c.near = 0.1;
  c.far = 10000.0;
  try {
    return cpu::make_frustum(c);
  } catch (const Error& e) {
    throw Error(s.file_name + ": camera", e.problem(), e.code());
  }
}

GpuScene::GpuScene(gpu::Evaluator& evaluator, const scene::Scene& s, bool skin, const cpu::Frustum* cull,
                   size_t agent_first, size_t agent_end)
    : evaluator_(evaluator), scene_(s), first_(agent_first), end_(std::min(agent_end, s.agents.size())) {
  if (first_ >= end_) throw Error(s.file_name + ": agents", "the GPU scene needs at least one agent of the range");
  // An agent looking at another needs that one's instances in the batch (its world, each frame).
  for (size_t a = first_, end = end_; a < end; ++a) {
    const std::optional<scene::LookAt>& l = s.agents[a].look_at;
    if (!l || !l->agent) continue;
    first_ = std::min(first_, size_t(*l->agent));
    end_ = std::max(end_, size_t(*l->agent) + 1);
  }
  const std::string name = s.file_name;
  // Models once, clips on first use, masks per character.
  std::vector<GpuAsset> models;
  models.reserve(s.models.size());
  for (const io::Asset& asset : s.models) models.push_back(upload_asset(evaluator, asset));
  std::vector<std::vector<MaskId>> masks(s.characters.size());
  std::vector<std::vector<ReferenceId>> references(s.characters.size());
  for (size_t c = 0; c < s.characters.size(); ++c) {
    const scene::Character& ch = s.characters[c];
    for (const JointMask& m : ch.masks) masks[c].push_back(evaluator.add_mask(models[ch.model].skeleton, m));
    for (const LayerReference& r : ch.references) {
      references[c].push_back(evaluator.add_reference_pose(models[ch.model].clips[r.clip.value], r.time));
    }
  }

  // Capacity, before the batch allocates anything (lavapipe would overcommit host memory instead).
  vk::Context& ctx = evaluator.context();
  const uint64_t align = ctx.properties().limits.minStorageBufferOffsetAlignment;
  std::vector<uint64_t> per_agent(end_ - first_);
  uint64_t total = 0;
  for (size_t a = first_; a < end_; ++a) total += per_agent[a - first_] = agent_device_bytes(s, a, align, skin);
  const uint64_t heap = ctx.device_local_heap_size();
  const uint64_t held = evaluator.device_memory_bytes();
  const uint64_t free_bytes = heap > held ? heap - held : 0;
  if (total > free_bytes) {
    throw Error(name + ": agents", std::to_string(end_ - first_) + " agents need " + mib(total) +
                                       " of device memory, " + mib(free_bytes) + " are free on " +
                                       ctx.device_name() + ": at most " +
                                       std::to_string(agents_that_fit(per_agent, free_bytes)) + " agents fit");
  }

  std::vector<gpu::Instance> instances;
  size_t morph_count = 0, max_targets = 0;  // SPEC 14: every morphed instance's weights, the most of one mesh
  std::vector<Layer> layers;
  gpu::AgentScene as;
  as.fps = float(s.fps);
  for (const scene::Character& ch : s.characters) {
    gpu::AgentCharacter g;
    for (const scene::LocomotionClip& c : ch.locomotion.clips) {
      g.clip_speed.push_back(float(c.speed));
      g.clip_duration.push_back(float(c.duration));
    }
    g.has_idle = ch.locomotion.idle.has_value();
    if (g.has_idle) g.idle_duration = float(ch.locomotion.idle->duration);
    g.forward_xz = glm::vec2(ch.forward_xz);
    g.scale = float(ch.scale);
    as.characters.push_back(std::move(g));
  }
  first_instance_.resize(end_ - first_);
  for (size_t a = first_; a < end_; ++a) {
    const scene::Agent& agent = s.agents[a];
    const scene::Character& ch = s.characters[agent.character];
    const io::Asset& asset = s.models[ch.model];
    const GpuAsset& model = models[ch.model];
    gpu::AgentInput in;
    in.character = agent.character;
    in.path = uint32_t(as.paths.size());
    as.paths.push_back(to_agent_path(agent.path));
    const scene::MotionProfile& m = agent.motion;
    in.motion = {float(m.length), float(m.start), float(m.cruise), float(m.ease_in), float(m.ease_out),
                 float(m.cruise_time), to_ramp(m.ramp), to_end(m.end)};
    in.phase = float(agent.phase);
    if (in.phase >= 1.0f) in.phase = 0.0f;  // a phase just below 1 may round up to 1 in float
    const uint32_t layer_first = uint32_t(layers.size());
    // Planned at weight 0 (a full single layer would run as a plain clip); the stage sets weights.
    auto base_layer = [&](uint32_t clip) {
      Layer l;
      l.clip = model.clips[clip];
      l.wrap = WrapMode::Loop;
      l.weight = 0.0f;
      return l;
    };
    for (const scene::LocomotionClip& c : ch.locomotion.clips) layers.push_back(base_layer(c.clip));
    if (ch.locomotion.idle) layers.push_back(base_layer(ch.locomotion.idle->clip));
    for (const Layer& own : agent.layers) {
      Layer l;
      l.clip = model.clips[own.clip.value];
      l.mask = own.mask != kNoMask ? masks[agent.character].at(own.mask.value) : kNoMask;
      l.mode = own.mode;
      l.wrap = own.wrap;
      l.weight = own.weight;
      l.speed = own.speed;
      if (own.mode == LayerMode::Additive && own.reference != kNoReference) {
        l.reference = references[agent.character].at(own.reference.value);
      }
      layers.push_back(l);
      in.own_layers.push_back({float(own.speed), float(asset.clips[own.clip.value].duration), own.wrap});
    }
    in.instance_first = uint32_t(instances.size());
    first_instance_[a - first_] = in.instance_first;
    agent_morph_first_.push_back(morph_count);
    const size_t count = std::max<size_t>(1, model.meshes.size());
    for (size_t k = 0; k < count; ++k) {
      gpu::Instance inst;
      inst.skeleton = model.skeleton;
      inst.mesh = model.meshes.empty() ? kNoMesh : model.meshes[k];
      if (skin && !model.meshes.empty() && !asset.meshes[k].morph_targets.empty()) {
        // SPEC 14: the agent's weights of this mesh, rewritten by run_frame before each frame.
        inst.morph_first = uint32_t(morph_count);
        morph_count += asset.meshes[k].morph_targets.size();
        max_targets = std::max(max_targets, asset.meshes[k].morph_targets.size());
      }
      inst.layer_first = layer_first;
      inst.layer_count = uint32_t(stack_size(s, a));
      instances.push_back(inst);
      joints_ += asset.skeleton.joint_count();
      if (skin && !model.meshes.empty()) vertices_ += asset.meshes[k].vertex_count();
    }
    in.instance_count = uint32_t(count);
    as.agents.push_back(std::move(in));
  }
  // SPEC 13 (docs/ik.md, "Scenes"): per instance its legs' foot locks, then the look-at.
  std::vector<IkRequest> ik;
  std::vector<gpu::IkDrive> drives;
  for (size_t a = first_; a < end_; ++a) {
    const scene::Agent& agent = s.agents[a];
    const scene::Character& ch = s.characters[agent.character];
    std::vector<IkRequest> requests;
    std::vector<gpu::IkDrive> agent_drives;
    if (ch.foot_lock) {
      const double fall = ch.foot_lock->release > 0.0 ? 1.0 / (ch.foot_lock->release * s.fps) : 2.0;
      for (const scene::LockLeg& leg : ch.foot_lock->legs) {
        IkRequest r;
        r.start = leg.hip;
        r.mid = leg.knee;
        r.end = leg.ankle;
        r.has_mid_axis = false;  // the pose's bend; mid_axis (the rest bend) where the leg is straight
        r.mid_axis = leg.mid_axis;
        r.weight = 0.0;  // unlocked before frame 0
        r.keep_end_rotation = true;
        requests.push_back(r);
        gpu::IkDrive d;
        d.kind = gpu::IkDrive::Kind::FootLock;

        d.fall = float(fall);
        d.reach = float(ch.foot_lock->reach);
        d.follow = ch.foot_lock->follow;
        agent_drives.push_back(d);
      }
    }
    // Its target point, or a placeholder the device replaces with the target agent's position.
    scene::AgentFrame still;
    still.agent = a;
    if (std::optional<IkRequest> look = scene::look_at_request(s, still)) {
      requests.push_back(*look);
      gpu::IkDrive d;
      if (agent.look_at->agent) {
        d.kind = gpu::IkDrive::Kind::TargetInstance;
        d.target_instance = first_instance_[*agent.look_at->agent - first_];
      }
      agent_drives.push_back(d);
    }
    const gpu::AgentInput& in = as.agents[a - first_];
    for (uint32_t k = 0; k < in.instance_count; ++k) {
      gpu::Instance& inst = instances[in.instance_first + k];
      inst.ik_first = uint32_t(ik.size());
      inst.ik_count = uint32_t(requests.size());
      ik.insert(ik.end(), requests.begin(), requests.end());
      drives.insert(drives.end(), agent_drives.begin(), agent_drives.end());
    }
  }
  if (morph_count > UINT32_MAX / 2) throw Error(name + ": agents", "more than 2^31 morph weights in one batch");
  morph_weights_.assign(morph_count, 0.0f);
  morph_out_.resize(max_targets);
  morph_scratch_.resize(2 * max_targets);
  stack_.layers.reserve(kMaxLayers + 2);
  gpu::FrameOptions options;
  options.skin_vertices = skin && vertices_ > 0;
  options.morph_weights = morph_weights_;
  options.cull = cull != nullptr;
  if (cull != nullptr) options.frustum = *cull;
  const gpu::Status status = evaluator.prepare_resident(instances, layers, ik, drives, options);
  if (!status) throw Error(name + ": gpu batch", gpu::describe(status));
  // Where each instance's copy of its stack was written.
  for (size_t a = first_; a < end_; ++a) {
    gpu::AgentInput& in = as.agents[a - first_];
    const uint32_t layers_per_stack = uint32_t(stack_size(s, a));
    for (uint32_t k = 0; k < in.instance_count; ++k) {
      for (uint32_t j = 0; j < layers_per_stack; ++j) {
        const uint32_t record = evaluator.resident_layer_record(in.instance_first + k, j);
        if (record == UINT32_MAX) throw Error(name + ": agents[" + std::to_string(a) + "]", "its stack has no layer records");
        in.layer_records.push_back(record);
      }
    }
  }
  stage_ = std::make_unique<gpu::AgentStage>(ctx, as, evaluator.resident_tables());
  motion_.resize(end_ - first_);
  for (size_t a = first_; a < end_; ++a) schedule_.push_back(scene::phase_schedule(s, a));
  phase_.resize(end_ - first_);
  cruise_phase_.resize(end_ - first_);
  next_frame_ = UINT64_MAX;  // nothing run yet: the first frame is reached in closed form
}

GpuScene::~GpuScene() = default;

void GpuScene::set_cull(const cpu::Frustum* cull) {
  const gpu::Status status = evaluator_.set_resident_culling(cull);
  if (!status) throw Error(scene_.file_name + ": culling", gpu::describe(status));
}

namespace {

// gpu::clip_local_time from a double scene time, as the CPU reference wraps it.
float local_time(double t, double speed, WrapMode wrap, double duration) {
  const float f = float(cpu::wrap_time(t * speed, duration, wrap));
  if (wrap == WrapMode::Loop && duration > 0.0 && f >= float(duration)) return std::nextafter(float(duration), 0.0f);
  return f;
}

}  // namespace

void GpuScene::run_frame(uint64_t frame) {
  scene::check_frame(scene_, frame);
  if (frame != next_frame_) {
    for (size_t a = first_; a < end_; ++a) {
      const scene::PhaseSchedule& p = schedule_[a - first_];
      phase_[a - first_] = scene::agent_phase_at(scene_, a, frame, p);
      if (frame > p.cruise) cruise_phase_[a - first_] = scene::agent_phase_at(scene_, a, p.cruise, p);
      // The foot locks' device state is seeded from the reference at a jump (O(frame): a lock
      // has history); from then on the device steps it.
      const std::vector<scene::FootLockState> locks = scene::foot_locks_before(scene_, a, frame);
      const size_t instances = std::max<size_t>(1, scene_.models[scene_.characters[scene_.agents[a].character].model].meshes.size());
      for (size_t k = 0; k < instances; ++k) {
        for (size_t leg = 0; leg < locks.size(); ++leg) {
          const scene::FootLockState& c = locks[leg];
          gpu::FootLockState g;
          g.locked = c.locked;
          g.planted = c.planted;
          g.target = glm::vec3(c.target);
          g.weight = float(c.weight);
          evaluator_.set_resident_foot_lock(first_instance_[a - first_] + uint32_t(k), uint32_t(leg), g);
        }
      }
    }
  }
  const double t = scene::frame_time(scene_, frame);
  for (size_t a = first_; a < end_; ++a) {
    const scene::Agent& agent = scene_.agents[a];
    const scene::Character& ch = scene_.characters[agent.character];
    const io::Asset& asset = scene_.models[ch.model];
    const scene::MotionSample m = scene::sample_motion(agent.motion, t);
    gpu::AgentFrameMotion& g = motion_[a - first_];
    g.distance = float(m.distance);
    g.speed = float(m.speed);
    g.travelled = float(m.travelled);
    g.direction = float(m.direction);
    g.phase = float(phase_[a - first_]);
    if (g.phase >= 1.0f) g.phase = 0.0f;  // a phase just below 1 may round up to 1 in float
    if (ch.foot_lock) {
      // The frame's plant heights (the blend's weights are the host's closed form of the speed).
      weights_.resize(scene::weight_count(ch));
      scene::blend_weights(ch.locomotion, scene::locomotion_blend(ch.locomotion, m.speed), weights_);
      const size_t instances = std::max<size_t>(1, asset.meshes.size());
      for (size_t leg = 0; leg < ch.foot_lock->legs.size(); ++leg) {
        const float y = float(scene::plant_height(ch, ch.foot_lock->legs[leg], weights_));
        for (size_t i = 0; i < instances; ++i) {
          evaluator_.set_resident_plant_height(first_instance_[a - first_] + uint32_t(i), uint32_t(leg), y);
        }
      }
    }
    size_t k = 0;
    if (ch.locomotion.idle) g.later_times[k++] = local_time(t, 1.0, WrapMode::Loop, ch.locomotion.idle->duration);
    for (const Layer& l : agent.layers) {
      if (k < g.later_times.size()) g.later_times[k++] = local_time(t, l.speed, l.wrap, asset.clips[l.clip.value].duration);
    }
  }
  if (!morph_weights_.empty()) write_morph_weights(frame, t);
  stage_->set_frame(frame, motion_);
  const gpu::Status status = evaluator_.evaluate_resident(stage_.get());
  if (!status) throw Error(scene_.file_name + ": gpu frame " + std::to_string(frame), gpu::describe(status));
  for (size_t a = first_; a < end_; ++a) {
    const size_t k = a - first_;
    phase_[k] = scene::next_phase(scene_, a, schedule_[k], frame, phase_[k], cruise_phase_[k]);
  }
  next_frame_ = frame + 1;
}

// SPEC 14: each agent's morph weights of the frame from its CPU reference stack (double, rounded
// to float once), so both backends morph with the same weights; no allocation.
void GpuScene::write_morph_weights(uint64_t frame, double t) {
  size_t at = 0;
  for (size_t a = first_; a < end_; ++a) {
    const scene::Agent& agent = scene_.agents[a];
    const scene::Character& ch = scene_.characters[agent.character];
    const io::Asset& asset = scene_.models[ch.model];
    bool any = false;
    for (const SkinnedMesh& mesh : asset.meshes) any = any || !mesh.morph_targets.empty();
    if (!any) continue;
    // What agent_layer_stack reads of the frame: the agent, times, phase and the speed's blend.
    scene::AgentFrame f;
    f.agent = a;
    f.frame = frame;
    f.time = t;
    f.phase = phase_[a - first_];
    f.blend = scene::locomotion_blend(ch.locomotion, scene::sample_motion(agent.motion, t).speed);
    scene::agent_layer_stack(scene_, f, stack_);
    for (size_t m = 0; m < asset.meshes.size(); ++m) {
      const size_t n = asset.meshes[m].morph_targets.size();
      if (n == 0) continue;
      const std::span<double> out(morph_out_.data(), n);
      scene::agent_morph_weights(scene_, f, stack_, m, out, std::span<double>(morph_scratch_.data(), 2 * n));
      for (size_t k = 0; k < n; ++k) morph_weights_[at++] = float(out[k]);
    }
  }
  const gpu::Status status = evaluator_.set_resident_morph_weights(morph_weights_);
  if (!status) throw Error(scene_.file_name + ": gpu frame " + std::to_string(frame), gpu::describe(status));
}

AssetPose GpuScene::read_pose(size_t agent) const {
  const io::Asset& asset = scene_.models[scene_.characters[scene_.agents[agent].character].model];
  // The weights the frame used, per mesh (the defaults' empty lists without targets).
  MorphWeights weights;
  size_t at = agent_morph_first_[agent - first_];
  for (const SkinnedMesh& mesh : asset.meshes) {
    const size_t n = mesh.morph_targets.size();
    if (at + n > morph_weights_.size()) {  // not skinned: nothing morphed, the defaults listed
      weights.emplace_back(mesh.morph_weights.begin(), mesh.morph_weights.end());
      continue;
    }
    weights.emplace_back(morph_weights_.begin() + std::ptrdiff_t(at), morph_weights_.begin() + std::ptrdiff_t(at + n));
    at += n;
  }
  return read_gpu_pose(evaluator_, asset, first_instance_[agent - first_], &weights);
}

std::vector<gpu::FootLockState> GpuScene::foot_locks(size_t agent) const {
  std::vector<gpu::FootLockState> out;
  const scene::Character& ch = scene_.characters[scene_.agents[agent].character];
  if (!ch.foot_lock) return out;
  for (size_t leg = 0; leg < ch.foot_lock->legs.size(); ++leg) {
    out.push_back(evaluator_.resident_foot_lock(first_instance_[agent - first_], uint32_t(leg)));
  }
  return out;
}

SceneAgentResult cpu_scene_agent(const scene::Scene& s, size_t agent, uint64_t frame) {
  const scene::AgentFrame af = scene::agent_frame(s, agent, frame, scene::agent_phase_at(s, agent, frame));
  const scene::Character& ch = s.characters[s.agents[agent].character];
  const io::Asset& asset = s.models[ch.model];
  SceneAgentResult r;
  r.agent = agent;
  r.world = af.world;
  r.distance = af.motion.distance;
  r.speed = af.motion.speed;
  r.phase = af.phase;
  r.weights.resize(scene::weight_count(ch));
  scene::agent_weights(s, af, r.weights);
  std::vector<scene::FootLockState> locks = scene::foot_locks_before(s, agent, frame);
  scene::AgentPose pose = scene::evaluate_agent_pose_ik(s, af, locks, true);
  r.node_world = std::move(pose.node_world);
  r.primitives = mesh_to_primitives(asset, by_mesh(asset, pose));
  if (ch.foot_lock) {
    for (size_t leg = 0; leg < locks.size(); ++leg) {
      r.feet.push_back({ch.foot_lock->legs[leg].ankle, locks[leg].locked, locks[leg].weight});
    }
  }
  return r;
}

glm::mat4 gpu_agent_world(const scene::Scene& s, size_t agent, const gpu::AgentState& st) {
  const float scale = float(s.characters[s.agents[agent].character].scale);
  glm::mat4 m(0.0f);
  m[0] = glm::vec4(st.heading.x * scale, 0.0f, -st.heading.y * scale, 0.0f);
  m[1] = glm::vec4(0.0f, scale, 0.0f, 0.0f);
  m[2] = glm::vec4(st.heading.y * scale, 0.0f, st.heading.x * scale, 0.0f);
  m[3] = glm::vec4(st.position, 1.0f);
  return m;
}

std::vector<double> gpu_agent_weights(const scene::Scene& s, size_t agent, const gpu::AgentState& st) {
  const scene::Character& ch = s.characters[s.agents[agent].character];
  std::vector<double> w(scene::weight_count(ch), 0.0);
  if (st.first < w.size()) w[st.first] += st.weight_first;
  if (st.second < w.size()) w[st.second] += st.weight_second;
  return w;
}

SceneAgentResult gpu_scene_agent(const scene::Scene& s, const GpuScene& gpu, const gpu::AgentState& st, size_t agent) {
  const io::Asset& asset = s.models[s.characters[s.agents[agent].character].model];
  SceneAgentResult r;
  r.agent = agent;
  r.world = glm::dmat4(gpu_agent_world(s, agent, st));
  r.distance = st.distance;
  r.speed = st.speed;
  r.phase = st.phase;
  r.weights = gpu_agent_weights(s, agent, st);
  AssetPose pose = gpu.read_pose(agent);
  r.node_world = std::move(pose.node_world);
  r.primitives = mesh_to_primitives(asset, pose.primitives);
  const scene::Character& ch = s.characters[s.agents[agent].character];
  const std::vector<gpu::FootLockState> locks = gpu.foot_locks(agent);
  for (size_t leg = 0; leg < locks.size(); ++leg) {
    r.feet.push_back({ch.foot_lock->legs[leg].ankle, locks[leg].locked, double(locks[leg].weight)});
  }
  return r;
}

double phase_tolerance(uint64_t) { return 1e-6; }

void compare_agent_state(const scene::Scene& s, size_t agent, const gpu::AgentState& g, const scene::AgentFrame& c,
                         AgentStateErrors& e) {
  const scene::Agent& a = s.agents[agent];
  const scene::Character& ch = s.characters[a.character];
  const glm::dmat4 gw(gpu_agent_world(s, agent, g));
  double rotation = 0.0, translation = 0.0, extent = 0.0;
  for (int col = 0; col < 3; ++col) {
    for (int row = 0; row < 3; ++row) {
      rotation = std::max(rotation, gpu::component_error(c.world[col][row], gw[col][row]) / ch.scale);
    }
    translation = std::max(translation, gpu::component_error(c.world[3][col], gw[3][col]));
    extent = std::max(extent, std::abs(c.world[3][col]));
  }
  double phase = gpu::component_error(c.phase, g.phase);
  phase = std::min(phase, std::abs(1.0 - phase));  // circular
  std::vector<double> cw(scene::weight_count(ch));
  scene::agent_weights(s, c, cw);
  const std::vector<double> gw8 = gpu_agent_weights(s, agent, g);
  double weight = 0.0;
  for (size_t k = 0; k < cw.size(); ++k) weight = std::max(weight, gpu::component_error(cw[k], gw8[k]));
  struct Item {
    const char* name;
    double error, tolerance;
    double AgentStateErrors::*max;
  };
  const Item items[] = {
      {"distance", gpu::component_error(c.motion.distance, g.distance), 1e-5 * (1.0 + a.path.length), &AgentStateErrors::distance},
      {"speed", gpu::component_error(c.motion.speed, g.speed), 1e-5 * (1.0 + a.motion.cruise), &AgentStateErrors::speed},
      {"world translation", translation, 1e-5 * (1.0 + extent), &AgentStateErrors::translation},
      {"world rotation", rotation, 1e-5, &AgentStateErrors::rotation},
      {"phase", phase, phase_tolerance(c.frame), &AgentStateErrors::phase},
      {"weights", weight, 1e-5, &AgentStateErrors::weight}};
  for (const Item& it : items) {
    if (!std::isfinite(it.error)) {
      if (e.finite) e.worst = "agent " + std::to_string(agent) + " " + it.name + " not finite";
      e.finite = false;
      continue;
    }
    e.*it.max = std::max(e.*it.max, it.error);
    const double ratio = it.error / it.tolerance;
    if (ratio > e.worst_ratio) {
      e.worst_ratio = ratio;
      if (e.finite) e.worst = "agent " + std::to_string(agent) + " " + it.name;
    }
  }
  e.frames = c.frame;
  ++e.agents;
}

ConformanceReport check_scene_agents(const scene::Scene& s, const GpuScene& gpu, uint64_t frame, uint32_t count,
                                     AgentStateErrors* state_errors) {
  ConformanceReport report;
  const size_t agents = gpu.agent_end() - gpu.agent_first();
  count = uint32_t(std::min<size_t>(count, agents));
  const std::vector<gpu::AgentState> states = gpu.states();
  for (uint32_t k = 0; k < count; ++k) {
    const size_t a = gpu.agent_first() + (count == 1 ? 0 : k * (agents - 1) / (count - 1));
    const scene::Character& ch = s.characters[s.agents[a].character];
    const io::Asset& asset = s.models[ch.model];
    // The reference frame at the reference phase: the GPU's is the host's, rounded to float.
    const scene::AgentFrame af = scene::agent_frame(s, a, frame, scene::agent_phase_at(s, a, frame));
    if (state_errors != nullptr) compare_agent_state(s, a, states[a - gpu.agent_first()], af, *state_errors);
    std::vector<scene::FootLockState> locks = scene::foot_locks_before(s, a, frame);
    scene::AgentPose pose = scene::evaluate_agent_pose_ik(s, af, locks, true);
    AssetPose cpu_pose{std::move(pose.node_world), by_mesh(asset, pose)};
    compare_pose(asset, gpu.read_pose(a), cpu_pose, "agent " + std::to_string(a), report, ch.scale);
  }
  return report;
}

}  // namespace vkskin
