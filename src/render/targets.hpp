// SPDX-License-Identifier: MIT
// The offscreen target of a snapshot: multisampled colour + depth images, the single-sample
// colour image they resolve into, the render pass and framebuffer over them, and the host-mapped
// buffer the picture is copied to. Internal to src/render.
#pragma once

#include "vkskin/vk/buffer.hpp"
#include "vkskin/vk/context.hpp"
#include "vkskin/vk/handles.hpp"

#include <cstdint>

namespace vkskin::render {

using UniqueImage = vk::DeviceHandle<VkImage, vkDestroyImage>;
using UniqueImageView = vk::DeviceHandle<VkImageView, vkDestroyImageView>;
using UniqueRenderPass = vk::DeviceHandle<VkRenderPass, vkDestroyRenderPass>;
using UniqueFramebuffer = vk::DeviceHandle<VkFramebuffer, vkDestroyFramebuffer>;

constexpr VkFormat kColorFormat = VK_FORMAT_R8G8B8A8_UNORM;

// What the device offers for the target, chosen once.
struct TargetFormat {
  VkFormat depth = VK_FORMAT_UNDEFINED;
  VkSampleCountFlagBits samples = VK_SAMPLE_COUNT_1_BIT;
};
TargetFormat choose_target_format(const vk::Context& ctx);

// Colour (and, with MSAA, resolve) + depth; the last colour attachment ends in
// TRANSFER_SRC_OPTIMAL for the copy to the readback buffer.
UniqueRenderPass make_render_pass(VkDevice device, const TargetFormat& format);

struct OwnedImage {
  UniqueImage image;
  vk::UniqueMemory memory;
  UniqueImageView view;
};

struct RenderTarget {
  uint32_t width = 0, height = 0;
  OwnedImage color;    // multisampled when samples > 1
  OwnedImage depth;
  OwnedImage resolve;  // the single-sample picture (only with samples > 1)
  UniqueFramebuffer framebuffer;
  vk::Buffer readback;  // width * height * 4 bytes, host-mapped
  VkImage picture() const { return resolve.image ? resolve.image.get() : color.image.get(); }
};

RenderTarget make_render_target(vk::Context& ctx, VkRenderPass pass, const TargetFormat& format, uint32_t width,
                                uint32_t height);

// Begins `pass` on the whole target (colour cleared to `clear`, depth to 1) with the viewport and
// scissor set to it (the pipelines' dynamic state).
void begin_target_pass(VkCommandBuffer cmd, VkRenderPass pass, const TargetFormat& format, const RenderTarget& target,
                       const VkClearColorValue& clear);
// After the pass: copies the picture into target.readback and makes it visible to the host.
void copy_picture_to_readback(VkCommandBuffer cmd, const RenderTarget& target);

}  // namespace vkskin::render
