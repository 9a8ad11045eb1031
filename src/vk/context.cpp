// SPDX-License-Identifier: MIT
#include "vkskin/vk/context.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>

namespace vkskin {

const char* vk_result_name(VkResult result) {
  switch (result) {
#define VKSKIN_CASE(x) \
  case x: return #x;
    VKSKIN_CASE(VK_SUCCESS)
    VKSKIN_CASE(VK_NOT_READY)
    VKSKIN_CASE(VK_TIMEOUT)
    VKSKIN_CASE(VK_INCOMPLETE)
    VKSKIN_CASE(VK_ERROR_OUT_OF_HOST_MEMORY)
    VKSKIN_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    VKSKIN_CASE(VK_ERROR_INITIALIZATION_FAILED)
    VKSKIN_CASE(VK_ERROR_DEVICE_LOST)
    VKSKIN_CASE(VK_ERROR_MEMORY_MAP_FAILED)
    VKSKIN_CASE(VK_ERROR_LAYER_NOT_PRESENT)
    VKSKIN_CASE(VK_ERROR_EXTENSION_NOT_PRESENT)
    VKSKIN_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
    VKSKIN_CASE(VK_ERROR_INCOMPATIBLE_DRIVER)
    VKSKIN_CASE(VK_ERROR_TOO_MANY_OBJECTS)
    VKSKIN_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED)
    VKSKIN_CASE(VK_ERROR_FRAGMENTED_POOL)
    VKSKIN_CASE(VK_ERROR_UNKNOWN)
    VKSKIN_CASE(VK_ERROR_OUT_OF_POOL_MEMORY)
#undef VKSKIN_CASE
    default: return "VkResult (unlisted)";
  }
}

namespace vk {
namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

bool has_layer(const char* name) {
  uint32_t count = 0;
  if (vkEnumerateInstanceLayerProperties(&count, nullptr) != VK_SUCCESS) return false;
  std::vector<VkLayerProperties> layers(count);
  if (vkEnumerateInstanceLayerProperties(&count, layers.data()) < 0) return false;
  return std::any_of(layers.begin(), layers.end(),
                     [&](const VkLayerProperties& l) { return std::strcmp(l.layerName, name) == 0; });
}

bool has_instance_extension(const char* name) {
  uint32_t count = 0;
  if (vkEnumerateInstanceExtensionProperties(nullptr, &count, nullptr) != VK_SUCCESS) return false;
  std::vector<VkExtensionProperties> exts(count);
  if (vkEnumerateInstanceExtensionProperties(nullptr, &count, exts.data()) < 0) return false;
  return std::any_of(exts.begin(), exts.end(),
                     [&](const VkExtensionProperties& e) { return std::strcmp(e.extensionName, name) == 0; });
}

// The loader answers VK_ERROR_INCOMPATIBLE_DRIVER when it finds no ICD; say so in plain words.
[[noreturn]] void throw_instance_error(VkResult r) {
  if (r == VK_ERROR_INCOMPATIBLE_DRIVER) {
    throw VulkanError("Vulkan", r,
                      "no Vulkan driver found (the loader libvulkan is present but no ICD answered; install a "
                      "driver such as mesa-vulkan-drivers for lavapipe, or use the CPU backend)");
  }
  throw VulkanError("vkCreateInstance", r, "cannot create a Vulkan 1.2 instance");
}

int type_rank(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 1;
    default: return 0;
  }
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = char(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Compute family, preferring one with timestamps (the per-stage timings need them).
bool pick_queue_family(VkPhysicalDevice pd, uint32_t& family, uint32_t& timestamp_bits) {
  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &count, families.data());
  int best = -1;
  for (uint32_t i = 0; i < count; ++i) {
    if (!(families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) || families[i].queueCount == 0) continue;
    if (best < 0 || (families[best].timestampValidBits == 0 && families[i].timestampValidBits > 0)) best = int(i);
  }
  if (best < 0) return false;
  family = uint32_t(best);
  timestamp_bits = families[best].timestampValidBits;
  return true;
}

std::vector<PhysicalDeviceInfo> describe_devices(VkInstance instance, std::vector<VkPhysicalDevice>* handles) {
  uint32_t count = 0;
  vk_check(vkEnumeratePhysicalDevices(instance, &count, nullptr), "vkEnumeratePhysicalDevices");
  std::vector<VkPhysicalDevice> pds(count);
  vk_check(vkEnumeratePhysicalDevices(instance, &count, pds.data()), "vkEnumeratePhysicalDevices");
  pds.resize(count);
  std::vector<PhysicalDeviceInfo> out;
  for (uint32_t i = 0; i < count; ++i) {
    VkPhysicalDeviceProperties props;
    vkGetPhysicalDeviceProperties(pds[i], &props);
    uint32_t family = 0, bits = 0;
    PhysicalDeviceInfo info;
    info.index = i;
    info.name = props.deviceName;
    info.type = props.deviceType;
    info.api_version = props.apiVersion;
    info.usable = props.apiVersion >= VK_API_VERSION_1_2 && pick_queue_family(pds[i], family, bits);
    out.push_back(std::move(info));
  }
  if (handles) *handles = std::move(pds);
  return out;
}

VkInstance create_instance(const char* app_name, bool validation, bool debug_utils) {
  VkApplicationInfo app{};
  app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
  app.pApplicationName = app_name;
  app.pEngineName = "vkskin";
  app.apiVersion = VK_API_VERSION_1_2;
  std::vector<const char*> layers, extensions;
  if (validation) layers.push_back(kValidationLayer);
  if (debug_utils) extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  VkInstanceCreateInfo ci{};
  ci.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
  ci.pApplicationInfo = &app;
  ci.enabledLayerCount = uint32_t(layers.size());
  ci.ppEnabledLayerNames = layers.data();
  ci.enabledExtensionCount = uint32_t(extensions.size());
  ci.ppEnabledExtensionNames = extensions.data();
  VkInstance instance = VK_NULL_HANDLE;
  const VkResult r = vkCreateInstance(&ci, nullptr, &instance);
  if (r != VK_SUCCESS) throw_instance_error(r);
  return instance;
}

}  // namespace

