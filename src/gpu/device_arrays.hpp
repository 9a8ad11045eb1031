// SPDX-License-Identifier: MIT
// The evaluator's device buffers: the append-only asset arrays (device copies of
// asset_packing.hpp's HostArrays, read as texel buffers) and the per-frame buffers (instance and
// chunk tables, the frame status word, the four per-instance output buffers).
#pragma once

#include "gpu/asset_packing.hpp"
#include "gpu/records.hpp"
#include "vkskin/vk/buffer.hpp"
#include "vkskin/vk/context.hpp"
#include "vkskin/vk/handles.hpp"

#include <array>
#include <cstdint>

namespace vkskin::gpu {

// An append-only asset array on the device: capacity grows geometrically, so that adding K
// assets uploads O(total size), not O(K^2) (SPEC 8).
struct TexelArray {
  vk::Buffer buffer;  // capacity = buffer.size()
  vk::UniqueBufferView view;
  uint64_t uploaded = 0;  // bytes of the host array the buffer holds
};

struct AssetArrays {
  TexelArray parents, rest, tracks, times, values, skin_joints, inverse_binds, vertices, influence_joints,
      influence_weights, levels, masks, reference_poses;
  uint64_t uploaded_bytes = 0;  // asset bytes sent to the device so far

 private:
  template <class Self>
  static auto all_of(Self& s) {
    return std::array{&s.parents, &s.rest, &s.tracks, &s.times, &s.values, &s.skin_joints, &s.inverse_binds,
                      &s.vertices, &s.influence_joints, &s.influence_weights, &s.levels, &s.masks, &s.reference_poses};
  }

 public:
  // Every array, for what applies to all alike.
  auto all() { return all_of(*this); }
  auto all() const { return all_of(*this); }

  // Brings every device array up to its host array (throws Error past maxTexelBufferElements).
  void sync(vk::Context& ctx, const HostArrays& host, uint64_t max_texel_elements);
  // Re-upload from the (truncated) host copies next time (rare: failed add_* only).
  void forget_uploaded();
  uint64_t bytes() const;  // device bytes, capacity included
};

struct FrameBuffers {
  vk::Buffer instance_buffer, chunk_buffer;
  vk::Buffer layer_buffer;  // GpuLayer records (host-mapped, storage), cap_layers of them
  uint32_t cap_layers = 0;
  // IK (SPEC 13): GpuIk records, and per instance (ik_base, ik_count) followed by the subtree
  // lists, both host-mapped storage, grown on demand.
  vk::Buffer ik_buffer, ik_list_buffer;
  vk::UniqueBufferView ik_view;  // the GpuIk records as uvec4 texels (ik.comp's reads)
  uint32_t cap_ik = 0, cap_ik_list = 0;
  vk::Buffer status_buffer;  // GpuFrameStatus, host-mapped: zeroed before a submit, read after the fence
  vk::UniqueBufferView chunk_view;  // the chunk table is read per lane, so through texels
  vk::UniqueBufferView instance_view;  // the instance records as float texels (ik.comp's root reads)
  // skin.comp's redo regions (common.glsl's SkinFlags): headers, then entries; device-local.
  vk::Buffer flag_buffer;
  uint64_t cap_flag_bytes = 0;
  vk::Buffer frame[kFrameBufferCount];
  vk::UniqueBufferView frame_view[3];  // locals, world, skinmat read back as texels
  uint32_t cap_instances = 0;
  uint64_t cap_morph_texels = 0;  // chunk-table texels for morph weights, after 3 x cap_instances of chunks
  uint64_t cap_bytes[kFrameBufferCount] = {};

  void create_status(vk::Context& ctx);  // throws when there is no host-visible coherent memory
  void create_frame_buffer(vk::Context& ctx, uint32_t b, uint64_t bytes);
  void create_table_buffers(vk::Context& ctx, uint32_t instances, uint64_t morph_texels = 0);
  void create_layer_buffer(vk::Context& ctx, uint32_t layers);
  void create_flag_buffer(vk::Context& ctx, uint64_t bytes);
  void create_ik_buffers(vk::Context& ctx, uint32_t records, uint32_t list_words);
  uint64_t bytes() const;  // tables and frame buffers

  GpuInstance* records() const { return static_cast<GpuInstance*>(instance_buffer.mapped()); }
  GpuChunk* chunks() const { return static_cast<GpuChunk*>(chunk_buffer.mapped()); }
  // The morph weights' region of the chunk table and its first texel.
  uint32_t morph_texel_base() const { return 3 * cap_instances; }
  glm::uvec4* morph_weights() const { return static_cast<glm::uvec4*>(chunk_buffer.mapped()) + morph_texel_base(); }
  GpuLayer* layers() const { return static_cast<GpuLayer*>(layer_buffer.mapped()); }
  GpuIk* iks() const { return static_cast<GpuIk*>(ik_buffer.mapped()); }
  uint32_t* ik_lists() const { return static_cast<uint32_t*>(ik_list_buffer.mapped()); }
  void reset_status() const;
  // The kernels' verdict (coherent memory, made visible by the frame's last barrier and the
  // fence): true when every value was finite; else `instance` is the one to blame.
  bool status_finite(uint32_t& instance) const;
  uint32_t status_redone() const;  // vertex rows the second skinning dispatch redid
};

}  // namespace vkskin::gpu
