// SPDX-License-Identifier: MIT
// For the same-process shader A/B tools (shader_ab.cpp, pose_ab.cpp; docs/measuring.md): swaps one
// built-in kernel's SPIR-V for a file's in the shader modules created while a replacement is set.
// Include from exactly one file of an executable: it defines vkCreateShaderModule, which binds
// before the loader's, and that file defines swapped_kernel().
#pragma once

#include <dlfcn.h>
#include <vulkan/vulkan.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace vkskin::bench {

/// The built-in kernel whose modules are swapped (defined by the tool).
std::span<const uint32_t> swapped_kernel();

inline std::vector<uint32_t>& replacement() {
  static std::vector<uint32_t> code;
  return code;
}
/// The SPIR-V for the modules created from now on (empty: the built-in kernel).
inline void set_replacement(std::vector<uint32_t> code) { replacement() = std::move(code); }

inline std::vector<uint32_t> read_spirv(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot open");
  const std::vector<char> bytes((std::istreambuf_iterator<char>(f)), {});
  if (bytes.empty() || bytes.size() % 4 != 0) throw std::runtime_error(path + ": not a SPIR-V file");
  std::vector<uint32_t> words(bytes.size() / 4);
  std::memcpy(words.data(), bytes.data(), bytes.size());
  if (words[0] != 0x07230203u) throw std::runtime_error(path + ": no SPIR-V magic number");
  return words;
}

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Spread {
  double median, low, high;  // median and quartiles
};
inline Spread spread(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return {v[v.size() / 2], v[v.size() / 4], v[(3 * v.size()) / 4]};
}

}  // namespace vkskin::bench

extern "C" VKAPI_ATTR VkResult VKAPI_CALL vkCreateShaderModule(VkDevice device, const VkShaderModuleCreateInfo* info,
                                                               const VkAllocationCallbacks* allocator,
                                                               VkShaderModule* module) {
  static const auto next = reinterpret_cast<PFN_vkCreateShaderModule>(dlsym(RTLD_NEXT, "vkCreateShaderModule"));
  if (next == nullptr) return VK_ERROR_INITIALIZATION_FAILED;
  const std::vector<uint32_t>& code = vkskin::bench::replacement();
  const std::span<const uint32_t> builtin = vkskin::bench::swapped_kernel();
  if (code.empty() || info->codeSize != builtin.size_bytes() || std::memcmp(info->pCode, builtin.data(), info->codeSize) != 0) {
    return next(device, info, allocator, module);
  }
  VkShaderModuleCreateInfo replaced = *info;
  replaced.codeSize = code.size() * sizeof(uint32_t);
  replaced.pCode = code.data();
  return next(device, &replaced, allocator, module);
}
