// SPDX-License-Identifier: MIT
#include "vkskin/render/renderer.hpp"

#include "render/graphics.hpp"
#include "render/targets.hpp"
#include "shaders/embedded.hpp"
#include "vkskin/vk/commands.hpp"
#include "vkskin/vk/error.hpp"
#include "vkskin/vk/pipeline.hpp"

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <string>

namespace vkskin::render {

namespace {

// Mirrors grid.glsl's GridPush (DrawPush is in render/graphics.hpp).
struct GridPush {
  glm::vec4 eye;
  glm::vec4 forward;
  glm::vec4 ray_dx, ray_dy;
  glm::vec4 depth;
  glm::vec4 ground;
  glm::vec4 background;
};
struct BoundsPush {
  uint32_t first, stride, count, base;
};
static_assert(sizeof(DrawPush) == 112 && sizeof(GridPush) == 112 && sizeof(BoundsPush) == 16);

constexpr uint32_t kBoundsGroup = 64;  // render_bounds.comp local_size_x

struct MeshRecord {
  vk::Buffer indices;  // empty when the mesh has none
  uint32_t index_count = 0;
  uint32_t vertex_count = 0;
};

// The inverse of render_bounds.comp's ordered().
float unordered(uint32_t u) {
  return std::bit_cast<float>((u & 0x80000000u) != 0 ? (u & 0x7fffffffu) : ~u);
}

// render.glsl's linear_to_srgb, for the clear colour (the shaders write encoded values).
float linear_to_srgb(float c) {
  c = std::clamp(c, 0.0f, 1.0f);
  return c < 0.0031308f ? c * 12.92f : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

}  // namespace

glm::vec3 agent_color(uint32_t index) {
  const double hue = std::fmod(0.1 + 0.6180339887498949 * double(index), 1.0) * 6.0;
  const double s = 0.55, v = 0.85;
  const int sector = int(hue);
  const double f = hue - sector;
  const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  const glm::dvec3 rgb = sector == 0 ? glm::dvec3(v, t, p) : sector == 1 ? glm::dvec3(q, v, p) : sector == 2 ? glm::dvec3(p, v, t)
                       : sector == 3 ? glm::dvec3(p, q, v) : sector == 4 ? glm::dvec3(t, p, v) : glm::dvec3(v, p, q);
  return glm::vec3(rgb * rgb);  // the HSV value was meant in sRGB; roughly linear (gamma 2)
}

glm::uvec2 max_picture_size(const vk::Context& ctx) {
  const VkPhysicalDeviceLimits& l = ctx.properties().limits;
  return {std::min(l.maxImageDimension2D, l.maxFramebufferWidth), std::min(l.maxImageDimension2D, l.maxFramebufferHeight)};
}

void SnapshotRequest::validate(const vk::Context& ctx, size_t mesh_count) const {
  const glm::uvec2 limit = max_picture_size(ctx);
  if (width == 0 || height == 0 || width > limit.x || height > limit.y) {
    throw Error("snapshot", "size " + std::to_string(width) + "x" + std::to_string(height) +
                                " is outside 1x1.." + std::to_string(limit.x) + "x" + std::to_string(limit.y) +
                                " (the device's image limits)", ErrorCode::Limit);
  }
  // Colour and depth per sample, the resolved picture and its host copy: at most half the
  // device-local heap, so a large --size is an error, not an allocation the system cannot back.
  const uint64_t pixel_bytes = 4 * 4 + 4 * 4 + 4 + 4;
  const uint64_t needed = uint64_t(width) * height * pixel_bytes;
  if (needed > ctx.device_local_heap_size() / 2) {
    throw Error("snapshot", "size " + std::to_string(width) + "x" + std::to_string(height) + " needs " +
                                std::to_string(needed >> 20) + " MiB, more than half the device's memory");
  }
  if (camera) validate_camera(*camera);
  if (!(fov_y_deg > 0.0f && fov_y_deg < 180.0f)) throw Error("snapshot", "fov_y must be between 0 and 180 degrees");
  if (!finite(light_direction) || glm::length(light_direction) < 1e-6f) throw Error("snapshot", "bad light direction");
  if (items.empty()) throw Error("snapshot", "nothing to draw (no skinned mesh)");
  for (size_t i = 0; i < items.size(); ++i) {
    const DrawItem& d = items[i];
    const std::string item = "snapshot: instance " + std::to_string(i);
    if (d.mesh >= mesh_count) throw Error(item, "unknown mesh " + std::to_string(d.mesh));
    const gpu::OutputRange& v = d.vertices;
    if (v.buffer == VK_NULL_HANDLE || v.count == 0) throw Error(item, "has no skinned vertices");
    const uint32_t needed = d.has_normals ? 32u : 16u;
    if (v.stride < needed || v.stride % 16 != 0 || v.offset % 16 != 0 || v.size < uint64_t(v.stride) * v.count) {
      throw Error(item, "vertex range (offset " + std::to_string(v.offset) + ", stride " + std::to_string(v.stride) +
                            ") is not in the evaluator's output layout");
    }
  }
}

struct Renderer::Impl {
  vk::Context& ctx;
  TargetFormat format;
  UniqueRenderPass pass;
  vk::UniquePipelineLayout draw_layout, grid_layout;
  vk::UniquePipeline grid_pipeline;
  struct DrawPipeline {
    uint32_t stride = 0;
    bool normals = false;
    vk::UniquePipeline pipeline;
  };
  std::vector<DrawPipeline> draw_pipelines;
  vk::ComputeLayout bounds_layout;
  vk::UniquePipeline bounds_pipeline;
  vk::Buffer bounds_buffer;
  std::vector<MeshRecord> meshes;
  RenderTarget target;
  vk::CommandSlot slot;

