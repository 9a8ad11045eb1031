// SPDX-License-Identifier: MIT
#include "vkskin/gpu/agents.hpp"

#include "vkskin/model/error.hpp"
#include "shaders/embedded.hpp"
#include "vkskin/vk/buffer.hpp"
#include "vkskin/vk/commands.hpp"
#include "vkskin/vk/error.hpp"
#include "vkskin/vk/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

namespace vkskin::gpu {
namespace {

constexpr uint32_t kWorkgroupSize = 64;
constexpr uint32_t kBindingCount = 13;
constexpr uint32_t kStateTexels = 4;       // vec4 per agent in the state buffer
constexpr uint32_t kMaxClips = 256;        // locomotion clips per character (scene files allow 256)
constexpr uint32_t kMaxAgentInstances = 256;
constexpr uint32_t kMaxPieces = 1u << 24;  // pieces and segments are exact as float
// Loop iterations of agents.comp outside the per-clip loops (search, Newton with its rule, layers).
constexpr uint32_t kSearchSteps = 32, kNewtonCost = 4 * (1 + 4), kFrameOverhead = 16;

// Mirrors Push of shaders/agents.comp.
struct AgentPush {
  uint32_t agent_count, frame;
};

constexpr uint32_t kMotionTexels = 3;  // vec4 per agent in the motion buffer

// Bindings 0-2 (instances, layers, state) and 12 (motion) are storage buffers, the rest texel buffers.
bool is_storage(uint32_t binding) { return binding <= 2 || binding == 12; }

bool finite_non_negative(float x) { return std::isfinite(x) && x >= 0.0f; }

std::string agent_item(size_t a) { return "agent " + std::to_string(a); }

void check_scene(const AgentScene& s, const ResidentTables& tables) {
  if (s.agents.empty()) throw Error("agent stage", "no agents");
  if (!(std::isfinite(s.fps) && s.fps > 0.0f)) throw Error("agent stage: fps", "must be finite and > 0");
  for (size_t p = 0; p < s.paths.size(); ++p) {
    const AgentPath& path = s.paths[p];
    const std::string item = "agent stage: path " + std::to_string(p);
    const size_t segments = path.segments.size(), pieces = path.piece_end_length.size();
    if (segments == 0 || pieces == 0) throw Error(item, "has no segments");
    if (segments >= kMaxPieces || pieces >= kMaxPieces) throw Error(item, "more than 2^24 segments or pieces");
    if (path.segment_size.size() != segments || path.segment_still.size() != segments ||
        path.piece_segment.size() != pieces || path.piece_u0.size() != pieces || path.piece_u1.size() != pieces) {
      throw Error(item, "table sizes do not match");
    }
    for (size_t k = 0; k < pieces; ++k) {
      if (path.piece_segment[k] >= segments || !std::isfinite(path.piece_end_length[k]) ||
          (k > 0 && path.piece_end_length[k] < path.piece_end_length[k - 1])) {
        throw Error(item + ": piece " + std::to_string(k), "segment out of range or lengths not increasing");
      }
    }
  }
  for (size_t c = 0; c < s.characters.size(); ++c) {
    const AgentCharacter& ch = s.characters[c];
    const std::string item = "agent stage: character " + std::to_string(c);
    if (ch.clip_speed.empty() || ch.clip_speed.size() > kMaxClips || ch.clip_duration.size() != ch.clip_speed.size()) {
      throw Error(item, "needs 1 to 256 locomotion clips with a duration each");
    }
    for (size_t k = 0; k < ch.clip_speed.size(); ++k) {
      if (!(std::isfinite(ch.clip_speed[k]) && ch.clip_speed[k] > 0.0f && std::isfinite(ch.clip_duration[k]) &&
            ch.clip_duration[k] > 0.0f) ||
          (k > 0 && !(ch.clip_speed[k] > ch.clip_speed[k - 1]))) {
        throw Error(item, "clip speeds must be finite, > 0 and increasing, durations > 0");
      }
    }
    if (ch.has_idle && !finite_non_negative(ch.idle_duration)) throw Error(item, "idle duration not finite");
    if (!(std::isfinite(ch.scale) && std::isfinite(ch.forward_xz.x) && std::isfinite(ch.forward_xz.y))) {
      throw Error(item, "scale or forward not finite");
    }
  }
  for (size_t a = 0; a < s.agents.size(); ++a) {
    const AgentInput& in = s.agents[a];
    const std::string item = "agent stage: " + agent_item(a);
    if (in.character >= s.characters.size() || in.path >= s.paths.size()) throw Error(item, "unknown character or path");
    const AgentCharacter& ch = s.characters[in.character];
    const AgentMotion& m = in.motion;
    for (float x : {m.length, m.start, m.cruise, m.ease_in, m.ease_out, m.cruise_time, in.phase}) {
      if (!finite_non_negative(x)) throw Error(item, "motion values must be finite and >= 0");
    }
    if (!(m.length > 0.0f && m.cruise > 0.0f) || in.phase >= 1.0f) throw Error(item, "length, cruise or phase out of range");
    if (in.instance_count == 0 || in.instance_count > kMaxAgentInstances ||
        uint64_t(in.instance_first) + in.instance_count > tables.instance_count) {
      throw Error(item, "instances outside the resident batch");
    }
    const uint64_t layers = ch.clip_speed.size() + (ch.has_idle ? 1 : 0) + in.own_layers.size();
    if (layers > kMaxInstanceLayers) {
      throw Error(item, std::to_string(layers) + " layers (locomotion clips + idle + own layers), the GPU stack holds " +
                            std::to_string(kMaxInstanceLayers), ErrorCode::Limit);
    }
    if (in.layer_records.size() != layers * in.instance_count) {
      throw Error(item, "needs one layer record per instance and stack layer");
    }
    for (uint32_t r : in.layer_records) {
      if (r >= tables.layer_count) throw Error(item, "layers outside the resident batch");
    }
    for (const AgentLayerTime& l : in.own_layers) {
      if (!std::isfinite(l.speed) || !finite_non_negative(l.duration)) throw Error(item, "own layer not finite");
    }
  }
  if (agent_frame_cost(s) > kLoopBudget) throw Error("agent stage", "a frame exceeds the loop budget");
}

}  // namespace

uint32_t agent_frame_cost(const AgentScene& scene) {
  uint32_t cost = 0;
  for (const AgentInput& a : scene.agents) {
    const uint32_t clips = a.character < scene.characters.size() ? uint32_t(scene.characters[a.character].clip_speed.size()) : 0;
    cost = std::max<uint32_t>(cost, kFrameOverhead + std::min(a.instance_count, kMaxAgentInstances) + kSearchSteps +
                                        kNewtonCost + 3 * std::min(clips, kMaxClips) + uint32_t(a.own_layers.size()) +
                                        std::min(a.instance_count, kMaxAgentInstances) * uint32_t(kMaxInstanceLayers));
  }
  return cost;
}

uint64_t agent_stage_bytes(const AgentScene& scene) {
  uint64_t bytes = scene.agents.size() * (16ull * (kStateTexels + kMotionTexels) + 64);
  for (const AgentPath& p : scene.paths) bytes += 16 * (5 * p.segments.size() + p.piece_end_length.size() + 1);
  bytes += 32 * scene.characters.size();
  for (const AgentCharacter& c : scene.characters) bytes += 16 * c.clip_speed.size();
  for (const AgentInput& a : scene.agents) bytes += 16 * a.own_layers.size() + 4 * a.layer_records.size();
  return bytes;
}

struct AgentStage::Impl {
  vk::Context& ctx;
  AgentScene scene;
  ResidentTables tables;
  vk::Buffer state, motion, agent_f, agent_u, path_u, path_f, character_f, character_u, clip_f, own_f, record_u;
  vk::UniqueBufferView views[9];
  vk::ComputeLayout layout;
  vk::UniqueDescriptorPool pool;
  VkDescriptorSet set = VK_NULL_HANDLE;
  vk::UniquePipeline pipeline;

