// SPDX-License-Identifier: MIT
// How the device bounds shader loops, measured (shaders/loop_probe.comp). lavapipe's gallivm keeps
// ONE iteration counter per lane group for every loop of a kernel and silently ends loops once
// 65,535 iterations have run in total: nested or consecutive loops do not get more. The
// evaluator's kernels are therefore split into dispatches whose total loop iterations per lane
// stay under gpu::kLoopBudget (docs/limits.md, "Loop bound"). This test prints what the device does and
// checks the one fact the design relies on: a lane may run kLoopBudget iterations in all.
#include "test_util.hpp"

#include "shaders/embedded.hpp"
#include "vkskin/vk/commands.hpp"
#include "vkskin/vk/pipeline.hpp"

#include <cstring>

namespace vkskin::test {
namespace {

class LoopBudget : public GpuTest {
 protected:
  // Lanes' iteration counts for one probe dispatch.
  std::vector<uint32_t> probe(uint32_t mode, uint32_t outer, uint32_t inner, uint32_t lanes) {
    VkDescriptorSetLayoutBinding binding{0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    vk::ComputeLayout layout = vk::make_compute_layout(ctx->device(), std::span(&binding, 1), 16);
    vk::UniquePipeline pipeline = vk::make_compute_pipeline(ctx->device(), layout.pipeline_layout.get(), shaders::loop_probe);
    vk::Buffer counts(*ctx, 4ull * lanes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostMapped);
    std::memset(counts.mapped(), 0, counts.size());
    VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1};
    VkDescriptorPoolCreateInfo dpci{};
    dpci.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
    dpci.maxSets = 1;
    dpci.poolSizeCount = 1;
    dpci.pPoolSizes = &size;
    VkDescriptorPool pool_handle = VK_NULL_HANDLE;
    EXPECT_EQ(vkCreateDescriptorPool(ctx->device(), &dpci, nullptr, &pool_handle), VK_SUCCESS);
    vk::UniqueDescriptorPool pool(ctx->device(), pool_handle);
    VkDescriptorSetLayout sl = layout.set_layout.get();
    VkDescriptorSetAllocateInfo dsai{};
    dsai.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
    dsai.descriptorPool = pool_handle;
    dsai.descriptorSetCount = 1;
    dsai.pSetLayouts = &sl;
    VkDescriptorSet set = VK_NULL_HANDLE;
    EXPECT_EQ(vkAllocateDescriptorSets(ctx->device(), &dsai, &set), VK_SUCCESS);
    VkDescriptorBufferInfo info{counts.get(), 0, VK_WHOLE_SIZE};
    VkWriteDescriptorSet w{};
    w.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
    w.dstSet = set;
    w.descriptorCount = 1;
    w.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    w.pBufferInfo = &info;
    vkUpdateDescriptorSets(ctx->device(), 1, &w, 0, nullptr);
    vk::CommandSlot slot = vk::make_command_slot(*ctx, VK_COMMAND_POOL_CREATE_TRANSIENT_BIT);
    VkCommandBufferBeginInfo bi{};
    bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    vkBeginCommandBuffer(slot.cmd, &bi);
    vkCmdBindPipeline(slot.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.get());
    vkCmdBindDescriptorSets(slot.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout.pipeline_layout.get(), 0, 1, &set, 0, nullptr);
    const uint32_t push[4] = {mode, outer, inner, lanes};
    vkCmdPushConstants(slot.cmd, layout.pipeline_layout.get(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), push);
    vkCmdDispatch(slot.cmd, (lanes + 63) / 64, 1, 1);
    VkMemoryBarrier mb{};
    mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
    mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vkCmdPipelineBarrier(slot.cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0,
                         nullptr);
    vkEndCommandBuffer(slot.cmd);
    VkSubmitInfo si{};
    si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    si.commandBufferCount = 1;
    si.pCommandBuffers = &slot.cmd;
    VkFence fence = slot.fence.get();
    EXPECT_EQ(vkQueueSubmit(ctx->queue(), 1, &si, fence), VK_SUCCESS);
    EXPECT_EQ(vkWaitForFences(ctx->device(), 1, &fence, VK_TRUE, 60'000'000'000ull), VK_SUCCESS);
    std::vector<uint32_t> out(lanes);
    std::memcpy(out.data(), counts.mapped(), 4ull * lanes);
    return out;
  }
};

TEST_F(LoopBudget, ProbeTheDevice) {
  const uint32_t lanes = 64;  // one workgroup of 8 lavapipe lane groups
  const auto single = probe(0, 100000, 0, lanes);
  const auto nested = probe(1, 400, 400, lanes);
  const auto consecutive = probe(2, 50000, 0, lanes);
  const auto budget = probe(0, gpu::kLoopBudget, 0, lanes);
  std::printf("one loop of 100000: %u; nested 400 x 400: %u; two loops of 50000: %u; one loop of %u: %u\n", single[0],
              nested[0], consecutive[0], gpu::kLoopBudget, budget[0]);
  for (uint32_t l = 0; l < lanes; ++l) {
    // Every lane group gets its own budget.
    EXPECT_EQ(budget[l], gpu::kLoopBudget) << "lane " << l;
    EXPECT_EQ(single[l], single[0]);
    EXPECT_EQ(nested[l], nested[0]);
  }
  // Measured on lavapipe (Mesa 22.3.6): 65,535 / 65,208 of 160,000 / 65,531 of 100,000: one
  // counter for all loops, so nesting does not multiply the bound and only splitting the work
  // across dispatches does. A GPU runs them all. Either way a lane gets kLoopBudget and more.
  EXPECT_GE(single[0], 65535u);
  EXPECT_GE(nested[0], 65000u);
  EXPECT_GE(consecutive[0], 65000u);
}

}  // namespace
}  // namespace vkskin::test
