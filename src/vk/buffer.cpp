// SPDX-License-Identifier: MIT
#include "vkskin/vk/buffer.hpp"

#include "vkskin/vk/commands.hpp"

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <cstring>

namespace vkskin::vk {
namespace {

// Records one command buffer, submits it and waits; used only by the slow load-time helpers.
template <class Record>
void submit_once(Context& ctx, Record record) {
  if (ctx.device_lost()) throw VulkanError("Vulkan device", VK_ERROR_DEVICE_LOST);
  const CommandSlot slot = make_command_slot(ctx, VK_COMMAND_POOL_CREATE_TRANSIENT_BIT);
  VkCommandBuffer cmd = slot.cmd;
  VkCommandBufferBeginInfo bi{};
  bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  vk_check(vkBeginCommandBuffer(cmd, &bi), "vkBeginCommandBuffer");
  record(cmd);
  vk_check(vkEndCommandBuffer(cmd), "vkEndCommandBuffer");
  VkFence fence_handle = slot.fence.get();
  VkSubmitInfo si{};
  si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd;
  VkResult r = vkQueueSubmit(ctx.queue(), 1, &si, fence_handle);
  if (r == VK_ERROR_DEVICE_LOST) ctx.mark_device_lost();
  if (r == VK_SUCCESS) r = wait_for_fence(ctx, fence_handle);
  if (r != VK_SUCCESS) throw VulkanError("buffer transfer", r);
}

// Host-visible memory of unified-memory devices (lavapipe: plain process memory) is faulted in on
// first touch; with 4 KiB pages W1's 172 MB of fresh frame buffers made the first frame 240 ms
// slower. Transparent huge pages cut the fault count 512-fold. Advisory only: ignored elsewhere.
void advise_huge_pages(void* mapped, VkDeviceSize bytes) {
#if defined(__linux__)
  constexpr uintptr_t kHugePage = 2u << 20;
  if (bytes < 4 * kHugePage) return;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(mapped) + kHugePage - 1) & ~(kHugePage - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(mapped) + bytes) & ~(kHugePage - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)mapped;
  (void)bytes;
#endif
}

}  // namespace

Buffer::Buffer(Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage, MemoryUse use) {
  size_ = size == 0 ? 16 : (size + 15) / 16 * 16;
  VkBufferCreateInfo bci{};
  bci.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
  bci.size = size_;
  bci.usage = usage | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  bci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VkBuffer buffer = VK_NULL_HANDLE;
  vk_check(vkCreateBuffer(ctx.device(), &bci, nullptr, &buffer), "vkCreateBuffer");
  buffer_ = UniqueBuffer(ctx.device(), buffer);

  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(ctx.device(), buffer, &req);
  uint32_t type = UINT32_MAX;
  if (use == MemoryUse::DeviceLocal) {
    // The first device-local type: on discrete GPUs that is VRAM without host access (filled by
    // staging copies); on unified-memory devices it is host-visible too and we map it directly.
    type = ctx.find_memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    if (type == UINT32_MAX) type = ctx.find_memory_type(req.memoryTypeBits, 0);
  } else {
    type = ctx.find_memory_type(req.memoryTypeBits,
                                VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT,
                                VK_MEMORY_PROPERTY_HOST_CACHED_BIT);
  }
  if (type == UINT32_MAX) throw VulkanError("vkAllocateMemory", VK_ERROR_OUT_OF_DEVICE_MEMORY, "no suitable memory type");
  VkMemoryAllocateInfo mai{};
  mai.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
  mai.allocationSize = req.size;
  mai.memoryTypeIndex = type;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  vk_check(vkAllocateMemory(ctx.device(), &mai, nullptr, &memory), "vkAllocateMemory");
  memory_ = UniqueMemory(ctx.device(), memory);
  vk_check(vkBindBufferMemory(ctx.device(), buffer, memory, 0), "vkBindBufferMemory");

  const VkMemoryPropertyFlags flags = ctx.memory_properties().memoryTypes[type].propertyFlags;
  coherent_ = flags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  // Non-coherent host-visible memory would need flushes on every write; treat it as unmapped.
  if ((flags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) && coherent_) {
    vk_check(vkMapMemory(ctx.device(), memory, 0, VK_WHOLE_SIZE, 0, &mapped_), "vkMapMemory");
    advise_huge_pages(mapped_, req.size);
  }
}

void upload(Context& ctx, const Buffer& dst, VkDeviceSize offset, const void* data, size_t bytes) {
  if (bytes == 0) return;
  if (offset + bytes > dst.size()) throw Error("upload", "range exceeds buffer");
  if (dst.mapped()) {
    std::memcpy(static_cast<char*>(dst.mapped()) + offset, data, bytes);
    return;
  }
  Buffer staging(ctx, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryUse::HostMapped);
  std::memcpy(staging.mapped(), data, bytes);
  submit_once(ctx, [&](VkCommandBuffer cmd) {
    VkBufferCopy copy{0, offset, bytes};
    vkCmdCopyBuffer(cmd, staging.get(), dst.get(), 1, &copy);
    VkMemoryBarrier mb{};
    mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
    mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb, 0,
                         nullptr, 0, nullptr);
  });
}

void download(Context& ctx, const Buffer& src, VkDeviceSize offset, void* data, size_t bytes) {
  if (bytes == 0) return;
  if (offset + bytes > src.size()) throw Error("download", "range exceeds buffer");
  if (src.mapped()) {
    std::memcpy(data, static_cast<const char*>(src.mapped()) + offset, bytes);
    return;
  }
  Buffer staging(ctx, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::HostMapped);
  submit_once(ctx, [&](VkCommandBuffer cmd) {
    VkBufferCopy copy{offset, 0, bytes};
    vkCmdCopyBuffer(cmd, src.get(), staging.get(), 1, &copy);
    VkMemoryBarrier mb{};
    mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
    mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0,
                         nullptr);
  });
  std::memcpy(data, staging.mapped(), bytes);
}

UniqueBufferView make_texel_view(Context& ctx, const Buffer& buffer, VkFormat format, VkDeviceSize bytes) {
  VkBufferViewCreateInfo ci{};
  ci.sType = VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO;
  ci.buffer = buffer.get();
  ci.format = format;
  ci.offset = 0;
  ci.range = bytes;
  VkBufferView view = VK_NULL_HANDLE;
  vk_check(vkCreateBufferView(ctx.device(), &ci, nullptr, &view), "vkCreateBufferView");
  return UniqueBufferView(ctx.device(), view);
}

}  // namespace vkskin::vk
