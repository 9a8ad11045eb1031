// SPDX-License-Identifier: MIT
// Context creation, device selection, validation counting, missing drivers, adopted handles.
#include "vkskin/cpu/reference.hpp"
#include "test_util.hpp"

#include <cstring>

#include <cstdlib>

namespace vkskin::test {
namespace {

vk::PhysicalDeviceInfo info(uint32_t index, const char* name, VkPhysicalDeviceType type, bool usable = true) {
  vk::PhysicalDeviceInfo d;
  d.index = index;
  d.name = name;
  d.type = type;
  d.api_version = VK_API_VERSION_1_3;
  d.usable = usable;
  return d;
}

TEST(DeviceSelection, PrefersDiscreteThenIntegratedThenCpu) {
  const std::vector<vk::PhysicalDeviceInfo> devices = {
      info(0, "llvmpipe (LLVM 15)", VK_PHYSICAL_DEVICE_TYPE_CPU),
      info(1, "Intel UHD", VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU),
      info(2, "NVIDIA H100", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU),
      info(3, "Old GPU", VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU, false),
  };
  EXPECT_EQ(vk::select_physical_device(devices, ""), 2u);
  EXPECT_EQ(vk::select_physical_device({devices[0], devices[1]}, ""), 1u);
  EXPECT_EQ(vk::select_physical_device({devices[0]}, ""), 0u);
  EXPECT_EQ(vk::select_physical_device(devices, "0"), 0u);
  EXPECT_EQ(vk::select_physical_device(devices, "LLVMPIPE"), 0u);
  EXPECT_EQ(vk::select_physical_device(devices, "uhd"), 1u);
  EXPECT_THROW(vk::select_physical_device(devices, "9"), Error);
  EXPECT_THROW(vk::select_physical_device(devices, "radeon"), Error);
  EXPECT_THROW(vk::select_physical_device(devices, "old"), Error);  // matches but unusable
  EXPECT_THROW(vk::select_physical_device({}, ""), Error);
}

TEST(Context, CreatesHeadlessComputeDevice) {
  vk::Context ctx(validated_options());
  EXPECT_TRUE(ctx.validation_enabled());
  EXPECT_NE(ctx.device(), VkDevice(VK_NULL_HANDLE));
  EXPECT_NE(ctx.queue(), VkQueue(VK_NULL_HANDLE));
  EXPECT_GE(ctx.properties().apiVersion, uint32_t(VK_API_VERSION_1_2));
  EXPECT_FALSE(ctx.device_name().empty());
  std::printf("device: %s\n", ctx.device_name().c_str());
  EXPECT_EQ(ctx.validation_message_count(), 0u);
}

TEST(Context, SelectsByOptionAndEnvironment) {
  const auto devices = vk::list_physical_devices();
  ASSERT_FALSE(devices.empty());
  const std::string name = devices[0].name;
  vk::ContextOptions o = validated_options();
  o.device = "0";
  EXPECT_EQ(vk::Context(o).device_name(), name);
  o.device = name.substr(0, 4);
  EXPECT_EQ(vk::Context(o).device_name(), name);
  o.device = "no-such-device";
  try {
    vk::Context ctx(o);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no Vulkan device matches"), std::string::npos) << e.what();
  }
  setenv("VKSKIN_DEVICE", "no-such-device", 1);
  EXPECT_THROW(vk::Context ctx(validated_options()), Error);
  o.device = "0";  // the API option wins over the environment
  EXPECT_EQ(vk::Context(o).device_name(), name);
  unsetenv("VKSKIN_DEVICE");
}

TEST(Context, ValidationMessagesAreCounted) {
  uint32_t seen = 0;
  vk::ContextOptions o = validated_options();
  o.on_message = [&](vk::MessageSeverity, std::string_view) { ++seen; };
  vk::Context ctx(o);
  // Deliberately invalid: a zero-sized buffer.
  VkBufferCreateInfo bci{};
  bci.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
  bci.size = 0;
  bci.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  VkBuffer buffer = VK_NULL_HANDLE;
  if (vkCreateBuffer(ctx.device(), &bci, nullptr, &buffer) == VK_SUCCESS) vkDestroyBuffer(ctx.device(), buffer, nullptr);
  EXPECT_GT(ctx.validation_message_count(), 0u);
  EXPECT_GT(ctx.validation_error_count(), 0u);
  EXPECT_EQ(seen, ctx.validation_message_count());
  EXPECT_FALSE(ctx.last_validation_message().empty());
}

TEST(Context, NoDriverIsOneClearError) {
  // Point the loader at a driver manifest that does not exist: as on a machine without an ICD.
  setenv("VK_DRIVER_FILES", "/nonexistent/vkskin_no_icd.json", 1);
  setenv("VK_ICD_FILENAMES", "/nonexistent/vkskin_no_icd.json", 1);
  std::string message;
  try {
    vk::Context ctx(vk::ContextOptions{});
  } catch (const Error& e) {
    message = e.what();
  }
  unsetenv("VK_DRIVER_FILES");
  unsetenv("VK_ICD_FILENAMES");
  std::printf("%s\n", message.c_str());
  EXPECT_NE(message.find("driver"), std::string::npos) << message;
  // The CPU path needs no device.
  const Character w1 = make_w1_character();
  const auto pose = cpu::sample_clip(w1.skeleton, &w1.clip, 0.5, WrapMode::Clamp);
  EXPECT_EQ(cpu::compose(w1.skeleton, pose).size(), 64u);
}

// IK (SPEC 13) on both variants of ik.comp: `plain` on a device without shaderInt64, `packed`
// (32-byte stores: world matrices in 2, a foot lock's state in 1). A resident batch with a foot lock
// on the left leg (planted on even instances, never on odd ones) and a look-at of the head at the
// next instance: the lock is moved between frames, the ankle must land on it, and both variants
// give the same joint matrices, lock states and outcomes, bit for bit.
void expect_same_resident_ik(gpu::Evaluator& plain, gpu::Evaluator& packed, std::vector<gpu::Instance> batch) {
  const uint32_t n = uint32_t(batch.size());
  std::vector<IkRequest> ik;
  std::vector<gpu::IkDrive> drives;
  for (uint32_t i = 0; i < n; ++i) {
    batch[i].ik_first = uint32_t(ik.size());
    batch[i].ik_count = 2;
    IkRequest leg;  // W1's thigh_l, calf_l, foot_l; built straight, so the hinge is given
    leg.start = 48;
    leg.mid = 49;
    leg.end = 50;
    leg.has_mid_axis = true;
    leg.mid_axis = {1.0, 0.0, 0.0};
    leg.keep_end_rotation = true;
    leg.weight = 0.0;
    gpu::IkDrive lock;
    lock.kind = gpu::IkDrive::Kind::FootLock;
    lock.plant_y = i % 2 == 0 ? 1e6f : -1e6f;
    lock.fall = 0.25f;
    IkRequest look;
    look.type = IkType::Aim;
    look.joint = 6;  // head
    look.forward = {0.0, 0.0, 1.0};
    look.max_angle = 1.0;
    gpu::IkDrive follow;
    follow.kind = gpu::IkDrive::Kind::TargetInstance;
    follow.target_instance = (i + 1) % n;
    ik.insert(ik.end(), {leg, look});
    drives.insert(drives.end(), {lock, follow});
  }
  gpu::FrameOptions pose_only;
  pose_only.skin_vertices = false;
  gpu::Evaluator* evs[2] = {&plain, &packed};
  for (gpu::Evaluator* ev : evs) {
    ASSERT_TRUE(ev->prepare_resident(batch, {}, ik, drives, pose_only).ok());
    ASSERT_TRUE(ev->evaluate_resident().ok());  // frame 0: the planted legs lock where they stand
  }
  std::vector<glm::vec3> moved(n);
  for (uint32_t i = 0; i < n; ++i) {
    const gpu::FootLockState s = plain.resident_foot_lock(i, 0);
    ASSERT_EQ(s.locked, i % 2 == 0) << "instance " << i;
    EXPECT_EQ(s.weight, i % 2 == 0 ? 1.0f : 0.0f);
    if (!s.locked) continue;
    gpu::FootLockState m = s;
    // A tenth of the way to the hip, and a little aside: within the leg's reach.
    const glm::vec3 hip = glm::vec3(plain.joint_world(i)[48][3]);
    moved[i] = s.target + 0.1f * (hip - s.target) + glm::vec3(0.01f, 0.0f, 0.01f);
    m.target = moved[i];
    for (gpu::Evaluator* ev : evs) ev->set_resident_foot_lock(i, 0, m);
  }
  for (gpu::Evaluator* ev : evs) ASSERT_TRUE(ev->evaluate_resident().ok());
  for (uint32_t i = 0; i < n; ++i) {
    const std::vector<glm::mat4> a = plain.joint_world(i), b = packed.joint_world(i);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(glm::mat4)), 0) << "instance " << i;
    const gpu::FootLockState sa = plain.resident_foot_lock(i, 0), sb = packed.resident_foot_lock(i, 0);
    EXPECT_EQ(std::memcmp(&sa.target, &sb.target, sizeof(sa.target)), 0) << "instance " << i;
    EXPECT_EQ(sa.locked, sb.locked);
    EXPECT_EQ(sa.planted, sb.planted);
    EXPECT_EQ(sa.weight, sb.weight);
    EXPECT_EQ(std::memcmp(&sa.unlocked_end, &sb.unlocked_end, sizeof(sa.unlocked_end)), 0) << "instance " << i;
    for (uint32_t k = 0; k < 2; ++k) {
      EXPECT_EQ(plain.ik_outcome(i, k).reached, packed.ik_outcome(i, k).reached) << "instance " << i << " request " << k;
    }
    EXPECT_TRUE(plain.ik_outcome(i, 1).reached) << "instance " << i;  // the look-at can always aim
    if (i % 2 == 0) {
      EXPECT_TRUE(sa.locked) << "instance " << i;
      // W1's joints scale (not rigid), so a reached target is only approached: the ankle at least
      // halves its distance to the moved lock.
      const float before = glm::length(sa.unlocked_end - moved[i]), after = glm::length(glm::vec3(a[50][3]) - moved[i]);
      EXPECT_LT(after, 0.5f * before) << "instance " << i;
    } else {
      EXPECT_FALSE(sa.locked);
      EXPECT_FALSE(plain.ik_outcome(i, 0).reached);
      EXPECT_EQ(glm::vec3(a[50][3]), sa.unlocked_end) << "instance " << i;  // no IK on an unlocked leg
    }
  }
}

