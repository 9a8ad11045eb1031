// SPDX-License-Identifier: MIT
#include "vkskin/vk/commands.hpp"

#include "vkskin/vk/error.hpp"

namespace vkskin::vk {

CommandSlot make_command_slot(const Context& ctx, VkCommandPoolCreateFlags flags) {
  CommandSlot slot;
  VkCommandPoolCreateInfo pci{};
  pci.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
  pci.flags = flags;
  pci.queueFamilyIndex = ctx.queue_family();
  VkCommandPool pool = VK_NULL_HANDLE;
  vk_check(vkCreateCommandPool(ctx.device(), &pci, nullptr, &pool), "vkCreateCommandPool");
  slot.pool = UniqueCommandPool(ctx.device(), pool);

  VkCommandBufferAllocateInfo ai{};
  ai.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
  ai.commandPool = pool;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  vk_check(vkAllocateCommandBuffers(ctx.device(), &ai, &slot.cmd), "vkAllocateCommandBuffers");

  VkFenceCreateInfo fci{};
  fci.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
  VkFence fence = VK_NULL_HANDLE;
  vk_check(vkCreateFence(ctx.device(), &fci, nullptr, &fence), "vkCreateFence");
  slot.fence = UniqueFence(ctx.device(), fence);
  return slot;
}

UniqueQueryPool make_timestamp_pool(const Context& ctx, uint32_t count) {
  if (ctx.timestamp_valid_bits() == 0) return {};
  VkQueryPoolCreateInfo qpci{};
  qpci.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
  qpci.queryType = VK_QUERY_TYPE_TIMESTAMP;
  qpci.queryCount = count;
  VkQueryPool pool = VK_NULL_HANDLE;
  vk_check(vkCreateQueryPool(ctx.device(), &qpci, nullptr, &pool), "vkCreateQueryPool");
  return UniqueQueryPool(ctx.device(), pool);
}

double timestamp_ms(const Context& ctx, uint64_t from, uint64_t to) {
  const uint32_t bits = ctx.timestamp_valid_bits();
  const uint64_t mask = bits >= 64 ? ~0ull : ((1ull << bits) - 1);
  return double((to & mask) - (from & mask)) * double(ctx.properties().limits.timestampPeriod) * 1e-6;
}

VkResult wait_for_fence(Context& ctx, VkFence fence, uint64_t timeout_ns) {
  if (timeout_ns == UINT64_MAX) timeout_ns = ctx.fence_timeout_ns();
  const VkResult r = vkWaitForFences(ctx.device(), 1, &fence, VK_TRUE, timeout_ns);
  if (r == VK_TIMEOUT) {
    ctx.mark_device_lost();
    // Returns when the work is done, or with VK_ERROR_DEVICE_LOST, after which freeing is legal.
    vkDeviceWaitIdle(ctx.device());
  } else if (r == VK_ERROR_DEVICE_LOST) {
    ctx.mark_device_lost();
  }
  return r;
}

}  // namespace vkskin::vk
