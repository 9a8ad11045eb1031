// SPDX-License-Identifier: MIT
// The error policy of vkskin (see README "Errors"):
// - Loading, importing and validation (once per asset) throw vkskin::Error, whose message names
//   the item and the problem; the CLI adds the file name: "error: <file>: <item>: <problem>".
// - Vulkan failures throw vkskin::VulkanError (src/vk) carrying the VkResult.
// - Per-frame paths neither throw nor allocate: they return a Status.
#pragma once

#include <stdexcept>
#include <string>

namespace vkskin {

class Error : public std::runtime_error {
 public:
  Error(std::string item, std::string problem)
      : std::runtime_error(item.empty() ? problem : item + ": " + problem),
        item_(std::move(item)),
        problem_(std::move(problem)) {}
  const std::string& item() const { return item_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string item_;
  std::string problem_;
};

}  // namespace vkskin