  Impl(vk::Context& c, const AgentScene& s, const ResidentTables& t) : ctx(c), scene(s), tables(t) {}

  template <class T>
  vk::Buffer texels(const std::vector<T>& data) {
    vk::Buffer b(ctx, std::max<size_t>(16, data.size() * sizeof(T)), VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT,
                 vk::MemoryUse::DeviceLocal);
    if (!data.empty()) vk::upload(ctx, b, 0, data.data(), data.size() * sizeof(T));
    return b;
  }

  void upload_tables() {
    std::vector<glm::vec4> af, pf, cf, clips, own;
    std::vector<glm::uvec4> au, pu, cu;
    std::vector<uint32_t> records;
    for (const AgentPath& p : scene.paths) {
      const uint32_t seg_base = uint32_t(pf.size());
      for (size_t k = 0; k < p.segments.size(); ++k) {
        for (int i = 0; i < 4; ++i) pf.emplace_back(p.segments[k][size_t(i)], i == 0 ? p.segment_size[k] : 0.0f);
        pf.push_back(p.segment_still[k]);
      }
      const uint32_t piece_base = uint32_t(pf.size());
      for (size_t k = 0; k < p.piece_end_length.size(); ++k) {
        pf.emplace_back(p.piece_u0[k], p.piece_u1[k], p.piece_end_length[k], float(p.piece_segment[k]));
      }
      pu.emplace_back(seg_base, uint32_t(p.segments.size()), piece_base, uint32_t(p.piece_end_length.size()));
    }
    for (const AgentCharacter& c : scene.characters) {
      cf.emplace_back(c.forward_xz.x, c.forward_xz.y, c.scale, c.idle_duration);
      cu.emplace_back(uint32_t(clips.size()), uint32_t(c.clip_speed.size()), c.has_idle ? 1u : 0u, 0u);
      for (size_t k = 0; k < c.clip_speed.size(); ++k) clips.emplace_back(c.clip_speed[k], c.clip_duration[k], 0.0f, 0.0f);
    }
    for (const AgentInput& a : scene.agents) {
      const AgentMotion& m = a.motion;
      af.emplace_back(m.start, m.cruise, m.ease_in, m.ease_out);
      af.emplace_back(m.cruise_time, m.length, 0.0f, 0.0f);
      au.emplace_back(a.character, a.path, uint32_t(m.ramp) | (uint32_t(m.end) << 8), a.instance_first);
      au.emplace_back(a.instance_count, uint32_t(records.size()), uint32_t(own.size()), uint32_t(a.own_layers.size()));
      records.insert(records.end(), a.layer_records.begin(), a.layer_records.end());
      for (const AgentLayerTime& l : a.own_layers) {
        own.emplace_back(l.speed, l.duration, l.wrap == WrapMode::Loop ? 1.0f : 0.0f, 0.0f);
      }
    }
    agent_f = texels(af);
    agent_u = texels(au);
    path_u = texels(pu);
    path_f = texels(pf);
    character_f = texels(cf);
    character_u = texels(cu);
    clip_f = texels(clips);
    own_f = texels(own);
    record_u = texels(records);
    const vk::Buffer* bufs[9] = {&agent_f, &agent_u, &path_u, &path_f, &character_f, &character_u, &clip_f, &own_f, &record_u};
    const bool is_uint[8] = {false, true, true, false, false, true, false, false};
    for (int k = 0; k < 8; ++k) {
      views[k] = vk::make_texel_view(ctx, *bufs[k], is_uint[k] ? VK_FORMAT_R32G32B32A32_UINT : VK_FORMAT_R32G32B32A32_SFLOAT,
                                     bufs[k]->size() / 16 * 16);
    }
    views[8] = vk::make_texel_view(ctx, record_u, VK_FORMAT_R32_UINT, record_u.size() / 4 * 4);
    state = vk::Buffer(ctx, scene.agents.size() * 16ull * kStateTexels, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                       vk::MemoryUse::HostMapped);
    motion = vk::Buffer(ctx, scene.agents.size() * 16ull * kMotionTexels, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                        vk::MemoryUse::HostMapped);
  }

