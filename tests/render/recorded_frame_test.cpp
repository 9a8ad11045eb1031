// SPDX-License-Identifier: MIT
// Evaluator::record_frame as an engine uses it (issue 16): the frame's stages recorded into a
// command buffer the test owns, followed in the same buffer by the barrier docs/library.md names
// and a draw of the skinned output as a vertex buffer; the test submits with its own fence. The
// outputs must equal evaluate()'s bit for bit, the draw must cover pixels, and the validation
// layer must stay silent (GpuTest fails on any message).
#include "gpu/test_util.hpp"

#include "vkskin/model/w1.hpp"
#include "vkskin/render/camera.hpp"
#include "render/graphics.hpp"
#include "render/targets.hpp"
#include "shaders/embedded.hpp"
#include "vkskin/vk/commands.hpp"
#include "vkskin/vk/error.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <array>
#include <cstring>

namespace vkskin {
namespace {

class RecordedFrameTest : public test::GpuTest {
 protected:
  std::vector<gpu::Instance> w1_instances(gpu::Evaluator& ev, const Character& w1) {
    const SkeletonId skeleton = ev.add_skeleton(w1.skeleton);
    const ClipId clip = ev.add_clip(skeleton, w1.clip);
    const MeshId mesh = ev.add_mesh(skeleton, w1.mesh);
    std::vector<gpu::Instance> instances(3);
    for (size_t i = 0; i < instances.size(); ++i) {
      instances[i].skeleton = skeleton;
      instances[i].clip = clip;
      instances[i].mesh = mesh;
      instances[i].time = 0.1f + 0.37f * float(i);
      instances[i].world = glm::translate(glm::mat4(1.0f), glm::vec3(1.5f * float(i), 0.0f, 0.0f));
    }
    return instances;
  }
};

TEST_F(RecordedFrameTest, FrameAndDrawInOneCommandBufferEqualEvaluate) {
  const Character w1 = make_w1_character();
  gpu::Evaluator& ev = make_evaluator();
  const std::vector<gpu::Instance> instances = w1_instances(ev, w1);

  // What evaluate() gives (submit and wait inside), then a different frame so that the recorded
  // one has to overwrite every output.
  ASSERT_TRUE(ev.evaluate(instances).ok());
  std::vector<std::vector<glm::vec3>> expected_positions;
  std::vector<std::vector<glm::mat4>> expected_worlds;
  for (uint32_t i = 0; i < instances.size(); ++i) {
    expected_positions.push_back(ev.skinned_vertices(i).positions);
    expected_worlds.push_back(ev.joint_world(i));
  }
  std::vector<gpu::Instance> other = instances;
  for (gpu::Instance& instance : other) instance.time += 0.5f;
  ASSERT_TRUE(ev.evaluate(other).ok());
  ASSERT_NE(ev.skinned_vertices(0).positions, expected_positions[0]);

  // The test's own target and pipeline: render.vert / render.frag over the output as a vertex buffer.
  const VkDevice device = ctx->device();
  const render::TargetFormat format = render::choose_target_format(*ctx);
  const render::UniqueRenderPass pass = render::make_render_pass(device, format);
  const uint32_t width = 96, height = 64;
  render::RenderTarget target = render::make_render_target(*ctx, pass.get(), format, width, height);
  const vk::UniquePipelineLayout layout = render::make_push_layout(device, sizeof(render::DrawPush));

  vk::CommandSlot slot = vk::make_command_slot(*ctx, VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT);
  VkCommandBufferBeginInfo begin{};
  begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  vk_check(vkBeginCommandBuffer(slot.cmd, &begin), "vkBeginCommandBuffer");
  const gpu::Status recorded = ev.record_frame(slot.cmd, instances);
  ASSERT_TRUE(recorded.ok()) << gpu::describe(recorded);

  // The barrier docs/library.md asks for before the outputs are read as vertex attributes.
  VkMemoryBarrier to_vertices{};
  to_vertices.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  to_vertices.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  to_vertices.dstAccessMask = VK_ACCESS_VERTEX_ATTRIBUTE_READ_BIT;
  vkCmdPipelineBarrier(slot.cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_VERTEX_INPUT_BIT, 0, 1,
                       &to_vertices, 0, nullptr, 0, nullptr);

  const gpu::OutputRange first = ev.vertex_range(0);
  ASSERT_EQ(first.count, w1.mesh.vertex_count());
  const std::array<uint32_t, 1> normals_on{1u};
  render::GraphicsPipelineDesc desc;
  desc.pass = pass.get();
  desc.layout = layout.get();
  desc.samples = format.samples;
  desc.shaders = {shaders::render_vert, shaders::render_frag};
  desc.stride = first.stride;
  desc.normal_offset = 16;
  desc.specialization = normals_on;
  const vk::UniquePipeline pipeline = render::make_graphics_pipeline(device, desc);

  render::begin_target_pass(slot.cmd, pass.get(), format, target, {});  // colour 0 0 0 0: a drawn pixel has alpha 1
  vkCmdBindPipeline(slot.cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline.get());
  const render::Camera camera{glm::vec3(1.5f, 1.0f, 6.0f), glm::vec3(1.5f, 0.8f, 0.0f), 40.0f};
  render::DrawPush push{};
  push.view_proj = render::view_projection(camera, width, height, render::DepthRange{0.1f, 50.0f});
  push.color = glm::vec4(0.8f, 0.6f, 0.4f, 1.0f);
  push.eye = glm::vec4(camera.eye, 1.0f);
  push.light_dir = glm::vec4(glm::normalize(glm::vec3(0.3f, 1.0f, 0.5f)), 0.0f);
  vkCmdPushConstants(slot.cmd, layout.get(), VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(push),
                     &push);
  for (uint32_t i = 0; i < instances.size(); ++i) {
    const gpu::OutputRange range = ev.vertex_range(i);
    const VkDeviceSize offset = range.offset;
    vkCmdBindVertexBuffers(slot.cmd, 0, 1, &range.buffer, &offset);
    vkCmdDraw(slot.cmd, range.count - range.count % 3, 1, 0, 0);
  }
  vkCmdEndRenderPass(slot.cmd);
  render::copy_picture_to_readback(slot.cmd, target);
  vk_check(vkEndCommandBuffer(slot.cmd), "vkEndCommandBuffer");

  // Before the fence the frame is not finished: no readback.
  EXPECT_THROW((void)ev.skinned_vertices(0), Error);
  EXPECT_THROW((void)ev.joint_world(0), Error);
  VkSubmitInfo submit{};
  submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &slot.cmd;
  vk_check(vkQueueSubmit(ctx->queue(), 1, &submit, slot.fence.get()), "vkQueueSubmit");
  ASSERT_EQ(vk::wait_for_fence(*ctx, slot.fence.get()), VK_SUCCESS);
  const gpu::Status finished = ev.finish_recorded_frame();
  ASSERT_TRUE(finished.ok()) << gpu::describe(finished);

  for (uint32_t i = 0; i < instances.size(); ++i) {
    EXPECT_EQ(ev.skinned_vertices(i).positions, expected_positions[i]) << "instance " << i;
    EXPECT_EQ(ev.joint_world(i), expected_worlds[i]) << "instance " << i;
  }
  EXPECT_EQ(ev.timings().instances, instances.size());
  size_t drawn = 0;
  const auto* pixels = static_cast<const uint8_t*>(target.readback.mapped());
  ASSERT_NE(pixels, nullptr);
  for (size_t p = 0; p < size_t(width) * height; ++p) drawn += pixels[4 * p + 3] == 255 ? 1 : 0;
  EXPECT_GT(drawn, size_t(width) * height / 50) << "the draw of the recorded frame's vertices covered " << drawn << " pixels";
}

TEST_F(RecordedFrameTest, MisuseIsAStatus) {
  const Character w1 = make_w1_character();
  gpu::Evaluator& ev = make_evaluator();
  const std::vector<gpu::Instance> instances = w1_instances(ev, w1);
  EXPECT_EQ(ev.finish_recorded_frame().code, gpu::StatusCode::NoRecordedFrame);
  EXPECT_EQ(ev.record_frame(VK_NULL_HANDLE, instances).code, gpu::StatusCode::NullCommandBuffer);
  // A bad table is refused at record time, before anything is recorded.
  std::vector<gpu::Instance> bad = instances;
  bad[1].clip = ClipId(77);
  vk::CommandSlot slot = vk::make_command_slot(*ctx, VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT);
  VkCommandBufferBeginInfo begin{};
  begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  vk_check(vkBeginCommandBuffer(slot.cmd, &begin), "vkBeginCommandBuffer");
  const gpu::Status s = ev.record_frame(slot.cmd, bad);
  EXPECT_EQ(s.code, gpu::StatusCode::UnknownClip);
  EXPECT_EQ(s.instance, 1u);
  EXPECT_EQ(ev.finish_recorded_frame().code, gpu::StatusCode::NoRecordedFrame);
  vk_check(vkEndCommandBuffer(slot.cmd), "vkEndCommandBuffer");
  // evaluate() still works after a refused record.
  EXPECT_TRUE(ev.evaluate(instances).ok());
}

}  // namespace
}  // namespace vkskin