std::vector<PhysicalDeviceInfo> list_physical_devices() {
  VkInstance instance = create_instance("vkskin", false, false);
  try {
    auto out = describe_devices(instance, nullptr);
    vkDestroyInstance(instance, nullptr);
    return out;
  } catch (...) {
    vkDestroyInstance(instance, nullptr);
    throw;
  }
}

uint32_t select_physical_device(const std::vector<PhysicalDeviceInfo>& devices, std::string_view selector) {
  std::string names;
  for (const auto& d : devices) {
    names += (names.empty() ? "" : ", ") + std::to_string(d.index) + " \"" + d.name + "\"" + (d.usable ? "" : " (unusable)");
  }
  if (devices.empty()) {
    throw Error("Vulkan", "no Vulkan physical device (a loader and ICD are installed but report no device)");
  }
  if (selector.empty()) {
    int best = -1;
    for (const auto& d : devices) {
      if (d.usable && (best < 0 || type_rank(d.type) > type_rank(devices[best].type))) best = int(d.index);
    }
    if (best < 0) throw Error("Vulkan", "no physical device supports Vulkan 1.2 with a compute queue (found: " + names + ")");
    return uint32_t(best);
  }
  const bool numeric = std::all_of(selector.begin(), selector.end(), [](char c) { return c >= '0' && c <= '9'; });
  for (const auto& d : devices) {
    const bool match = numeric ? std::to_string(d.index) == selector
                               : lower(d.name).find(lower(selector)) != std::string::npos;
    if (!match) continue;
    if (!d.usable) throw Error("device \"" + std::string(selector) + "\"", "device " + d.name + " lacks Vulkan 1.2 or a compute queue");
    return d.index;
  }
  throw Error("device \"" + std::string(selector) + "\"", "no Vulkan device matches (found: " + names + ")");
}