  void reset_state() {
    std::memset(state.mapped(), 0, state.size());
    auto* m = static_cast<glm::vec4*>(motion.mapped());
    std::memset(m, 0, motion.size());
    for (size_t a = 0; a < scene.agents.size(); ++a) {
      m[a * kMotionTexels] = glm::vec4(0, 0, 0, 1);
      m[a * kMotionTexels + 1] = glm::vec4(scene.agents[a].phase, 0, 0, 0);
    }
  }

  void create_pipeline() {
    VkDescriptorSetLayoutBinding bindings[kBindingCount];
    for (uint32_t b = 0; b < kBindingCount; ++b) {
      bindings[b] = {b, is_storage(b) ? VK_DESCRIPTOR_TYPE_STORAGE_BUFFER : VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 1,
                     VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    }
    layout = vk::make_compute_layout(ctx.device(), bindings, sizeof(AgentPush));
    const VkDescriptorPoolSize sizes[2] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 4}, {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 9}};
    VkDescriptorPoolCreateInfo dpci{};
    dpci.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
    dpci.maxSets = 1;
    dpci.poolSizeCount = 2;
    dpci.pPoolSizes = sizes;
    VkDescriptorPool p = VK_NULL_HANDLE;
    vk_check(vkCreateDescriptorPool(ctx.device(), &dpci, nullptr, &p), "vkCreateDescriptorPool");
    pool = vk::UniqueDescriptorPool(ctx.device(), p);
    const VkDescriptorSetLayout set_layout = layout.set_layout.get();
    VkDescriptorSetAllocateInfo dsai{};
    dsai.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
    dsai.descriptorPool = p;
    dsai.descriptorSetCount = 1;
    dsai.pSetLayouts = &set_layout;
    vk_check(vkAllocateDescriptorSets(ctx.device(), &dsai, &set), "vkAllocateDescriptorSets");

