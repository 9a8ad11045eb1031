// SPDX-License-Identifier: MIT
#include "gpu/pipelines.hpp"

#include "shaders/embedded.hpp"
#include "vkskin/vk/error.hpp"

#include <algorithm>
#include <iterator>

namespace vkskin::gpu {

void Descriptors::create(VkDevice device, uint64_t max_binding_range) {
  max_range = max_binding_range;
  VkDescriptorSetLayoutBinding bindings[kBindingCount];
  for (uint32_t b = 0; b < kBindingCount; ++b) {
    const bool storage = b == kInstances || b == kLocalsOut || b == kWorldOut || b == kSkinmatOut ||
                         b == kVerticesOut || b == kFrameStatus || b == kLayers || b == kSkinFlags ||
                         b == kIkRequests || b == kIkLists;
    bindings[b] = {b, storage ? VK_DESCRIPTOR_TYPE_STORAGE_BUFFER : VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 1,
                   VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
  }
  layout = vk::make_compute_layout(device, bindings, sizeof(Push));
  const VkDescriptorSetLayout set_layout = layout.set_layout.get();

  const VkDescriptorPoolSize sizes[2] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 10 * kMaxPasses},
                                         {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 22 * kMaxPasses}};
  VkDescriptorPoolCreateInfo dpci{};
  dpci.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  dpci.maxSets = kMaxPasses;
  dpci.poolSizeCount = 2;
  dpci.pPoolSizes = sizes;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  vk_check(vkCreateDescriptorPool(device, &dpci, nullptr, &pool), "vkCreateDescriptorPool");
  descriptor_pool = vk::UniqueDescriptorPool(device, pool);
  VkDescriptorSetLayout layouts[kMaxPasses];
  std::fill(std::begin(layouts), std::end(layouts), set_layout);
  VkDescriptorSetAllocateInfo dsai{};
  dsai.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
  dsai.descriptorPool = pool;
  dsai.descriptorSetCount = kMaxPasses;
  dsai.pSetLayouts = layouts;
  vk_check(vkAllocateDescriptorSets(device, &dsai, sets), "vkAllocateDescriptorSets");
}

VkDescriptorBufferInfo Descriptors::storage_info(const vk::Buffer& b, uint64_t offset, uint64_t range) const {
  if (offset >= b.size()) offset = 0;  // nothing in this pass writes there
  range = std::min<uint64_t>(std::max<uint64_t>(range, 16), b.size() - offset);
  return {b.get(), offset, std::min<uint64_t>(range, max_range)};
}

