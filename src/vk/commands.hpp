// What every submitter here needs: a command pool with one primary command buffer and a fence,
// a timestamp query pool, and timestamps converted to milliseconds.
#pragma once

#include "vk/context.hpp"
#include "vk/handles.hpp"

#include <cstdint>

namespace vkskin::vk {

struct CommandSlot {
  UniqueCommandPool pool;
  VkCommandBuffer cmd = VK_NULL_HANDLE;  // freed with the pool
  UniqueFence fence;                     // unsignalled
};

// Pool flags: VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT for re-recorded buffers,
// VK_COMMAND_POOL_CREATE_TRANSIENT_BIT for one-shot ones. Throws VulkanError.
CommandSlot make_command_slot(const Context& ctx, VkCommandPoolCreateFlags flags);

// A pool of `count` timestamp queries, or an empty handle when the queue has no timestamps.
UniqueQueryPool make_timestamp_pool(const Context& ctx, uint32_t count);

// Milliseconds between two raw timestamps of the context's queue (valid bits and period applied).
double timestamp_ms(const Context& ctx, uint64_t from, uint64_t to);

}  // namespace vkskin::vk
