// SPDX-License-Identifier: MIT
// Buffers with their own memory: device-local (filled through a staging buffer unless the memory
// is also host-visible, as on lavapipe and other unified-memory devices) or host-visible and
// persistently mapped (per-frame tables, readback).
#pragma once

#include "vkskin/vk/context.hpp"
#include "vkskin/vk/handles.hpp"

#include <cstddef>

namespace vkskin::vk {

enum class MemoryUse : uint8_t {
  DeviceLocal,  ///< mapped only when the chosen device-local type happens to be host-visible
  HostMapped,   ///< host-visible + coherent, persistently mapped (cached preferred: also read back)
};

class Buffer {
 public:
  Buffer() = default;
  /// size 0 is rounded up to 16 bytes so that descriptors always have something to point at.
  Buffer(Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage, MemoryUse use);

  VkBuffer get() const { return buffer_.get(); }
  VkDeviceSize size() const { return size_; }
  void* mapped() const { return mapped_; }  // null unless host-visible
  bool coherent() const { return coherent_; }
  explicit operator bool() const { return bool(buffer_); }

 private:
  UniqueBuffer buffer_;
  UniqueMemory memory_;
  VkDeviceSize size_ = 0;
  void* mapped_ = nullptr;
  bool coherent_ = false;
};

/// Copies bytes into dst at offset: memcpy when dst is mapped, else through a temporary staging
/// buffer and one submitted copy (waits for completion). Not for per-frame use.
void upload(Context& ctx, const Buffer& dst, VkDeviceSize offset, const void* data, size_t bytes);
/// The reverse: reads bytes back (waits). Not for per-frame use.
void download(Context& ctx, const Buffer& src, VkDeviceSize offset, void* data, size_t bytes);

/// A texel-buffer view over a whole buffer (or a prefix of `bytes`).
UniqueBufferView make_texel_view(Context& ctx, const Buffer& buffer, VkFormat format, VkDeviceSize bytes = VK_WHOLE_SIZE);

}  // namespace vkskin::vk
