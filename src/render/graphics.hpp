// SPDX-License-Identifier: MIT
// Graphics pipelines of the snapshot renderer (internal to src/render): the skinned-mesh pipeline
// per vertex stride, and the ground grid.
#pragma once

#include "vkskin/vk/handles.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <span>

namespace vkskin::render {

// Mirrors render.vert / render.frag's push constants: the skinned-mesh draw.
struct DrawPush {
  glm::mat4 view_proj;
  glm::vec4 color;
  glm::vec4 eye;
  glm::vec4 light_dir;
};
static_assert(sizeof(DrawPush) == 112);

struct GraphicsShaders {
  std::span<const uint32_t> vertex;
  std::span<const uint32_t> fragment;
};

struct GraphicsPipelineDesc {
  VkRenderPass pass = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkSampleCountFlagBits samples = VK_SAMPLE_COUNT_1_BIT;
  GraphicsShaders shaders;
  // Vertex input: 0 = none (grid); else one binding of `stride` bytes with vec4 attributes at
  // location 0 (offset 0) and location 1 (offset `normal_offset`).
  uint32_t stride = 0;
  uint32_t normal_offset = 0;
  VkPrimitiveTopology topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
  std::span<const uint32_t> specialization;  // uint32 constants, constant_id = index, both stages
};

// Depth test LESS with writes, no culling (two-sided lighting), dynamic viewport and scissor.
vk::UniquePipeline make_graphics_pipeline(VkDevice device, const GraphicsPipelineDesc& desc);

// A pipeline layout with one push-constant range for the vertex and fragment stages, no sets.
vk::UniquePipelineLayout make_push_layout(VkDevice device, uint32_t push_bytes);

}  // namespace vkskin::render
