// SPDX-License-Identifier: MIT
// The evaluator's descriptor layout and sets (one set per pass, bindings of shaders/common.glsl)
// and its compute pipelines: the compose scheme's kernels, skin_matrices per skinning method, and
// skin per method and mesh layout (created when a mesh first needs one).
#pragma once

#include "vkskin/gpu/batch.hpp"
#include "gpu/device_arrays.hpp"
#include "gpu/frame_plan.hpp"
#include "gpu/records.hpp"
#include "vkskin/vk/handles.hpp"
#include "vkskin/vk/pipeline.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace vkskin::gpu {

// The cull buffers' texel views the skinning kernels read in culled frames (culling.hpp); null
// before the first culled frame, when other uint views stand in (never read then).
struct CullViews {
  VkBufferView list = VK_NULL_HANDLE, segments = VK_NULL_HANDLE, order = VK_NULL_HANDLE;
};

struct Descriptors {
  vk::ComputeLayout layout;
  vk::UniqueDescriptorPool descriptor_pool;
  VkDescriptorSet sets[kMaxPasses] = {};
  uint64_t max_range = 0;  // bytes a storage binding may cover

  void create(VkDevice device, uint64_t max_binding_range);
  // Every binding of every set; the pass-dependent storage ranges start at offset 0.
  void write_all_sets(VkDevice device, const AssetArrays& arrays, const FrameBuffers& frames, const CullViews& cull) const;
  // The storage ranges of each pass's outputs.
  void write_pass_sets(VkDevice device, const FrameBuffers& frames, std::span<const Pass> passes) const;

 private:
  VkDescriptorBufferInfo storage_info(const vk::Buffer& b, uint64_t offset, uint64_t range) const;
};

struct Pipelines {
  VkDevice device = VK_NULL_HANDLE;
  VkPipelineLayout pipeline_layout = VK_NULL_HANDLE;
  uint32_t workgroup_size = 64;
  ComposeScheme compose = ComposeScheme::InstancePerLane;
  bool packed_world_stores = false;
  vk::UniquePipeline p_pose, p_sample, p_compose, p_compose_levels, p_skinmat[2];
  // The pose / sample kernel with layer stacks (LAYERED = true), used for passes that have any.
  vk::UniquePipeline p_pose_layered, p_sample_layered;
  // ik.comp's kernels (IK_KERNEL): the two_bone solve, the step, the aim solve, created on the first
  // batch with IK requests.
  vk::UniquePipeline p_ik, p_ik_step, p_ik_aim;
  // Skinning pipelines per kind (records.hpp's SkinKind) and mesh layout, created when a mesh
  // first needs one.
  vk::UniquePipeline p_skin[kSkinKinds][kSkinVariants];

  // Only the chosen scheme's kernels, and skin_matrices for both methods.
  // packed_world_stores: the pose and IK kernels' variants with 32-byte stores (needs shaderInt64 enabled).
  void create(VkDevice device, VkPipelineLayout layout, uint32_t workgroup_size, ComposeScheme compose,
              bool packed_world_stores);
  // Creates the skinning pipeline of a kind for a mesh layout; null when it existed. A mesh's
  // layout gets the linear blend kinds when it is added, the others when a frame first needs them
  // (each costs a JIT compile on lavapipe).
  VkPipeline create_skin_pipeline(SkinKind kind, uint32_t variant);
  bool has_skin_layout(uint32_t variant) const { return bool(p_skin[kSkinLinear][variant]); }
  // The first dispatch's pipeline for a method (0 linear blend, 1 dual quaternion), and the second's.
  VkPipeline skin_pipeline(uint32_t method, bool culled, uint32_t variant) const {
    return p_skin[method == 1 ? kSkinDual : culled ? kSkinLinearCulled : kSkinLinear][variant].get();
  }
  VkPipeline redo_pipeline(uint32_t method, uint32_t variant) const {
    return p_skin[method == 1 ? kRedoDual : kRedoLinear][variant].get();
  }
  // The scheme's layered pose / sample pipeline, created on the first batch with a layer stack
  // (~9 ms on lavapipe, not paid by programs without layers); returns it when it was created now.
  VkPipeline create_layered_pipeline();
  VkPipeline layered_pipeline() const;
  VkPipeline create_ik_pipeline();  // as create_layered_pipeline
  std::vector<VkPipeline> frame_pipelines() const;  // all but the skinning ones, for warm-up

 private:
  std::span<const uint32_t> pose_code() const;
  vk::UniquePipeline make_pipeline(std::span<const uint32_t> code, uint32_t method, uint32_t variant = 0,
                                   bool layered = false, bool culled = false, bool redo = false);
};

}  // namespace vkskin::gpu