Context::Context(const ContextOptions& options)
    : owns_(true), on_message_(options.on_message), fence_timeout_ns_(options.fence_timeout_ns) {
  bool validation = false;
  switch (options.validation) {
    case Validation::Off: break;
#ifdef NDEBUG
    case Validation::Default: break;
#else
    case Validation::Default:
#endif
    case Validation::On: validation = has_layer(kValidationLayer); break;
    case Validation::Required:
      if (!has_layer(kValidationLayer)) {
        throw Error("Vulkan", std::string(kValidationLayer) + " is required but not installed (vulkan-validationlayers)");
      }
      validation = true;
      break;
  }
  const bool debug_utils = validation && has_instance_extension(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  instance_ = create_instance(options.application_name.c_str(), validation, debug_utils);
  try {
    if (debug_utils) {
      VkDebugUtilsMessengerCreateInfoEXT mci{};
      mci.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT;
      mci.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
      mci.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                        VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
      mci.pfnUserCallback = &Context::debug_callback;
      mci.pUserData = this;
      auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
          vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
      if (create == nullptr) throw Error("Vulkan", "vkCreateDebugUtilsMessengerEXT is missing");
      vk_check(create(instance_, &mci, nullptr, &messenger_), "vkCreateDebugUtilsMessengerEXT");
    } else if (options.validation == Validation::Required) {
      throw Error("Vulkan", "validation required but VK_EXT_debug_utils is missing");
    }

    std::vector<VkPhysicalDevice> handles;
    const auto devices = describe_devices(instance_, &handles);
    std::string selector = options.device;
    if (selector.empty()) {
      if (const char* env = std::getenv("VKSKIN_DEVICE")) selector = env;
    }
    const uint32_t index = select_physical_device(devices, selector);
    physical_device_ = handles[index];
    if (!pick_queue_family(physical_device_, queue_family_, timestamp_valid_bits_)) {
      throw Error("Vulkan", "no compute queue");
    }

    const float priority = 1.0f;
    VkDeviceQueueCreateInfo qci{};
    qci.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
    qci.queueFamilyIndex = queue_family_;
    qci.queueCount = 1;
    qci.pQueuePriorities = &priority;
    VkDeviceCreateInfo dci{};
    dci.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
    dci.queueCreateInfoCount = 1;
    dci.pQueueCreateInfos = &qci;
    // shaderInt64 where the device has it: the pose kernel then stores a world matrix in two
    // 32-byte stores (gpu::Evaluator checks the same support, for devices it created).
    VkPhysicalDeviceFeatures supported{}, enabled{};
    vkGetPhysicalDeviceFeatures(physical_device_, &supported);
    enabled.shaderInt64 = supported.shaderInt64;
    dci.pEnabledFeatures = &enabled;
    vk_check(vkCreateDevice(physical_device_, &dci, nullptr, &device_), "vkCreateDevice");
    vkGetDeviceQueue(device_, queue_family_, 0, &queue_);
    query_device();
  } catch (...) {
    destroy();
    throw;
  }
}

Context::Context(const AdoptedHandles& h)
    : owns_(false),
      instance_(h.instance),
      physical_device_(h.physical_device),
      device_(h.device),
      queue_(h.queue),
      queue_family_(h.queue_family) {
  if (!instance_ || !physical_device_ || !device_ || !queue_) {
    throw Error("adopted Vulkan handles", "instance, physical device, device and queue must all be set");
  }
  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical_device_, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(physical_device_, &count, families.data());
  if (queue_family_ >= count || !(families[queue_family_].queueFlags & VK_QUEUE_COMPUTE_BIT)) {
    throw Error("adopted Vulkan handles", "queue family " + std::to_string(queue_family_) + " has no compute support");
  }
  timestamp_valid_bits_ = families[queue_family_].timestampValidBits;
  query_device();
  if (properties_.apiVersion < VK_API_VERSION_1_2) {
    throw Error("adopted Vulkan handles", std::string(properties_.deviceName) + " lacks Vulkan 1.2");
  }
}

Context::~Context() { destroy(); }

void Context::query_device() {
  vkGetPhysicalDeviceProperties(physical_device_, &properties_);
  vkGetPhysicalDeviceMemoryProperties(physical_device_, &memory_properties_);
}

void Context::destroy() {
  if (!owns_) return;
  if (device_) {
    vkDeviceWaitIdle(device_);
    vkDestroyDevice(device_, nullptr);
    device_ = VK_NULL_HANDLE;
  }
  if (messenger_) {
    auto destroy_messenger = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy_messenger) destroy_messenger(instance_, messenger_, nullptr);
    messenger_ = VK_NULL_HANDLE;
  }
  if (instance_) {
    vkDestroyInstance(instance_, nullptr);
    instance_ = VK_NULL_HANDLE;
  }
}

std::string Context::last_validation_message() const {
  std::lock_guard<std::mutex> lock(message_mutex_);
  return last_message_;
}

VKAPI_ATTR VkBool32 VKAPI_CALL Context::debug_callback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                      VkDebugUtilsMessageTypeFlagsEXT,
                                                      const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                      void* user) {
  auto* self = static_cast<Context*>(user);
  const bool error = severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  self->validation_messages_.fetch_add(1);
  if (error) self->validation_errors_.fetch_add(1);
  const char* text = data && data->pMessage ? data->pMessage : "";
  {
    std::lock_guard<std::mutex> lock(self->message_mutex_);
    self->last_message_ = text;
  }
  if (self->on_message_) self->on_message_(error ? MessageSeverity::Error : MessageSeverity::Warning, text);
  return VK_FALSE;
}

uint32_t Context::find_memory_type(uint32_t type_bits, VkMemoryPropertyFlags required,
                                   VkMemoryPropertyFlags preferred) const {
  uint32_t fallback = UINT32_MAX;
  for (uint32_t i = 0; i < memory_properties_.memoryTypeCount; ++i) {
    if (!(type_bits & (1u << i))) continue;
    const VkMemoryPropertyFlags f = memory_properties_.memoryTypes[i].propertyFlags;
    if ((f & required) != required) continue;
    if ((f & preferred) == preferred) return i;
    if (fallback == UINT32_MAX) fallback = i;
  }
  return fallback;
}

VkDeviceSize Context::device_local_heap_size() const {
  VkDeviceSize best = 0;
  for (uint32_t i = 0; i < memory_properties_.memoryHeapCount; ++i) {
    if (memory_properties_.memoryHeaps[i].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) {
      best = std::max(best, memory_properties_.memoryHeaps[i].size);
    }
  }
  return best;
}

}  // namespace vk
}  // namespace vkskin