// Bring-your-own-device: the caller creates instance, device and queue with the plain C API.
TEST(Context, AdoptsCallerHandles) {
  VkApplicationInfo app{};
  app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
  app.apiVersion = VK_API_VERSION_1_2;
  const char* layer = "VK_LAYER_KHRONOS_validation";
  VkInstanceCreateInfo ici{};
  ici.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
  ici.pApplicationInfo = &app;
  ici.enabledLayerCount = 1;
  ici.ppEnabledLayerNames = &layer;
  VkInstance instance = VK_NULL_HANDLE;
  ASSERT_EQ(vkCreateInstance(&ici, nullptr, &instance), VK_SUCCESS);
  uint32_t count = 1;
  VkPhysicalDevice pd = VK_NULL_HANDLE;
  ASSERT_GE(vkEnumeratePhysicalDevices(instance, &count, &pd), 0);
  uint32_t families = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &families, nullptr);
  std::vector<VkQueueFamilyProperties> fp(families);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &families, fp.data());
  uint32_t family = 0;
  while (family < families && !(fp[family].queueFlags & VK_QUEUE_COMPUTE_BIT)) ++family;
  ASSERT_LT(family, families);
  const float priority = 1.0f;
  VkDeviceQueueCreateInfo qci{};
  qci.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
  qci.queueFamilyIndex = family;
  qci.queueCount = 1;
  qci.pQueuePriorities = &priority;
  VkDeviceCreateInfo dci{};
  dci.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
  dci.queueCreateInfoCount = 1;
  dci.pQueueCreateInfos = &qci;
  VkDevice device = VK_NULL_HANDLE;
  ASSERT_EQ(vkCreateDevice(pd, &dci, nullptr, &device), VK_SUCCESS);
  VkQueue queue = VK_NULL_HANDLE;
  vkGetDeviceQueue(device, family, 0, &queue);
  {
    vk::Context ctx(vk::AdoptedHandles{instance, pd, device, queue, family});
    EXPECT_FALSE(ctx.owns_handles());
    gpu::Evaluator ev(ctx);
    const Character w1 = make_w1_character();
    const SkeletonId s = ev.add_skeleton(w1.skeleton);
    const ClipId c = ev.add_clip(s, w1.clip);
    const MeshId m = ev.add_mesh(s, w1.mesh);
    std::vector<gpu::Instance> batch(8);
    for (uint32_t i = 0; i < batch.size(); ++i) {
      batch[i] = {s, c, m, 0.1f * float(i), 1.0f, WrapMode::Loop, w1_instance_world(i, batch.size())};
    }
    expect_pass(gpu::run_conformance(ev, batch));
    // This device was created without shaderInt64, so the evaluator keeps the pose kernel's
    // 16-byte world stores; a context of its own enables the feature where the device has it and
    // stores 32 bytes at a time (docs/gpu.md): the same joint matrices, bit for bit.
    vk::Context own;
    gpu::Evaluator own_ev(own);
    EXPECT_EQ(own_ev.add_skeleton(w1.skeleton), s);
    EXPECT_EQ(own_ev.add_clip(s, w1.clip), c);
    EXPECT_EQ(own_ev.add_mesh(s, w1.mesh), m);
    gpu::FrameOptions pose_only;
    pose_only.skin_vertices = false;
    ASSERT_TRUE(ev.evaluate(batch, pose_only).ok());
    ASSERT_TRUE(own_ev.evaluate(batch, pose_only).ok());
    for (uint32_t i = 0; i < batch.size(); ++i) {
      const std::vector<glm::mat4> a = ev.joint_world(i), b = own_ev.joint_world(i);
      ASSERT_EQ(a.size(), b.size());
      EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(glm::mat4)), 0) << "instance " << i;
    }
    expect_same_resident_ik(ev, own_ev, batch);
    ASSERT_TRUE(ev.evaluate(batch).ok());  // the skinned frame the checks below read
    // The output can be bound by the caller as a vertex buffer.
    const gpu::OutputRange r = ev.vertex_range(5);
    EXPECT_NE(r.buffer, VkBuffer(VK_NULL_HANDLE));
    EXPECT_EQ(r.stride, 32u);
    EXPECT_EQ(r.count, 5000u);
  }
  // The handles are still the caller's and still work.
  EXPECT_EQ(vkDeviceWaitIdle(device), VK_SUCCESS);
  vkDestroyDevice(device, nullptr);
  vkDestroyInstance(instance, nullptr);
}

}  // namespace
}  // namespace vkskin::test
