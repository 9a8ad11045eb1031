// SPDX-License-Identifier: MIT
// A headless Vulkan context: instance, one physical device, a logical device with one compute
// queue; no window system. Either created here (with device selection and optional validation)
// or adopted from handles the caller owns (bring-your-own-device).
#pragma once

#include "vkskin/vk/error.hpp"

#include <vulkan/vulkan_core.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace vkskin::vk {

enum class Validation : uint8_t {
  Default,   ///< on in debug builds (NDEBUG undefined) when the Khronos layer is installed, else off
  Off,
  On,        ///< on when installed, silently off otherwise
  Required,  ///< on; Context creation throws when VK_LAYER_KHRONOS_validation is missing
};

enum class MessageSeverity : uint8_t { Verbose, Info, Warning, Error };

struct ContextOptions {
  /// Device choice: a decimal index into vkEnumeratePhysicalDevices or a case-insensitive substring
  /// of the device name. Empty: the environment variable VKSKIN_DEVICE, and when that is unset too,
  /// the first discrete GPU, else integrated, else virtual, else CPU device (lavapipe).
  std::string device;
  Validation validation = Validation::Default;
  /// Called from the validation layer's thread for each warning or error message (in addition
  /// to the counters below). Must not throw.
  std::function<void(MessageSeverity, std::string_view)> on_message;
  std::string application_name = "vkskin";
  /// How long a submit may run before the device counts as lost (vk::wait_for_fence); tests force
  /// it short. The evaluator's frames use EvaluatorOptions::fence_timeout_ns.
  uint64_t fence_timeout_ns = 60'000'000'000ull;
};

/// Handles owned by the caller; the Context uses them and never destroys them. The device must
/// have been created for Vulkan 1.2 or later with a queue of queue_family that supports compute.
struct AdoptedHandles {
  VkInstance instance = VK_NULL_HANDLE;
  VkPhysicalDevice physical_device = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  VkQueue queue = VK_NULL_HANDLE;
  uint32_t queue_family = 0;
};

struct PhysicalDeviceInfo {
  uint32_t index = 0;
  std::string name;
  VkPhysicalDeviceType type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
  uint32_t api_version = 0;
  bool usable = false;  ///< Vulkan 1.2+ with a compute queue
};

/// Lists the physical devices (throws VulkanError when there is no Vulkan driver at all).
std::vector<PhysicalDeviceInfo> list_physical_devices();

/// Index of the device that `selector` names among `devices` (see ContextOptions::device), or of the
/// default choice when selector is empty. Throws vkskin::Error when nothing matches.
uint32_t select_physical_device(const std::vector<PhysicalDeviceInfo>& devices, std::string_view selector);

class Context {
 public:
  explicit Context(const ContextOptions& options = {});
  explicit Context(const AdoptedHandles& handles);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  VkInstance instance() const { return instance_; }
  VkPhysicalDevice physical_device() const { return physical_device_; }
  VkDevice device() const { return device_; }
  VkQueue queue() const { return queue_; }
  uint32_t queue_family() const { return queue_family_; }
  const VkPhysicalDeviceProperties& properties() const { return properties_; }
  const VkPhysicalDeviceMemoryProperties& memory_properties() const { return memory_properties_; }
  uint32_t timestamp_valid_bits() const { return timestamp_valid_bits_; }
  std::string device_name() const { return properties_.deviceName; }
  bool owns_handles() const { return owns_; }

  bool validation_enabled() const { return messenger_ != VK_NULL_HANDLE; }
  /// Warnings and errors reported by the validation layer since creation (tests assert zero).
  uint32_t validation_message_count() const { return validation_messages_.load(); }
  uint32_t validation_error_count() const { return validation_errors_.load(); }
  std::string last_validation_message() const;

  /// Set by the evaluator when a call returns VK_ERROR_DEVICE_LOST (or a fence wait times out);
  /// every later frame then fails with Status DeviceLost instead of touching the device.
  bool device_lost() const { return device_lost_.load(); }
  void mark_device_lost() { device_lost_.store(true); }

  /// ContextOptions::fence_timeout_ns (60 s for adopted handles).
  uint64_t fence_timeout_ns() const { return fence_timeout_ns_; }
  void set_fence_timeout_ns(uint64_t ns) { fence_timeout_ns_ = ns; }

  /// Memory type index with all of `required` among `type_bits`, preferring also `preferred`;
  /// UINT32_MAX when none.
  uint32_t find_memory_type(uint32_t type_bits, VkMemoryPropertyFlags required,
                            VkMemoryPropertyFlags preferred = 0) const;
  /// Size of the largest device-local heap (an upper bound for one batch's memory).
  VkDeviceSize device_local_heap_size() const;

 private:
  static VKAPI_ATTR VkBool32 VKAPI_CALL debug_callback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                       VkDebugUtilsMessageTypeFlagsEXT types,
                                                       const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                       void* user);
  void query_device();
  void destroy();

  bool owns_ = false;
  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_device_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  uint32_t queue_family_ = 0;
  uint32_t timestamp_valid_bits_ = 0;
  VkPhysicalDeviceProperties properties_{};
  VkPhysicalDeviceMemoryProperties memory_properties_{};

  std::function<void(MessageSeverity, std::string_view)> on_message_;
  std::atomic<uint32_t> validation_messages_{0};
  std::atomic<uint32_t> validation_errors_{0};
  mutable std::mutex message_mutex_;
  std::string last_message_;
  std::atomic<bool> device_lost_{false};
  uint64_t fence_timeout_ns_ = 60'000'000'000ull;
};

}  // namespace vkskin::vk
