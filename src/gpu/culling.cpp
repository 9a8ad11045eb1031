// SPDX-License-Identifier: MIT
#include "gpu/culling.hpp"
#include "vkskin/model/text.hpp"

#include "vkskin/gpu/batch.hpp"
#include "vkskin/model/bounds.hpp"
#include "vkskin/model/error.hpp"
#include "shaders/embedded.hpp"
#include "vkskin/vk/error.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cstring>
#include <string>

namespace vkskin::gpu {
namespace {

constexpr uint32_t kWorkgroupSize = 64;  // local_size_x of cull.comp
constexpr uint32_t kCullBindingCount = 11;
constexpr uint64_t kFenceTimeoutNs = 20'000'000'000ull;
// The kernel's loops besides the joint loop (6 planes) and the compiler's, against kLoopBudget.
constexpr uint32_t kOtherLoopIterations = 64;

// Mirrors Push of shaders/cull.comp.
struct CullPush {
  glm::vec4 planes[6];
  uint32_t instance_count, block_first, block_count, finish, group_divisor, segment_count, segment_divisor, window_base;
};
static_assert(sizeof(CullPush) == 128);

VkDescriptorType binding_type(uint32_t b) {
  return b >= 2 && b <= 4 ? VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
}

vk::UniqueBufferView texel_view(VkDevice device, VkBuffer buffer, VkFormat format, VkDeviceSize bytes) {
  VkBufferViewCreateInfo ci{};
  ci.sType = VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO;
  ci.buffer = buffer;
  ci.format = format;
  ci.range = bytes;
  VkBufferView view = VK_NULL_HANDLE;
  vk_check(vkCreateBufferView(device, &ci, nullptr, &view), "vkCreateBufferView");
  return vk::UniqueBufferView(device, view);
}

}  // namespace

Culler::Culler(vk::Context& ctx, CullerOptions options) : ctx_(ctx), options_(options) {
  if (options_.joint_block == 0 || options_.joint_block > kLoopBudget - kOtherLoopIterations) {
    throw Error("culler", "joint_block must lie in [1, kLoopBudget - " + std::to_string(kOtherLoopIterations) + "]");
  }
  VkDescriptorSetLayoutBinding bindings[kCullBindingCount];
  for (uint32_t b = 0; b < kCullBindingCount; ++b) bindings[b] = {b, binding_type(b), 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
  layout_ = vk::make_compute_layout(ctx_.device(), bindings, sizeof(CullPush));
  pipeline_ = vk::make_compute_pipeline(ctx_.device(), layout_.pipeline_layout.get(), shaders::cull);
  const VkDescriptorPoolSize sizes[2] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 8}, {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 3}};
  VkDescriptorPoolCreateInfo dpci{};
  dpci.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  dpci.maxSets = 1;
  dpci.poolSizeCount = 2;
  dpci.pPoolSizes = sizes;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  vk_check(vkCreateDescriptorPool(ctx_.device(), &dpci, nullptr, &pool), "vkCreateDescriptorPool");
  pool_ = vk::UniqueDescriptorPool(ctx_.device(), pool);
  VkDescriptorSetLayout set_layout = layout_.set_layout.get();
  VkDescriptorSetAllocateInfo dsai{};
  dsai.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
  dsai.descriptorPool = pool;
  dsai.descriptorSetCount = 1;
  dsai.pSetLayouts = &set_layout;
  vk_check(vkAllocateDescriptorSets(ctx_.device(), &dsai, &set_), "vkAllocateDescriptorSets");
  commands_ = vk::make_command_slot(ctx_, VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT);
  queries_ = vk::make_timestamp_pool(ctx_, 2);
  grow_segments(1);
}

Culler::~Culler() {
  if (ctx_.device() != VK_NULL_HANDLE && !ctx_.device_lost()) vkQueueWaitIdle(ctx_.queue());
}