void Descriptors::write_all_sets(VkDevice device, const AssetArrays& a, const FrameBuffers& f, const CullViews& cull) const {
  VkBufferView texel_views[kBindingCount] = {};
  texel_views[kParents] = a.parents.view.get();
  texel_views[kRest] = a.rest.view.get();
  texel_views[kTracks] = a.tracks.view.get();
  texel_views[kTimes] = a.times.view.get();
  texel_views[kValues] = a.values.view.get();
  texel_views[kLocalsIn] = f.frame_view[kLocals].get();
  texel_views[kWorldIn] = f.frame_view[kWorld].get();
  texel_views[kSkinJoints] = a.skin_joints.view.get();
  texel_views[kInverseBinds] = a.inverse_binds.view.get();
  texel_views[kSkinmatIn] = f.frame_view[kSkinmat].get();
  texel_views[kVertices] = a.vertices.view.get();
  texel_views[kInfluenceJoints] = a.influence_joints.view.get();
  texel_views[kInfluenceWeights] = a.influence_weights.view.get();
  texel_views[kLevels] = a.levels.view.get();
  texel_views[kChunks] = f.chunk_view.get();
  texel_views[kMasks] = a.masks.view.get();
  texel_views[kReferencePoses] = a.reference_poses.view.get();
  texel_views[kCullList] = cull.list != VK_NULL_HANDLE ? cull.list : a.skin_joints.view.get();
  texel_views[kCullSegments] = cull.segments != VK_NULL_HANDLE ? cull.segments : f.chunk_view.get();
  texel_views[kIkTexels] = f.ik_view.get();
  texel_views[kInstanceTexels] = f.instance_view.get();
  texel_views[kCullOrder] = cull.order != VK_NULL_HANDLE ? cull.order : a.skin_joints.view.get();
  VkDescriptorBufferInfo infos[kBindingCount] = {};
  infos[kInstances] = {f.instance_buffer.get(), 0, VK_WHOLE_SIZE};
  infos[kFrameStatus] = {f.status_buffer.get(), 0, VK_WHOLE_SIZE};
  infos[kLayers] = {f.layer_buffer.get(), 0, VK_WHOLE_SIZE};
  infos[kSkinFlags] = storage_info(f.flag_buffer, 0, max_range);
  infos[kIkRequests] = {f.ik_buffer.get(), 0, VK_WHOLE_SIZE};
  infos[kIkLists] = {f.ik_list_buffer.get(), 0, VK_WHOLE_SIZE};
  infos[kLocalsOut] = storage_info(f.frame[kLocals], 0, max_range);
  infos[kWorldOut] = storage_info(f.frame[kWorld], 0, max_range);
  infos[kSkinmatOut] = storage_info(f.frame[kSkinmat], 0, max_range);
  infos[kVerticesOut] = storage_info(f.frame[kVertexOut], 0, max_range);
  for (VkDescriptorSet set : sets) {
    VkWriteDescriptorSet writes[kBindingCount];
    for (uint32_t b = 0; b < kBindingCount; ++b) {
      VkWriteDescriptorSet& w = writes[b];
      w = {};
      w.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
      w.dstSet = set;
      w.dstBinding = b;
      w.descriptorCount = 1;
      if (texel_views[b]) {
        w.descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
        w.pTexelBufferView = &texel_views[b];
      } else {
        w.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        w.pBufferInfo = &infos[b];
      }
    }
    vkUpdateDescriptorSets(device, kBindingCount, writes, 0, nullptr);
  }
}

void Descriptors::write_pass_sets(VkDevice device, const FrameBuffers& f, std::span<const Pass> passes) const {
  for (uint32_t p = 0; p < passes.size(); ++p) {
    const Pass& pass = passes[p];
    constexpr uint32_t kCount = kFrameBufferCount + 1;
    VkDescriptorBufferInfo infos[kCount];
    VkWriteDescriptorSet writes[kCount];
    const uint32_t bindings[kCount] = {kLocalsOut, kWorldOut, kSkinmatOut, kVerticesOut, kSkinFlags};
    for (uint32_t b = 0; b < kCount; ++b) {
      infos[b] = b < kFrameBufferCount ? storage_info(f.frame[b], pass.base[b], pass.end[b] - pass.base[b])
                                       : storage_info(f.flag_buffer, pass.flag_offset, pass.flag_bytes);
      writes[b] = {};
      writes[b].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
      writes[b].dstSet = sets[p];
      writes[b].dstBinding = bindings[b];
      writes[b].descriptorCount = 1;
      writes[b].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
      writes[b].pBufferInfo = &infos[b];
    }
    vkUpdateDescriptorSets(device, kCount, writes, 0, nullptr);
  }
}

vk::UniquePipeline Pipelines::make_pipeline(std::span<const uint32_t> code, uint32_t method, uint32_t variant,
                                            bool layered, bool culled, bool redo) {
  // constant_id 0 workgroup size, 1 skinning method (ik.comp: IK_KERNEL), 2-4 skin.comp's mesh layout, 5 LAYERED of
  // pose.comp / sample.comp (layer stacks; false compiles the single-clip kernel alone), 6 CULLED
  // and 7 REDO of skin.comp, 8 its MORPH (variants from kMorphVariant on).
  const uint32_t layout = variant % kMorphVariant;
  const uint32_t constants[9] = {workgroup_size, method, layout / 4, layout & 1u, (layout >> 1) & 1u,
                                 layered ? 1u : 0u, culled ? 1u : 0u, redo ? 1u : 0u, variant >= kMorphVariant ? 1u : 0u};
  return vk::make_compute_pipeline(device, pipeline_layout, code, constants);
}