    const VkDescriptorBufferInfo storage[4] = {{tables.instances, 0, tables.instance_bytes},
                                               {tables.layers, 0, std::max<VkDeviceSize>(tables.layer_bytes, 32)},
                                               {state.get(), 0, VK_WHOLE_SIZE},
                                               {motion.get(), 0, VK_WHOLE_SIZE}};
    VkBufferView texel_views[9];
    for (int k = 0; k < 9; ++k) texel_views[k] = views[k].get();
    VkWriteDescriptorSet writes[kBindingCount];
    for (uint32_t b = 0; b < kBindingCount; ++b) {
      writes[b] = {};
      writes[b].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
      writes[b].dstSet = set;
      writes[b].dstBinding = b;
      writes[b].descriptorCount = 1;
      writes[b].descriptorType = bindings[b].descriptorType;
      if (is_storage(b)) {
        writes[b].pBufferInfo = &storage[b <= 2 ? b : 3];
      } else {
        writes[b].pTexelBufferView = &texel_views[b - 3];
      }
    }
    vkUpdateDescriptorSets(ctx.device(), kBindingCount, writes, 0, nullptr);
    const uint32_t constants[1] = {kWorkgroupSize};
    pipeline = vk::make_compute_pipeline(ctx.device(), layout.pipeline_layout.get(), shaders::agents, constants);
  }

  void dispatch(VkCommandBuffer cmd, const AgentPush& push) const {
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.get());
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout.pipeline_layout.get(), 0, 1, &set, 0, nullptr);
    vkCmdPushConstants(cmd, layout.pipeline_layout.get(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
    vkCmdDispatch(cmd, (push.agent_count + kWorkgroupSize - 1) / kWorkgroupSize, 1, 1);
  }

  AgentPush frame_push(uint64_t frame) const { return {uint32_t(scene.agents.size()), uint32_t(frame)}; }
};

AgentStage::AgentStage(vk::Context& ctx, const AgentScene& scene, const ResidentTables& tables) {
  check_scene(scene, tables);
  impl_ = std::make_unique<Impl>(ctx, scene, tables);
  impl_->upload_tables();
  impl_->reset_state();
  impl_->create_pipeline();
}

AgentStage::~AgentStage() = default;

void AgentStage::set_frame(uint64_t frame, std::span<const AgentFrameMotion> motion) {
  if (frame >= uint64_t(UINT32_MAX)) throw Error("agent stage: frame " + std::to_string(frame), "beyond 2^32 - 1");
  if (motion.size() != impl_->scene.agents.size()) {
    throw Error("agent stage: frame " + std::to_string(frame), "needs the motion of every agent");
  }
  auto* m = static_cast<glm::vec4*>(impl_->motion.mapped());
  for (size_t a = 0; a < motion.size(); ++a) {
    const AgentFrameMotion& in = motion[a];
    m[a * kMotionTexels] = glm::vec4(in.distance, in.speed, in.travelled, in.direction);
    const std::array<float, 7>& t = in.later_times;
    m[a * kMotionTexels + 1] = glm::vec4(in.phase, t[0], t[1], t[2]);
    m[a * kMotionTexels + 2] = glm::vec4(t[3], t[4], t[5], t[6]);
  }
  frame_ = frame;
}

void AgentStage::record(VkCommandBuffer cmd) const { impl_->dispatch(cmd, impl_->frame_push(frame_)); }

std::vector<AgentState> AgentStage::read_state() const {
  const auto* s = static_cast<const glm::vec4*>(impl_->state.mapped());
  std::vector<AgentState> out(impl_->scene.agents.size());
  for (size_t a = 0; a < out.size(); ++a) {
    const glm::vec4* v = s + a * kStateTexels;
    AgentState& o = out[a];
    o.phase = v[0].y;
    o.distance = v[0].z;
    o.speed = v[0].w;
    o.position = glm::vec3(v[1]);
    o.travelled = v[1].w;
    o.heading = glm::vec2(v[2].x, v[2].y);
    o.segment = uint32_t(v[2].z);
    o.u = v[2].w;
    o.weight_first = v[3].x;
    o.weight_second = v[3].y;
    o.first = uint32_t(v[3].z);
    o.second = uint32_t(v[3].w);
  }
  return out;
}

}  // namespace vkskin::gpu