  explicit Impl(vk::Context& c) : ctx(c) {}

  VkPipeline draw_pipeline(uint32_t stride, bool normals) {
    for (const DrawPipeline& p : draw_pipelines) {
      if (p.stride == stride && p.normals == normals) return p.pipeline.get();
    }
    const std::array<uint32_t, 1> spec{normals ? 1u : 0u};
    GraphicsPipelineDesc desc;
    desc.pass = pass.get();
    desc.layout = draw_layout.get();
    desc.samples = format.samples;
    desc.shaders = {shaders::render_vert, shaders::render_frag};
    desc.stride = stride;
    desc.normal_offset = normals ? 16 : 0;
    desc.specialization = spec;
    draw_pipelines.push_back({stride, normals, make_graphics_pipeline(ctx.device(), desc)});
    return draw_pipelines.back().pipeline.get();
  }

  void begin() {
    vk_check(vkResetCommandBuffer(slot.cmd, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo bi{};
    bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vk_check(vkBeginCommandBuffer(slot.cmd, &bi), "vkBeginCommandBuffer");
  }

  void submit_and_wait() {
    vk_check(vkEndCommandBuffer(slot.cmd), "vkEndCommandBuffer");
    VkSubmitInfo si{};
    si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    si.commandBufferCount = 1;
    si.pCommandBuffers = &slot.cmd;
    const VkFence fence = slot.fence.get();
    vk_check(vkResetFences(ctx.device(), 1, &fence), "vkResetFences");
    vk_check(vkQueueSubmit(ctx.queue(), 1, &si, fence), "vkQueueSubmit");
    const VkResult r = vk::wait_for_fence(ctx, fence);
    if (r == VK_TIMEOUT) throw VulkanError("snapshot", r, "the picture took longer than the fence timeout");
    vk_check(r, "vkWaitForFences");
  }

  // The evaluator's skinning writes (an earlier submit on this queue) before vertex and shader reads.
  void barrier_after_evaluator() {
    VkMemoryBarrier mb{};
    mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
    mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT | VK_ACCESS_HOST_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_VERTEX_ATTRIBUTE_READ_BIT | VK_ACCESS_INDEX_READ_BIT;
    vkCmdPipelineBarrier(slot.cmd,
                         VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_HOST_BIT,
                         VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_VERTEX_INPUT_BIT, 0, 1, &mb, 0,
                         nullptr, 0, nullptr);
  }

  Bounds compute_bounds(std::span<const DrawItem> items);
  void draw(const SnapshotRequest& request, const glm::mat4& view_proj, const Camera& camera, const DepthRange& depth);
};

Bounds Renderer::Impl::compute_bounds(std::span<const DrawItem> items) {
  auto* words = static_cast<uint32_t*>(bounds_buffer.mapped());
  for (int i = 0; i < 3; ++i) {
    words[i] = UINT32_MAX;
    words[3 + i] = 0;
  }
  const VkPhysicalDeviceLimits& limits = ctx.properties().limits;
  const VkDeviceSize align = std::max<VkDeviceSize>(limits.minStorageBufferOffsetAlignment, 16);
  const uint32_t max_groups = limits.maxComputeWorkGroupCount[0];

  VkDescriptorPoolSize pool_size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, uint32_t(2 * items.size())};
  VkDescriptorPoolCreateInfo pci{};
  pci.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  pci.maxSets = uint32_t(items.size());
  pci.poolSizeCount = 1;
  pci.pPoolSizes = &pool_size;
  VkDescriptorPool raw_pool = VK_NULL_HANDLE;
  vk_check(vkCreateDescriptorPool(ctx.device(), &pci, nullptr, &raw_pool), "vkCreateDescriptorPool");
  const vk::UniqueDescriptorPool pool(ctx.device(), raw_pool);
  std::vector<VkDescriptorSetLayout> layouts(items.size(), bounds_layout.set_layout.get());
  std::vector<VkDescriptorSet> sets(items.size());
  VkDescriptorSetAllocateInfo ai{};
  ai.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
  ai.descriptorPool = raw_pool;
  ai.descriptorSetCount = uint32_t(items.size());
  ai.pSetLayouts = layouts.data();
  vk_check(vkAllocateDescriptorSets(ctx.device(), &ai, sets.data()), "vkAllocateDescriptorSets");

  std::vector<BoundsPush> first(items.size());
  for (size_t i = 0; i < items.size(); ++i) {
    const gpu::OutputRange& v = items[i].vertices;
    // A storage-buffer binding starts at a multiple of minStorageBufferOffsetAlignment; the rest
    // of the offset is passed as a vec4 index.
    const VkDeviceSize start = v.offset - v.offset % align;
    const VkDeviceSize range = v.offset - start + v.size;
    if (range > limits.maxStorageBufferRange) {
      throw Error("snapshot: instance " + std::to_string(i), "skinned vertices exceed one storage-buffer binding");
    }
    const VkDescriptorBufferInfo infos[2] = {{v.buffer, start, range}, {bounds_buffer.get(), 0, 6 * sizeof(uint32_t)}};
    VkWriteDescriptorSet writes[2]{};
    for (uint32_t b = 0; b < 2; ++b) {
      writes[b].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
      writes[b].dstSet = sets[i];
      writes[b].dstBinding = b;
      writes[b].descriptorCount = 1;
      writes[b].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
      writes[b].pBufferInfo = &infos[b];
    }
    vkUpdateDescriptorSets(ctx.device(), 2, writes, 0, nullptr);
    first[i] = {uint32_t((v.offset - start) / 16), v.stride / 16, v.count, 0};
  }

  begin();
  barrier_after_evaluator();
  vkCmdBindPipeline(slot.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, bounds_pipeline.get());
  for (size_t i = 0; i < items.size(); ++i) {
    vkCmdBindDescriptorSets(slot.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, bounds_layout.pipeline_layout.get(), 0, 1,
                            &sets[i], 0, nullptr);
    const uint32_t total = first[i].count;
    // Split so that no dispatch exceeds maxComputeWorkGroupCount.
    const uint64_t per_dispatch = uint64_t(max_groups) * kBoundsGroup;
    for (uint64_t base = 0; base < total; base += per_dispatch) {
      BoundsPush push = first[i];
      push.base = uint32_t(base);
      push.count = uint32_t(std::min<uint64_t>(per_dispatch, total - base));
      vkCmdPushConstants(slot.cmd, bounds_layout.pipeline_layout.get(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
      vkCmdDispatch(slot.cmd, (push.count + kBoundsGroup - 1) / kBoundsGroup, 1, 1);
    }
  }
  VkMemoryBarrier mb{};
  mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(slot.cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr,
                       0, nullptr);
  submit_and_wait();

  Bounds b;
  for (int c = 0; c < 3; ++c) {
    b.min[c] = unordered(words[c]);
    b.max[c] = unordered(words[3 + c]);
  }
  if (!finite(b.min) || !finite(b.max) || glm::any(glm::greaterThan(b.min, b.max))) {
    throw Error("snapshot", "the skinned vertices are not finite");
  }
  return b;
}

void Renderer::Impl::draw(const SnapshotRequest& request, const glm::mat4& view_proj, const Camera& camera,
                          const DepthRange& depth) {
  begin();
  barrier_after_evaluator();
  const glm::vec3 bg = request.background;
  const VkCommandBuffer cmd = slot.cmd;
  begin_target_pass(cmd, pass.get(), format, target,
                    {{linear_to_srgb(bg.r), linear_to_srgb(bg.g), linear_to_srgb(bg.b), 1.0f}});

  if (request.grid) {
    // The camera alone: the ground is fixed in the world (SPEC 11).
    const ViewRays rays = view_rays(camera, target.width, target.height);
    GridPush gp{};
    gp.eye = glm::vec4(camera.eye, 1.0f);
    gp.forward = glm::vec4(rays.forward, 0.0f);
    gp.ray_dx = glm::vec4(rays.dx, 0.0f);
    gp.ray_dy = glm::vec4(rays.dy, 0.0f);
    gp.depth = glm::vec4(depth.far_plane / (depth.far_plane - depth.near_plane), depth.near_plane, 0.0f, 0.0f);
    gp.ground = glm::vec4(0.62f, 0.64f, 0.66f, 1.0f);
    gp.background = glm::vec4(bg, 1.0f);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, grid_pipeline.get());
    vkCmdPushConstants(cmd, grid_layout.get(), VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(gp), &gp);
    vkCmdDraw(cmd, 3, 1, 0, 0);
  }

  DrawPush dp{};
  dp.view_proj = view_proj;
  dp.eye = glm::vec4(camera.eye, 1.0f);
  dp.light_dir = glm::vec4(glm::normalize(request.light_direction), 0.0f);
  for (const DrawItem& item : request.items) {
    const MeshRecord& mesh = meshes[item.mesh];
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, draw_pipeline(item.vertices.stride, item.has_normals));
    dp.color = glm::vec4(item.color, 1.0f);
    vkCmdPushConstants(cmd, draw_layout.get(), VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(dp), &dp);
    const VkDeviceSize offset = item.vertices.offset;
    vkCmdBindVertexBuffers(cmd, 0, 1, &item.vertices.buffer, &offset);
    if (mesh.index_count > 0) {
      vkCmdBindIndexBuffer(cmd, mesh.indices.get(), 0, VK_INDEX_TYPE_UINT32);
      vkCmdDrawIndexed(cmd, mesh.index_count, 1, 0, 0, 0);
    } else {
      vkCmdDraw(cmd, mesh.vertex_count - mesh.vertex_count % 3, 1, 0, 0);
    }
  }
  vkCmdEndRenderPass(cmd);
  copy_picture_to_readback(cmd, target);
  submit_and_wait();
}

Renderer::Renderer(vk::Context& ctx) : impl_(std::make_unique<Impl>(ctx)) {
  Impl& m = *impl_;
  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(ctx.physical_device(), &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(ctx.physical_device(), &count, families.data());
  if (ctx.queue_family() >= count || !(families[ctx.queue_family()].queueFlags & VK_QUEUE_GRAPHICS_BIT)) {
    throw Error("snapshot", "the Vulkan queue (family " + std::to_string(ctx.queue_family()) +
                                ") cannot draw: it has no graphics support");
  }
  const VkDevice device = ctx.device();
  m.format = choose_target_format(ctx);
  m.pass = make_render_pass(device, m.format);
  m.draw_layout = make_push_layout(device, sizeof(DrawPush));
  m.grid_layout = make_push_layout(device, sizeof(GridPush));
  GraphicsPipelineDesc grid;
  grid.pass = m.pass.get();
  grid.layout = m.grid_layout.get();
  grid.samples = m.format.samples;
  grid.shaders = {shaders::grid_vert, shaders::grid_frag};
  m.grid_pipeline = make_graphics_pipeline(device, grid);

  std::array<VkDescriptorSetLayoutBinding, 2> bindings{};
  for (uint32_t b = 0; b < 2; ++b) {
    bindings[b].binding = b;
    bindings[b].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    bindings[b].descriptorCount = 1;
    bindings[b].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
  }
  m.bounds_layout = vk::make_compute_layout(device, bindings, sizeof(BoundsPush));
  m.bounds_pipeline = vk::make_compute_pipeline(device, m.bounds_layout.pipeline_layout.get(), shaders::render_bounds);
  m.bounds_buffer = vk::Buffer(ctx, 6 * sizeof(uint32_t), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostMapped);
  m.slot = vk::make_command_slot(ctx, VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT);
}

Renderer::~Renderer() = default;

uint32_t Renderer::add_mesh(const SkinnedMesh& mesh) {
  Impl& m = *impl_;
  MeshRecord rec;
  rec.vertex_count = uint32_t(mesh.vertex_count());
  const std::string item = "snapshot: mesh " + std::to_string(m.meshes.size());
  for (uint32_t index : mesh.indices) {
    if (index >= rec.vertex_count) throw Error(item, "index " + std::to_string(index) + " out of range");
  }
  // Whole triangles only (a trailing partial triangle is not drawn, as the glTF rule says).
  rec.index_count = uint32_t(mesh.indices.size() - mesh.indices.size() % 3);
  if (rec.index_count > 0) {
    rec.indices = vk::Buffer(m.ctx, rec.index_count * sizeof(uint32_t), VK_BUFFER_USAGE_INDEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                             vk::MemoryUse::DeviceLocal);
    vk::upload(m.ctx, rec.indices, 0, mesh.indices.data(), rec.index_count * sizeof(uint32_t));
  }
  m.meshes.push_back(std::move(rec));
  return uint32_t(m.meshes.size() - 1);
}

size_t Renderer::mesh_count() const { return impl_->meshes.size(); }
uint32_t Renderer::samples() const { return uint32_t(impl_->format.samples); }

Picture Renderer::render(const SnapshotRequest& request) {
  Impl& m = *impl_;
  request.validate(m.ctx, m.meshes.size());
  for (size_t i = 0; i < request.items.size(); ++i) {
    if (request.items[i].vertices.count != m.meshes[request.items[i].mesh].vertex_count) {
      throw Error("snapshot: instance " + std::to_string(i), "vertex count differs from its mesh's");
    }
  }
  const auto start = std::chrono::steady_clock::now();
  Picture out;
  out.width = request.width;
  out.height = request.height;
  out.bounds = m.compute_bounds(request.items);
  out.camera = request.camera ? *request.camera : frame_bounds(out.bounds, request.width, request.height, request.fov_y_deg);
  validate_view(out.camera, out.bounds);
  const DepthRange depth = depth_range(out.camera, out.bounds);
  out.view_proj = view_projection(out.camera, request.width, request.height, depth);
  for (int c = 0; c < 4; ++c) {
    if (!finite(glm::vec3(out.view_proj[c])) || !std::isfinite(out.view_proj[c][3])) {
      throw Error("camera", "the view-projection matrix is not finite (the scene is too far or too large for float32)");
    }
  }
  if (m.target.width != request.width || m.target.height != request.height) {
    m.target = RenderTarget{};
    m.target = make_render_target(m.ctx, m.pass.get(), m.format, request.width, request.height);
  }
  m.draw(request, out.view_proj, out.camera, depth);
  out.rgba.resize(size_t(request.width) * request.height * 4);
  std::memcpy(out.rgba.data(), m.target.readback.mapped(), out.rgba.size());
  out.gpu_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace vkskin::render
