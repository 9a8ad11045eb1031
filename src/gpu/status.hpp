// SPDX-License-Identifier: MIT
// Status construction shared by the evaluator's parts (evaluator-internal).
#pragma once

#include "vkskin/gpu/evaluator.hpp"

namespace vkskin::gpu {

inline Status fail(StatusCode code, uint32_t instance = UINT32_MAX, VkResult r = VK_SUCCESS) { return {code, instance, r}; }

// A failed Vulkan call's Status: DeviceLost, OutOfDeviceMemory (device or host) or VulkanFailure.
Status from_vk(VkResult r);

}  // namespace vkskin::gpu
