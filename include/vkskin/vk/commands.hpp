// SPDX-License-Identifier: MIT
// What every submitter here needs: a command pool with one primary command buffer and a fence,
// a timestamp query pool, and timestamps converted to milliseconds.
#pragma once

#include "vkskin/vk/context.hpp"
#include "vkskin/vk/handles.hpp"

#include <cstdint>

namespace vkskin::vk {

struct CommandSlot {
  UniqueCommandPool pool;
  VkCommandBuffer cmd = VK_NULL_HANDLE;  ///< freed with the pool
  UniqueFence fence;                     ///< unsignalled
};

/// Pool flags: VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT for re-recorded buffers,
/// VK_COMMAND_POOL_CREATE_TRANSIENT_BIT for one-shot ones. Throws VulkanError.
CommandSlot make_command_slot(const Context& ctx, VkCommandPoolCreateFlags flags);

/// Waits for a submitted fence. A fence that times out (or a lost device) marks the device lost;
/// after a timeout this then waits without limit until the device is idle or reports itself lost:
/// the submitted work still runs on its command buffer and buffers, which the caller frees as its
/// error unwinds (freeing them earlier was a use-after-free under lavapipe's queue thread).
/// Returns the result of the timed wait. timeout_ns == UINT64_MAX: ctx.fence_timeout_ns().
[[nodiscard]] VkResult wait_for_fence(Context& ctx, VkFence fence, uint64_t timeout_ns = UINT64_MAX);

/// A pool of `count` timestamp queries, or an empty handle when the queue has no timestamps.
UniqueQueryPool make_timestamp_pool(const Context& ctx, uint32_t count);

/// Milliseconds between two raw timestamps of the context's queue (valid bits and period applied).
double timestamp_ms(const Context& ctx, uint64_t from, uint64_t to);

}  // namespace vkskin::vk