uint32_t Culler::add_mesh(const SkinnedMesh& mesh) {
  // A mesh without skin joints would leave its instances' lanes without a dispatch to test them.
  if (mesh.skin_joints.empty()) throw Error("culler: mesh " + quoted_name(mesh.name), "the skin has no joints");
  const MeshBounds bounds = compute_mesh_bounds(mesh);
  MeshRecord rec;
  rec.first = uint32_t(spheres_.size());
  rec.count = uint32_t(bounds.joints.size());
  rec.slack_bits = std::bit_cast<uint32_t>(bounds.weight_slack);
  for (const JointSphere& js : bounds.joints) {
    if (js.joint < 0) throw Error("culler: mesh " + quoted_name(mesh.name), "negative skin joint");
    spheres_.emplace_back(js.centre, js.radius);
    sphere_joints_.push_back(uint32_t(js.joint));
    rec.max_joint = std::max(rec.max_joint, uint32_t(js.joint));
  }
  const auto make = [&](const void* data, size_t bytes, VkBufferUsageFlags usage) {
    vk::Buffer b(ctx_, bytes, usage | VK_BUFFER_USAGE_TRANSFER_DST_BIT, vk::MemoryUse::DeviceLocal);
    vk::upload(ctx_, b, 0, data, bytes);
    return b;
  };
  meshes_.push_back(rec);
  std::vector<glm::uvec4> table;
  for (const MeshRecord& m : meshes_) table.emplace_back(m.first, m.count, m.slack_bits, 0u);
  vkQueueWaitIdle(ctx_.queue());  // the old tables may still be in use by a submitted cull
  sphere_buffer_ = make(spheres_.data(), spheres_.size() * sizeof(glm::vec4), VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
  joint_buffer_ = make(sphere_joints_.data(), sphere_joints_.size() * 4, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
  mesh_buffer_ = make(table.data(), table.size() * sizeof(glm::uvec4), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  sphere_view_ = vk::make_texel_view(ctx_, sphere_buffer_, VK_FORMAT_R32G32B32A32_SFLOAT);
  joint_view_ = vk::make_texel_view(ctx_, joint_buffer_, VK_FORMAT_R32_UINT);
  descriptors_dirty_ = true;
  return uint32_t(meshes_.size() - 1);
}

uint32_t Culler::add_unbounded_mesh() {
  meshes_.push_back(MeshRecord{});
  std::vector<glm::uvec4> table;
  for (const MeshRecord& m : meshes_) table.emplace_back(m.first, m.count, m.slack_bits, 0u);
  vkQueueWaitIdle(ctx_.queue());
  mesh_buffer_ = vk::Buffer(ctx_, table.size() * sizeof(glm::uvec4), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                            vk::MemoryUse::DeviceLocal);
  vk::upload(ctx_, mesh_buffer_, 0, table.data(), table.size() * sizeof(glm::uvec4));
  if (!sphere_buffer_) {
    // The texel bindings need a buffer even when no mesh has spheres.
    const glm::vec4 none(0.0f, 0.0f, 0.0f, -1.0f);
    const uint32_t zero = 0;
    sphere_buffer_ = vk::Buffer(ctx_, sizeof(none), VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                                vk::MemoryUse::DeviceLocal);
    vk::upload(ctx_, sphere_buffer_, 0, &none, sizeof(none));
    joint_buffer_ = vk::Buffer(ctx_, 4, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                               vk::MemoryUse::DeviceLocal);
    vk::upload(ctx_, joint_buffer_, 0, &zero, 4);
    sphere_view_ = vk::make_texel_view(ctx_, sphere_buffer_, VK_FORMAT_R32G32B32A32_SFLOAT);
    joint_view_ = vk::make_texel_view(ctx_, joint_buffer_, VK_FORMAT_R32_UINT);
  }
  descriptors_dirty_ = true;
  return uint32_t(meshes_.size() - 1);
}

void Culler::grow(uint32_t instances) {
  if (instances <= capacity_) return;
  const uint32_t capacity = std::max(instances, capacity_ * 2);
  const uint64_t max_range = ctx_.properties().limits.maxStorageBufferRange;
  if (uint64_t(capacity) * 32 > max_range) throw Error("culler: " + std::to_string(instances) + " instances", "exceed maxStorageBufferRange");
  vkQueueWaitIdle(ctx_.queue());
  instance_buffer_ = vk::Buffer(ctx_, uint64_t(capacity) * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostMapped);
  box_buffer_ = vk::Buffer(ctx_, uint64_t(capacity) * 32, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                           vk::MemoryUse::DeviceLocal);
  visible_ = vk::Buffer(ctx_, sizeof(CullHeader) + uint64_t(capacity) * 4,
                        VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT |
                            VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                        vk::MemoryUse::DeviceLocal);
  flags_ = vk::Buffer(ctx_, uint64_t(capacity) * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostMapped);
  capacity_ = capacity;
  descriptors_dirty_ = true;
  ++generation_;
}

void Culler::grow_list(uint32_t entries) {
  if (entries <= list_capacity_) return;
  // The ranks, their masks (32 per word), then skin.comp's rows, 4 words each, at most one per
  // rank (common.glsl's cull_list): a multiple of 128 keeps each part whole RGBA32UI texels.
  const uint32_t capacity = uint32_t(align_up(std::max(entries, list_capacity_ * 2), 128));
  const uint64_t words = uint64_t(capacity) + capacity / 32 + 4ull * capacity;
  if (words * 4 > ctx_.properties().limits.maxStorageBufferRange || words / 4 > ctx_.properties().limits.maxTexelBufferElements) {
    throw Error("culler: " + std::to_string(entries) + " list entries", "exceed maxStorageBufferRange or maxTexelBufferElements");
  }
  vkQueueWaitIdle(ctx_.queue());
  list_ = vk::Buffer(ctx_, words * 4,
                     VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                     vk::MemoryUse::DeviceLocal);
  order_ = vk::Buffer(ctx_, uint64_t(capacity) * 4, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, vk::MemoryUse::HostMapped);
  // 4 ranks per texel (common.glsl's cull_list; segments start at kCullListAlign entries).
  list_view_ = vk::make_texel_view(ctx_, list_, VK_FORMAT_R32G32B32A32_UINT);
  order_view_ = vk::make_texel_view(ctx_, order_, VK_FORMAT_R32_UINT);
  list_capacity_ = capacity;
  descriptors_dirty_ = true;
  ++generation_;
}

void Culler::grow_segments(uint32_t segments) {
  if (segments <= segment_capacity_) return;
  const uint32_t capacity = std::max(segments, segment_capacity_ * 2);
  if (uint64_t(capacity) * kSegmentBytes > ctx_.properties().limits.maxStorageBufferRange) {
    throw Error("culler: " + std::to_string(segments) + " segments", "exceed maxStorageBufferRange");
  }
  vkQueueWaitIdle(ctx_.queue());
  segments_ = vk::Buffer(ctx_, uint64_t(capacity) * kSegmentBytes,
                         VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT |
                             VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT |
                             VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                         vk::MemoryUse::DeviceLocal);
  segment_info_ = vk::Buffer(ctx_, uint64_t(capacity) * 16, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostMapped);
  segments_view_ = vk::make_texel_view(ctx_, segments_, VK_FORMAT_R32G32B32A32_UINT);
  segment_capacity_ = capacity;
  descriptors_dirty_ = true;
  ++generation_;
}

void Culler::prepare(std::span<const CullInstance> instances, VkBuffer world, VkDeviceSize world_bytes) {
  prepare(instances, world, world_bytes, {}, {}, 64);
}

void Culler::prepare(std::span<const CullInstance> instances, VkBuffer world, VkDeviceSize world_bytes,
                     std::span<const CullSegment> segments, std::span<const uint32_t> order, uint32_t segment_divisor) {
  if (instances.empty()) throw Error("culler", "no instances");
  if (segment_divisor == 0) throw Error("culler", "segment_divisor must be > 0");
  if (order.size() > cull_list_capacity(uint32_t(std::min<size_t>(instances.size(), UINT32_MAX / 8))))
    throw Error("culler", "order longer than the batch's list");
  if (world == VK_NULL_HANDLE || world_bytes == 0 || world_bytes % 16 != 0) throw Error("culler", "no world buffer, or its size is not whole vec4s");
  if (world_bytes / 16 > ctx_.properties().limits.maxTexelBufferElements) throw Error("culler", "world buffer exceeds maxTexelBufferElements");
  grow(uint32_t(instances.size()));
  grow_list(uint32_t(std::max<size_t>(order.size(), 1)));
  auto* table = static_cast<glm::uvec4*>(instance_buffer_.mapped());
  if (table == nullptr) throw Error("culler", "instance table is not host-mapped");
  max_skin_joints_ = 0;
  for (size_t i = 0; i < instances.size(); ++i) {
    const CullInstance& in = instances[i];
    // The message is built only on failure: prepare runs every evaluator frame.
    const auto refuse = [i](const char* problem) { throw Error("culler: instance " + std::to_string(i), problem); };
    if (in.mesh >= meshes_.size()) refuse("unknown mesh");
    const MeshRecord& m = meshes_[in.mesh];
    if (m.max_joint >= in.joint_count) refuse("the mesh's skin joints exceed the instance's joints");
    if (in.world_offset % 16 != 0 || in.world_offset + uint64_t(in.joint_count) * 64 > world_bytes)
      refuse("world matrices outside the world buffer");
    if (in.segment != kNoCullSegment && (in.segment >= segments.size() || segments[in.segment].list_base + uint64_t(in.rank) >= order.size()))
      refuse("cull segment or rank outside the segment table");
    table[i] = glm::uvec4(uint32_t(in.world_offset / 16), in.mesh, in.segment, in.rank);
    max_skin_joints_ = std::max(max_skin_joints_, m.count);
  }
  grow_segments(uint32_t(std::max<size_t>(segments.size(), 1)));
  auto* info = static_cast<glm::uvec4*>(segment_info_.mapped());
  auto* order_table = static_cast<uint32_t*>(order_.mapped());
  if (info == nullptr || order_table == nullptr) throw Error("culler", "segment tables are not host-mapped");
  for (size_t s = 0; s < segments.size(); ++s) {
    if (segments[s].ranks > kMaxCullSegment || segments[s].list_base % kCullListAlign != 0 ||
        segments[s].list_base + uint64_t(segments[s].ranks) > order.size()) {
      throw Error("culler: segment " + std::to_string(s), "ranks beyond kMaxCullSegment or the list");
    }
    info[s] = glm::uvec4(segments[s].list_base, segments[s].vertex_groups, segments[s].ranks, 0u);
  }
  if (!order.empty()) std::memcpy(order_table, order.data(), order.size() * 4);
  segment_count_ = uint32_t(segments.size());
  segment_divisor_ = segment_divisor;
  if (world != world_ || world_bytes != world_bytes_) {
    vkQueueWaitIdle(ctx_.queue());
    world_view_ = texel_view(ctx_.device(), world, VK_FORMAT_R32G32B32A32_SFLOAT, world_bytes);
    world_ = world;
    world_bytes_ = world_bytes;
    descriptors_dirty_ = true;
  }
  instance_count_ = uint32_t(instances.size());
  if (descriptors_dirty_) write_descriptors();
}

void Culler::write_descriptors() {
  const VkDescriptorBufferInfo buffers[kCullBindingCount] = {
      {instance_buffer_.get(), 0, VK_WHOLE_SIZE}, {mesh_buffer_.get(), 0, VK_WHOLE_SIZE}, {}, {}, {}, {box_buffer_.get(), 0, VK_WHOLE_SIZE},
      {visible_.get(), 0, VK_WHOLE_SIZE}, {flags_.get(), 0, VK_WHOLE_SIZE}, {segments_.get(), 0, VK_WHOLE_SIZE},
      {segment_info_.get(), 0, VK_WHOLE_SIZE}, {list_.get(), 0, VK_WHOLE_SIZE}};
  const VkBufferView views[kCullBindingCount] = {VK_NULL_HANDLE, VK_NULL_HANDLE, world_view_.get(), sphere_view_.get(), joint_view_.get(),
                                             VK_NULL_HANDLE, VK_NULL_HANDLE, VK_NULL_HANDLE, VK_NULL_HANDLE, VK_NULL_HANDLE, VK_NULL_HANDLE};
  VkWriteDescriptorSet writes[kCullBindingCount];
  for (uint32_t b = 0; b < kCullBindingCount; ++b) {
    writes[b] = {};
    writes[b].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
    writes[b].dstSet = set_;
    writes[b].dstBinding = b;
    writes[b].descriptorCount = 1;
    writes[b].descriptorType = binding_type(b);
    if (binding_type(b) == VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER) {
      writes[b].pTexelBufferView = &views[b];
    } else {
      writes[b].pBufferInfo = &buffers[b];
    }
  }
  vkUpdateDescriptorSets(ctx_.device(), kCullBindingCount, writes, 0, nullptr);
  descriptors_dirty_ = false;
}

uint32_t Culler::dispatches() const {
  return std::max(1u, (max_skin_joints_ + options_.joint_block - 1) / options_.joint_block) + 1;
}

void Culler::record(VkCommandBuffer cmd, const cpu::Frustum& frustum, uint32_t group_divisor) const {
  CullPush push{};
  for (int p = 0; p < 6; ++p) push.planes[p] = glm::vec4(glm::vec3(frustum.planes[p].normal), float(frustum.planes[p].d));
  push.instance_count = instance_count_;
  push.block_count = options_.joint_block;
  push.group_divisor = std::max(1u, group_divisor);
  push.segment_count = segment_count_;
  push.segment_divisor = segment_divisor_;
  push.window_base = window_base();
  vkCmdFillBuffer(cmd, visible_.get(), 0, sizeof(CullHeader), 0u);
  if (segment_count_ > 0) {
    vkCmdFillBuffer(cmd, segments_.get(), 0, segment_count_ * kSegmentBytes, 0u);
    vkCmdFillBuffer(cmd, list_.get(), 4ull * window_base(), 4ull * (window_base() / 32), 0u);
  }
  VkMemoryBarrier mb{};
  mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_.get());
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_.pipeline_layout.get(), 0, 1, &set_, 0, nullptr);
  const uint32_t groups = (instance_count_ + kWorkgroupSize - 1) / kWorkgroupSize;
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
  // At least one dispatch: instances of meshes without a bound are decided in the first.
  for (uint32_t first = 0; first < std::max(1u, max_skin_joints_); first += options_.joint_block) {
    push.block_first = first;
    vkCmdPushConstants(cmd, layout_.pipeline_layout.get(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(CullPush), &push);
    vkCmdDispatch(cmd, groups, 1, 1);
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
  }
  push.finish = 1;
  vkCmdPushConstants(cmd, layout_.pipeline_layout.get(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(CullPush), &push);
  vkCmdDispatch(cmd, (std::max(1u, segment_count_) + kWorkgroupSize - 1) / kWorkgroupSize, 1, 1);
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_INDIRECT_COMMAND_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT |
                           VK_PIPELINE_STAGE_HOST_BIT,
                       0, 1, &mb, 0, nullptr, 0, nullptr);
}

double Culler::run(const cpu::Frustum& frustum, uint32_t group_divisor) {
  if (instance_count_ == 0) throw Error("culler", "run() before prepare()");
  if (ctx_.device_lost()) throw VulkanError("culler", VK_ERROR_DEVICE_LOST);
  VkCommandBuffer cmd = commands_.cmd;
  vk_check(vkResetCommandBuffer(cmd, 0), "vkResetCommandBuffer");
  VkCommandBufferBeginInfo bi{};
  bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  vk_check(vkBeginCommandBuffer(cmd, &bi), "vkBeginCommandBuffer");
  // The world matrices were written by an earlier submission of the evaluator: its fence wait
  // made them available; this makes them visible to the kernel's texel reads.
  VkMemoryBarrier mb{};
  mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_HOST_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT | VK_PIPELINE_STAGE_HOST_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1,
                       &mb, 0, nullptr, 0, nullptr);
  if (queries_) {
    vkCmdResetQueryPool(cmd, queries_.get(), 0, 2);
    vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_.get(), 0);
  }
  record(cmd, frustum, group_divisor);
  if (queries_) vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_.get(), 1);
  vk_check(vkEndCommandBuffer(cmd), "vkEndCommandBuffer");
  VkFence fence = commands_.fence.get();
  vk_check(vkResetFences(ctx_.device(), 1, &fence), "vkResetFences");
  VkSubmitInfo si{};
  si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd;
  const auto start = std::chrono::steady_clock::now();
  VkResult r = vkQueueSubmit(ctx_.queue(), 1, &si, fence);
  if (r == VK_ERROR_DEVICE_LOST) ctx_.mark_device_lost();
  if (r == VK_SUCCESS) r = vk::wait_for_fence(ctx_, fence, kFenceTimeoutNs);
  const double wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  vk_check(r, "culler: vkQueueSubmit / vkWaitForFences");
  if (!queries_) return wall_ms;
  uint64_t ts[2] = {};
  vk_check(vkGetQueryPoolResults(ctx_.device(), queries_.get(), 0, 2, sizeof(ts), ts, sizeof(uint64_t),
                                 VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
           "vkGetQueryPoolResults");
  return vk::timestamp_ms(ctx_, ts[0], ts[1]);
}