std::span<const uint32_t> Pipelines::pose_code() const {
  return packed_world_stores ? std::span<const uint32_t>(shaders::pose_packed) : std::span<const uint32_t>(shaders::pose);
}

void Pipelines::create(VkDevice dev, VkPipelineLayout layout, uint32_t wg, ComposeScheme scheme, bool packed) {
  device = dev;
  packed_world_stores = packed;
  pipeline_layout = layout;
  workgroup_size = wg;
  compose = scheme;
  // Only the chosen scheme's kernels: creating a pipeline costs ~9 ms on lavapipe (cold start).
  switch (compose) {
    case ComposeScheme::InstancePerLane:
      p_pose = make_pipeline(pose_code(), 0);
      break;
    case ComposeScheme::InstancePerLaneTwoPass:
      p_sample = make_pipeline(shaders::sample, 0);
      p_compose = make_pipeline(shaders::compose, 0);
      break;
    case ComposeScheme::WorkgroupPerInstance:
      p_sample = make_pipeline(shaders::sample, 0);
      p_compose_levels = make_pipeline(shaders::compose_levels, 0);
      break;
  }
  for (uint32_t m = 0; m < 2; ++m) p_skinmat[m] = make_pipeline(shaders::skin_matrices, m);
}

VkPipeline Pipelines::create_layered_pipeline() {
  vk::UniquePipeline& p = compose == ComposeScheme::InstancePerLane ? p_pose_layered : p_sample_layered;
  if (p) return VK_NULL_HANDLE;
  p = make_pipeline(compose == ComposeScheme::InstancePerLane ? pose_code() : std::span<const uint32_t>(shaders::sample), 0, 0, true);
  return p.get();
}

VkPipeline Pipelines::create_ik_pipeline() {
  if (p_ik) return VK_NULL_HANDLE;
  const std::span<const uint32_t> code =
      packed_world_stores ? std::span<const uint32_t>(shaders::ik_packed) : std::span<const uint32_t>(shaders::ik);
  p_ik = make_pipeline(code, 0);
  p_ik_step = make_pipeline(code, 1);
  p_ik_aim = make_pipeline(code, 2);
  return p_ik.get();
}

VkPipeline Pipelines::layered_pipeline() const {
  return compose == ComposeScheme::InstancePerLane ? p_pose_layered.get() : p_sample_layered.get();
}

VkPipeline Pipelines::create_skin_pipeline(SkinKind kind, uint32_t variant) {
  vk::UniquePipeline& p = p_skin[kind][variant];
  if (p) return VK_NULL_HANDLE;
  const uint32_t method = kind == kSkinDual || kind == kRedoDual ? 1 : 0;
  p = make_pipeline(shaders::skin, method, variant, false, kind == kSkinLinearCulled, kind == kRedoLinear || kind == kRedoDual);
  return p.get();
}

std::vector<VkPipeline> Pipelines::frame_pipelines() const {
  std::vector<VkPipeline> all = {p_skinmat[0].get(), p_skinmat[1].get()};
  switch (compose) {
    case ComposeScheme::InstancePerLane: all.push_back(p_pose.get()); break;
    case ComposeScheme::InstancePerLaneTwoPass: all.insert(all.end(), {p_sample.get(), p_compose.get()}); break;
    case ComposeScheme::WorkgroupPerInstance: all.insert(all.end(), {p_sample.get(), p_compose_levels.get()}); break;
  }
  return all;
}

}  // namespace vkskin::gpu
