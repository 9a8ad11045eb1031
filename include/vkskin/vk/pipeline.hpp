// SPDX-License-Identifier: MIT
// Compute pipeline creation shared by the evaluator and the baseline kernel: one descriptor set
// layout plus push constants, and pipelines from embedded SPIR-V with uint32 specialization
// constants (constant_id = index).
#pragma once

#include "vkskin/vk/handles.hpp"

#include <cstdint>
#include <span>

namespace vkskin::vk {

struct ComputeLayout {
  UniqueDescriptorSetLayout set_layout;
  UniquePipelineLayout pipeline_layout;
};

/// One set of `bindings` (compute stage) and a push-constant range of `push_bytes` at offset 0.
ComputeLayout make_compute_layout(VkDevice device, std::span<const VkDescriptorSetLayoutBinding> bindings,
                                  uint32_t push_bytes);

/// Throws VulkanError. Lavapipe compiles here (~10 ms for a large kernel; the first one in a
/// process also initializes LLVM).
UniquePipeline make_compute_pipeline(VkDevice device, VkPipelineLayout layout, std::span<const uint32_t> spirv,
                                     std::span<const uint32_t> specialization = {});

}  // namespace vkskin::vk
