// SPDX-License-Identifier: MIT
#include "vkskin/gpu/baseline_skinner.hpp"
#include "vkskin/model/text.hpp"

#include "vkskin/gpu/evaluator.hpp"
#include "vkskin/model/error.hpp"
#include "shaders/embedded.hpp"

#include <algorithm>
#include <chrono>
#include <string>

namespace vkskin::gpu {
namespace {

constexpr uint32_t kWorkgroupSize = 64;  // local_size_x of baseline_skin.comp
constexpr uint32_t kMaxGroups = 65535;   // guaranteed maxComputeWorkGroupCount per dimension
constexpr uint64_t kFenceTimeoutNs = 60'000'000'000ull;
constexpr uint32_t kBindingCount = 6;

// Mirrors Push of shaders/baseline_skin.comp.
struct Push {
  uint32_t vertex_count, skin_joint_count, influence_groups, has_normals, first_instance, instance_stride;
};

uint64_t align_up(uint64_t v, uint64_t a) { return (v + a - 1) / a * a; }

VkDescriptorBufferInfo whole(const vk::Buffer& b) { return {b.get(), 0, VK_WHOLE_SIZE}; }

}  // namespace

BaselineSkinner::BaselineSkinner(vk::Context& ctx, const SkinnedMesh& mesh, uint64_t max_binding_bytes) : ctx_(ctx) {
  const size_t vertices = mesh.vertex_count();
  const uint32_t slots = mesh.influences_per_vertex;
  if (vertices == 0) throw Error("baseline skinner: mesh " + quoted_name(mesh.name), "no vertices");
  if (slots == 0 || mesh.joint_indices.size() != vertices * slots || mesh.weights.size() != vertices * slots) {
    throw Error("baseline skinner: mesh " + quoted_name(mesh.name), "influence arrays do not match the vertex count");
  }
  if (!mesh.normals.empty() && mesh.normals.size() != vertices) {
    throw Error("baseline skinner: mesh " + quoted_name(mesh.name), "normal count does not match the vertex count");
  }
  if (mesh.skin_joints.empty()) throw Error("baseline skinner: mesh " + quoted_name(mesh.name), "the skin has no joints");
  vertex_count_ = uint32_t(vertices);
  skin_joint_count_ = uint32_t(mesh.skin_joints.size());
  influence_groups_ = (slots + 3) / 4;
  // The kernel's one loop runs once per group of 4 influences: keep it under the loop bound that
  // lavapipe enforces silently (gpu::kLoopBudget, counted at 8 iterations per group).
  if (influence_groups_ > gpu::kLoopBudget / 8) {
    throw Error("baseline skinner: mesh " + quoted_name(mesh.name),
                std::to_string(slots) + " influences per vertex exceed the kernel's loop bound (" +
                    std::to_string(4 * (gpu::kLoopBudget / 8)) + ")");
  }
  has_normals_ = !mesh.normals.empty();

  // Influences padded to whole groups of 4; padding slots point at joint 0 with weight 0.
  std::vector<glm::vec4> positions(vertices), normals(has_normals_ ? vertices : 1, glm::vec4(0.0f));
  std::vector<glm::uvec4> joints(vertices * influence_groups_, glm::uvec4(0u));
  std::vector<glm::vec4> weights(vertices * influence_groups_, glm::vec4(0.0f));
  for (size_t v = 0; v < vertices; ++v) {
    positions[v] = glm::vec4(mesh.positions[v], 1.0f);
    if (has_normals_) normals[v] = glm::vec4(mesh.normals[v], 0.0f);
    for (uint32_t s = 0; s < slots; ++s) {
      const uint32_t joint = mesh.joint_indices[v * slots + s];
      if (joint >= skin_joint_count_) {
        throw Error("baseline skinner: mesh " + quoted_name(mesh.name) + ": vertex " + std::to_string(v),
                    "joint index " + std::to_string(joint) + " outside the skin");
      }
      joints[v * influence_groups_ + s / 4][s % 4] = joint;
      weights[v * influence_groups_ + s / 4][s % 4] = mesh.weights[v * slots + s];
    }
  }
  const uint64_t max_range = ctx.properties().limits.maxStorageBufferRange;
  auto make_input = [&](const void* data, size_t bytes, const char* what) {
    if (bytes > max_range) {
      throw Error(std::string("baseline skinner: ") + what, "larger than maxStorageBufferRange");
    }
    vk::Buffer b(ctx, bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::DeviceLocal);
    vk::upload(ctx, b, 0, data, bytes);
    return b;
  };
  positions_ = make_input(positions.data(), positions.size() * sizeof(glm::vec4), "positions");
  normals_ = make_input(normals.data(), normals.size() * sizeof(glm::vec4), "normals");
  influence_joints_ = make_input(joints.data(), joints.size() * sizeof(glm::uvec4), "joint indices");
  influence_weights_ = make_input(weights.data(), weights.size() * sizeof(glm::vec4), "weights");

  const uint64_t align = std::max<uint64_t>(16, ctx.properties().limits.minStorageBufferOffsetAlignment);
  instance_stride_bytes_ = align_up(uint64_t(vertex_count_) * 2 * sizeof(glm::vec4), align);
  const uint64_t output_range = max_binding_bytes ? std::min(max_range, max_binding_bytes) : max_range;
  const uint64_t per_binding = std::min<uint64_t>(output_range / instance_stride_bytes_, kMaxGroups);
  if (per_binding == 0) throw Error("baseline skinner: mesh " + quoted_name(mesh.name), "one instance's output exceeds maxStorageBufferRange");
  instances_per_binding_ = uint32_t(per_binding);
  create_pipeline();
}

BaselineSkinner::~BaselineSkinner() {
  // The command buffer may still be pending only if run() threw mid-wait; never destroy under it.
  if (ctx_.device() != VK_NULL_HANDLE && !ctx_.device_lost()) vkQueueWaitIdle(ctx_.queue());
}

void BaselineSkinner::create_pipeline() {
  VkDevice device = ctx_.device();
  VkDescriptorSetLayoutBinding bindings[kBindingCount];
  for (uint32_t b = 0; b < kBindingCount; ++b) {
    bindings[b] = {b, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
  }
  layout_ = vk::make_compute_layout(device, bindings, sizeof(Push));
  pipeline_ = vk::make_compute_pipeline(device, layout_.pipeline_layout.get(), shaders::baseline_skin);

  commands_ = vk::make_command_slot(ctx_, VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT);
  queries_ = vk::make_timestamp_pool(ctx_, 2);
}

void BaselineSkinner::grow(uint32_t instances) {
  if (instances <= capacity_) return;
  const uint64_t palette_bytes = uint64_t(instances) * skin_joint_count_ * 3 * sizeof(glm::vec4);
  if (palette_bytes > ctx_.properties().limits.maxStorageBufferRange) {
    throw Error("baseline skinner: " + std::to_string(instances) + " instances",
                "skinning matrices exceed maxStorageBufferRange");
  }
  // Release the old buffers first: W1's output alone is 164 MB.
  output_ = vk::Buffer();
  palettes_ = vk::Buffer();
  palettes_ = vk::Buffer(ctx_, palette_bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::DeviceLocal);
  output_ = vk::Buffer(ctx_, uint64_t(instances) * instance_stride_bytes_, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                       vk::MemoryUse::DeviceLocal);
  capacity_ = instances;
  instances_ = 0;  // forces new descriptors
}

void BaselineSkinner::write_descriptors() {
  const uint32_t sets = uint32_t(ranges_.size());
  descriptor_pool_ = vk::UniqueDescriptorPool();
  const VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kBindingCount * sets};
  VkDescriptorPoolCreateInfo dpci{};
  dpci.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  dpci.maxSets = sets;
  dpci.poolSizeCount = 1;
  dpci.pPoolSizes = &size;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  vk_check(vkCreateDescriptorPool(ctx_.device(), &dpci, nullptr, &pool), "vkCreateDescriptorPool");
  descriptor_pool_ = vk::UniqueDescriptorPool(ctx_.device(), pool);
  const std::vector<VkDescriptorSetLayout> layouts(sets, layout_.set_layout.get());
  sets_.assign(sets, VK_NULL_HANDLE);
  VkDescriptorSetAllocateInfo dsai{};
  dsai.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
  dsai.descriptorPool = pool;
  dsai.descriptorSetCount = sets;
  dsai.pSetLayouts = layouts.data();
  vk_check(vkAllocateDescriptorSets(ctx_.device(), &dsai, sets_.data()), "vkAllocateDescriptorSets");

  for (uint32_t s = 0; s < sets; ++s) {
    const Range& range = ranges_[s];
    const VkDescriptorBufferInfo infos[kBindingCount] = {
        whole(positions_), whole(normals_), whole(influence_joints_), whole(influence_weights_), whole(palettes_),
        {output_.get(), range.first_instance * instance_stride_bytes_, range.instance_count * instance_stride_bytes_}};
    VkWriteDescriptorSet writes[kBindingCount];
    for (uint32_t b = 0; b < kBindingCount; ++b) {
      writes[b] = {};
      writes[b].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
      writes[b].dstSet = sets_[s];
      writes[b].dstBinding = b;
      writes[b].descriptorCount = 1;
      writes[b].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
      writes[b].pBufferInfo = &infos[b];
    }
    vkUpdateDescriptorSets(ctx_.device(), kBindingCount, writes, 0, nullptr);
  }
}

void BaselineSkinner::record() {
  vk_check(vkResetCommandBuffer(commands_.cmd, 0), "vkResetCommandBuffer");
  VkCommandBufferBeginInfo bi{};
  bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  vk_check(vkBeginCommandBuffer(commands_.cmd, &bi), "vkBeginCommandBuffer");
  if (queries_) {
    vkCmdResetQueryPool(commands_.cmd, queries_.get(), 0, 2);
    vkCmdWriteTimestamp(commands_.cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_.get(), 0);
  }
  vkCmdBindPipeline(commands_.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_.get());
  const uint32_t vertex_groups = (vertex_count_ + kWorkgroupSize - 1) / kWorkgroupSize;
  for (size_t s = 0; s < ranges_.size(); ++s) {
    const Push push{vertex_count_, skin_joint_count_, influence_groups_, has_normals_ ? 1u : 0u,
                    ranges_[s].first_instance, uint32_t(instance_stride_bytes_ / sizeof(glm::vec4))};
    VkDescriptorSet set = sets_[s];
    vkCmdBindDescriptorSets(commands_.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_.pipeline_layout.get(), 0, 1, &set, 0, nullptr);
    vkCmdPushConstants(commands_.cmd, layout_.pipeline_layout.get(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(Push), &push);
    vkCmdDispatch(commands_.cmd, vertex_groups, ranges_[s].instance_count, 1);
  }
  // The outputs become visible to the host readback (and the timestamp closes after the work).
  VkMemoryBarrier mb{};
  mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT;
  vkCmdPipelineBarrier(commands_.cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                       VK_PIPELINE_STAGE_HOST_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &mb, 0, nullptr, 0,
                       nullptr);
  if (queries_) vkCmdWriteTimestamp(commands_.cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_.get(), 1);
  vk_check(vkEndCommandBuffer(commands_.cmd), "vkEndCommandBuffer");
}

void BaselineSkinner::set_palettes(std::span<const glm::mat4> skin_matrices, uint32_t instances) {
  if (instances == 0) throw Error("baseline skinner", "no instances");
  if (skin_matrices.size() != size_t(instances) * skin_joint_count_) {
    throw Error("baseline skinner", std::to_string(skin_matrices.size()) + " skinning matrices for " +
                                        std::to_string(instances) + " instances of " +
                                        std::to_string(skin_joint_count_) + " skin joints");
  }
  grow(instances);
  // glm is column-major: row r of the 3x4 part is (m[0][r], m[1][r], m[2][r], m[3][r]).
  std::vector<glm::vec4> rows(skin_matrices.size() * 3);
  for (size_t k = 0; k < skin_matrices.size(); ++k) {
    const glm::mat4& m = skin_matrices[k];
    for (int r = 0; r < 3; ++r) rows[k * 3 + r] = glm::vec4(m[0][r], m[1][r], m[2][r], m[3][r]);
  }
  vk::upload(ctx_, palettes_, 0, rows.data(), rows.size() * sizeof(glm::vec4));
  if (instances != instances_) {
    ranges_.clear();
    for (uint32_t first = 0; first < instances; first += instances_per_binding_) {
      ranges_.push_back({first, std::min(instances_per_binding_, instances - first)});
    }
    write_descriptors();
    record();
    instances_ = instances;
  }
}

double BaselineSkinner::run() {
  if (instances_ == 0) throw Error("baseline skinner", "run() before set_palettes()");
  if (ctx_.device_lost()) throw VulkanError("baseline skinner", VK_ERROR_DEVICE_LOST);
  VkFence fence = commands_.fence.get();
  vk_check(vkResetFences(ctx_.device(), 1, &fence), "vkResetFences");
  VkSubmitInfo si{};
  si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  si.commandBufferCount = 1;
  si.pCommandBuffers = &commands_.cmd;
  const auto start = std::chrono::steady_clock::now();
  VkResult r = vkQueueSubmit(ctx_.queue(), 1, &si, fence);
  if (r == VK_ERROR_DEVICE_LOST) ctx_.mark_device_lost();
  if (r == VK_SUCCESS) r = vk::wait_for_fence(ctx_, fence, kFenceTimeoutNs);
  const double wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (r == VK_TIMEOUT) throw VulkanError("baseline skinner: fence wait", r, "timed out");
  vk_check(r, "baseline skinner: vkQueueSubmit / vkWaitForFences");
  if (!queries_) return wall_ms;
  uint64_t ts[2] = {};
  vk_check(vkGetQueryPoolResults(ctx_.device(), queries_.get(), 0, 2, sizeof(ts), ts, sizeof(uint64_t),
                                 VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
           "vkGetQueryPoolResults");
  return vk::timestamp_ms(ctx_, ts[0], ts[1]);
}

BaselineVertices BaselineSkinner::readback(uint32_t instance) const {
  if (instance >= instances_) {
    throw Error("baseline skinner: instance " + std::to_string(instance),
                "outside the batch of " + std::to_string(instances_));
  }
  std::vector<glm::vec4> data(size_t(vertex_count_) * 2);
  vk::download(ctx_, output_, instance * instance_stride_bytes_, data.data(), data.size() * sizeof(glm::vec4));
  BaselineVertices out;
  out.positions.resize(vertex_count_);
  if (has_normals_) out.normals.resize(vertex_count_);
  for (uint32_t v = 0; v < vertex_count_; ++v) {
    out.positions[v] = glm::vec3(data[v * 2]);
    if (has_normals_) out.normals[v] = glm::vec3(data[v * 2 + 1]);
  }
  return out;
}

uint64_t BaselineSkinner::device_memory_bytes() const {
  return positions_.size() + normals_.size() + influence_joints_.size() + influence_weights_.size() +
         palettes_.size() + output_.size();
}

}  // namespace vkskin::gpu
