// SPDX-License-Identifier: MIT
// The CPU reference's skinned vertices uploaded in the evaluator's output layout (vec4 position,
// then vec4 normal when there are normals), so that the renderer draws them as it draws the GPU's.
#pragma once

#include "vkskin/cpu/reference.hpp"
#include "vkskin/gpu/evaluator.hpp"
#include "vkskin/vk/buffer.hpp"

#include <glm/glm.hpp>

#include <vector>

namespace vkskin::test {

// The buffer is appended to `keep`, which must outlive the draws.
inline gpu::OutputRange upload_reference(vk::Context& ctx, const cpu::SkinnedVertices& r, std::vector<vk::Buffer>& keep) {
  const bool normals = !r.normals.empty();
  const uint32_t stride4 = normals ? 2 : 1;
  std::vector<glm::vec4> data(r.positions.size() * stride4);
  for (size_t v = 0; v < r.positions.size(); ++v) {
    data[v * stride4] = glm::vec4(glm::vec3(r.positions[v]), 1.0f);
    if (normals) data[v * stride4 + 1] = glm::vec4(glm::vec3(r.normals[v]), 0.0f);
  }
  const uint64_t bytes = data.size() * sizeof(glm::vec4);
  keep.emplace_back(ctx, bytes,
                    VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                    vk::MemoryUse::DeviceLocal);
  vk::upload(ctx, keep.back(), 0, data.data(), bytes);
  return {keep.back().get(), 0, bytes, stride4 * 16, uint32_t(r.positions.size())};
}

}  // namespace vkskin::test
