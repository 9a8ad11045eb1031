// SPDX-License-Identifier: MIT
#include "gpu/device_arrays.hpp"

#include "gpu/frame_plan.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/vk/error.hpp"

#include <algorithm>
#include <cstring>
#include <string>

namespace vkskin::gpu {
namespace {

// Brings a device array up to its host array: uploads the new tail in place while the capacity
// lasts, else reallocates with doubled capacity and uploads it all (amortized O(1) per element).
template <class T>
void sync_array(vk::Context& ctx, TexelArray& a, const std::vector<T>& host, VkFormat format, const char* what,
                uint64_t max_texel_elements, uint64_t& uploaded_bytes) {
  const uint64_t texel = (format == VK_FORMAT_R32G32B32A32_SFLOAT || format == VK_FORMAT_R32G32B32A32_UINT) ? 16 : 4;
  const uint64_t bytes = host.size() * sizeof(T);
  if (a.buffer && bytes <= a.buffer.size()) {
    if (bytes > a.uploaded) {
      vk::upload(ctx, a.buffer, a.uploaded, reinterpret_cast<const char*>(host.data()) + a.uploaded, bytes - a.uploaded);
      uploaded_bytes += bytes - a.uploaded;
    }
    a.uploaded = bytes;
    return;
  }
  if ((bytes + 15) / texel > max_texel_elements) {
    throw Error(what, "too large for a texel buffer (maxTexelBufferElements " + std::to_string(max_texel_elements) + ")");
  }
  const uint64_t limit = max_texel_elements * texel / 16 * 16;
  const uint64_t capacity = std::max<uint64_t>(align_up(bytes, 16), std::min<uint64_t>(limit, 2 * (a.buffer ? a.buffer.size() : 0)));
  TexelArray grown;
  grown.buffer = vk::Buffer(ctx, capacity, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, vk::MemoryUse::DeviceLocal);
  vk::upload(ctx, grown.buffer, 0, host.data(), bytes);
  uploaded_bytes += bytes;
  grown.view = vk::make_texel_view(ctx, grown.buffer, format, grown.buffer.size());
  grown.uploaded = bytes;
  a = std::move(grown);
}

}  // namespace

void AssetArrays::sync(vk::Context& ctx, const HostArrays& h, uint64_t max_texel) {
  uint64_t& up = uploaded_bytes;
  sync_array(ctx, parents, h.parents, VK_FORMAT_R32_SINT, "skeleton parents", max_texel, up);
  sync_array(ctx, rest, h.rest, VK_FORMAT_R32G32B32A32_SFLOAT, "skeleton rest pose", max_texel, up);
  sync_array(ctx, levels, h.levels, VK_FORMAT_R32_SINT, "skeleton levels", max_texel, up);
  sync_array(ctx, tracks, h.tracks, VK_FORMAT_R32G32B32A32_UINT, "tracks", max_texel, up);
  sync_array(ctx, times, h.times, VK_FORMAT_R32_SFLOAT, "key times", max_texel, up);
  sync_array(ctx, values, h.values, VK_FORMAT_R32G32B32A32_SFLOAT, "key values", max_texel, up);
  sync_array(ctx, skin_joints, h.skin_joints, VK_FORMAT_R32_UINT, "skin joints", max_texel, up);
  sync_array(ctx, inverse_binds, h.inverse_binds, VK_FORMAT_R32G32B32A32_SFLOAT, "inverse binds", max_texel, up);
  sync_array(ctx, vertices, h.vertices, VK_FORMAT_R32G32B32A32_SFLOAT, "vertices", max_texel, up);
  sync_array(ctx, influence_joints, h.influence_joints, VK_FORMAT_R32G32B32A32_UINT, "influence joints", max_texel, up);
  sync_array(ctx, influence_weights, h.influence_weights, VK_FORMAT_R32G32B32A32_SFLOAT, "influence weights", max_texel, up);
  sync_array(ctx, masks, h.masks, VK_FORMAT_R32_SFLOAT, "joint masks", max_texel, up);
  sync_array(ctx, reference_poses, h.reference_poses, VK_FORMAT_R32G32B32A32_SFLOAT, "reference poses", max_texel, up);
}

void AssetArrays::forget_uploaded() {
  for (TexelArray* a : all()) a->uploaded = 0;
}

uint64_t AssetArrays::bytes() const {
  uint64_t total = 0;
  for (const TexelArray* a : all()) total += a->buffer.size();
  return total;
}

void FrameBuffers::create_status(vk::Context& ctx) {
  status_buffer = vk::Buffer(ctx, sizeof(GpuFrameStatus), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostMapped);
  if (!status_buffer.mapped()) throw VulkanError("Evaluator", VK_ERROR_FEATURE_NOT_PRESENT, "no host-visible coherent memory");
  reset_status();
}

void FrameBuffers::create_frame_buffer(vk::Context& ctx, uint32_t b, uint64_t bytes) {
  frame[b] = vk::Buffer();
  if (b < 3) frame_view[b].reset();
  VkBufferUsageFlags usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  if (b != kVertexOut) usage |= VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT;
  // Callers may bind the outputs as vertex buffers directly.
  if (b == kWorld || b == kVertexOut) usage |= VK_BUFFER_USAGE_VERTEX_BUFFER_BIT;
  frame[b] = vk::Buffer(ctx, bytes, usage, vk::MemoryUse::DeviceLocal);
  if (b < 3) frame_view[b] = vk::make_texel_view(ctx, frame[b], VK_FORMAT_R32G32B32A32_SFLOAT, frame[b].size());
  cap_bytes[b] = frame[b].size();
}

void FrameBuffers::create_table_buffers(vk::Context& ctx, uint32_t instances, uint64_t morph_texels) {
  instance_view.reset();
  instance_buffer = vk::Buffer();
  chunk_buffer = vk::Buffer();
  instance_buffer = vk::Buffer(ctx, uint64_t(instances) * sizeof(GpuInstance),
                               VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, vk::MemoryUse::HostMapped);
  instance_view = vk::make_texel_view(ctx, instance_buffer, VK_FORMAT_R32G32B32A32_UINT, instance_buffer.size());
  chunk_view.reset();
  chunk_buffer = vk::Buffer(ctx, uint64_t(instances) * sizeof(GpuChunk) + 16 * morph_texels, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT,
                            vk::MemoryUse::HostMapped);
  chunk_view = vk::make_texel_view(ctx, chunk_buffer, VK_FORMAT_R32G32B32A32_UINT, chunk_buffer.size());
  std::memset(instance_buffer.mapped(), 0, instance_buffer.size());
  std::memset(chunk_buffer.mapped(), 0, chunk_buffer.size());
  cap_instances = instances;
  cap_morph_texels = morph_texels;
}

void FrameBuffers::create_layer_buffer(vk::Context& ctx, uint32_t layers) {
  // Built aside first: a failed allocation leaves the current buffer (and the descriptor sets) valid.
  vk::Buffer grown(ctx, uint64_t(layers) * sizeof(GpuLayer), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostMapped);
  std::memset(grown.mapped(), 0, grown.size());
  layer_buffer = std::move(grown);
  cap_layers = layers;
}

void FrameBuffers::create_flag_buffer(vk::Context& ctx, uint64_t bytes) {
  flag_buffer = vk::Buffer();
  flag_buffer = vk::Buffer(ctx, std::max<uint64_t>(bytes, 16),
                           VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT |
                               VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                           vk::MemoryUse::DeviceLocal);
  cap_flag_bytes = flag_buffer.size();
}

void FrameBuffers::create_ik_buffers(vk::Context& ctx, uint32_t records, uint32_t list_words) {
  if (records > cap_ik) {
    vk::Buffer grown(ctx, uint64_t(records) * sizeof(GpuIk),
                     VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, vk::MemoryUse::HostMapped);
    std::memset(grown.mapped(), 0, grown.size());
    ik_view.reset();
    ik_buffer = std::move(grown);
    ik_view = vk::make_texel_view(ctx, ik_buffer, VK_FORMAT_R32G32B32A32_UINT, ik_buffer.size());
    cap_ik = records;
  }
  if (list_words > cap_ik_list) {
    // Also ik.comp's work lists: indirect dispatches, headers zeroed by vkCmdFillBuffer.
    vk::Buffer grown(ctx, uint64_t(list_words) * 4,
                     VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                     vk::MemoryUse::HostMapped);
    std::memset(grown.mapped(), 0, grown.size());
    ik_list_buffer = std::move(grown);
    cap_ik_list = list_words;
  }
}

uint64_t FrameBuffers::bytes() const {
  uint64_t total = instance_buffer.size() + chunk_buffer.size() + layer_buffer.size() + flag_buffer.size() +
                   ik_buffer.size() + ik_list_buffer.size();
  for (const vk::Buffer& b : frame) total += b.size();
  return total;
}

void FrameBuffers::reset_status() const {
  auto* st = static_cast<GpuFrameStatus*>(status_buffer.mapped());
  st->flags = 0;
  st->instance = UINT32_MAX;
  st->redone = 0;
}

bool FrameBuffers::status_finite(uint32_t& instance) const {
  const auto* st = static_cast<const volatile GpuFrameStatus*>(status_buffer.mapped());
  if (st->flags == 0) return true;
  instance = st->instance;
  return false;
}

uint32_t FrameBuffers::status_redone() const {
  return static_cast<const volatile GpuFrameStatus*>(status_buffer.mapped())->redone;
}

}  // namespace vkskin::gpu
