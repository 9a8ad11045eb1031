// SPDX-License-Identifier: MIT
// Vulkan failures: vkskin::VulkanError carries the VkResult (see model/error.hpp for the policy).
#pragma once

#include "vkskin/model/error.hpp"

#include <vulkan/vulkan_core.h>

#include <string>

namespace vkskin {

const char* vk_result_name(VkResult result);

class VulkanError : public Error {
 public:
  VulkanError(std::string item, VkResult result, std::string problem = {})
      : Error(std::move(item), (problem.empty() ? std::string() : problem + ": ") + vk_result_name(result)),
        result_(result) {}
  VkResult result() const { return result_; }

 private:
  VkResult result_;
};

/// Throws VulkanError naming the call when result is an error code.
inline void vk_check(VkResult result, const char* call) {
  if (result < 0) throw VulkanError(call, result);
}

}  // namespace vkskin