CullReadback Culler::readback() const {
  if (instance_count_ == 0) throw Error("culler", "readback() before prepare()");
  CullReadback out;
  vk::download(ctx_, visible_, 0, &out.header, sizeof(CullHeader));
  if (out.header.visible_count > instance_count_) throw Error("culler", "visible count exceeds the batch");
  out.visible.resize(out.header.visible_count);
  if (!out.visible.empty()) vk::download(ctx_, visible_, kListOffset, out.visible.data(), out.visible.size() * 4);
  std::sort(out.visible.begin(), out.visible.end());
  std::vector<glm::vec4> boxes(size_t(instance_count_) * 2);
  vk::download(ctx_, box_buffer_, 0, boxes.data(), boxes.size() * sizeof(glm::vec4));
  out.boxes.resize(instance_count_);
  for (uint32_t i = 0; i < instance_count_; ++i) out.boxes[i] = {glm::dvec3(boxes[2 * i]), glm::dvec3(boxes[2 * i + 1])};
  return out;
}

bool FrameCuller::prepare(vk::Context& ctx, const PackedAssets& assets, const FramePlan& plan, uint32_t count, VkBuffer world,
                          VkDeviceSize world_bytes, uint32_t workgroup_size) {
  if (!culler_) {
    culler_ = std::make_unique<Culler>(ctx);
    unbounded_ = culler_->add_unbounded_mesh();
  }
  while (mesh_.size() < assets.meshes.size()) {
    const SkinnedMesh& mesh = assets.meshes[mesh_.size()];
    mesh_.push_back(mesh.skin_joints.empty() ? unbounded_ : culler_->add_mesh(mesh));
  }
  if (instances_.size() < count) instances_.resize(count);
  for (size_t i = 0; i < count; ++i) {
    const Placement& p = plan.placements[i];
    instances_[i] = {p.skinned ? mesh_[p.mesh] : unbounded_, p.offset[kWorld], p.joints, p.segment, p.rank};
  }
  segments_.resize(plan.segments.size());
  for (size_t k = 0; k < plan.segments.size(); ++k) {
    const CullSegmentPlan& seg = plan.segments[k];
    segments_[k] = {seg.list_base, (seg.vertex_count + workgroup_size - 1) / workgroup_size, seg.count};
  }
  culler_->prepare(std::span(instances_.data(), count), world, world_bytes, segments_, std::span(plan.cull_order.data(), plan.cull_list_size),
                   workgroup_size);
  if (culler_->generation() == generation_) return false;
  generation_ = culler_->generation();
  return true;
}

}  // namespace vkskin::gpu
