// SPDX-License-Identifier: MIT
// Headless pictures of skinned results (SPEC 11): a Vulkan graphics pipeline on the evaluator's
// device draws N instances, each a mesh's index buffer over skinned vertices that stay where the
// evaluator wrote them (gpu::Evaluator::vertex_range, bound as a vertex buffer: no readback), into
// an offscreen colour + depth target (4x MSAA where the device has it), with one directional light
// plus ambient and a procedural ground grid on y = 0 fixed in the world (it depends on the camera
// alone); the picture is read back as 8-bit RGBA, row 0 at the top. Same input, same bytes on one
// device (no time- or order-dependent state).
//
// Errors: bad requests throw vkskin::Error (item "snapshot" / "camera" / "instance K"), Vulkan
// failures VulkanError. Not a per-frame path of the evaluator: render() allocates.
#pragma once

#include "vkskin/gpu/evaluator.hpp"
#include "vkskin/model/mesh.hpp"
#include "vkskin/render/camera.hpp"
#include "vkskin/vk/context.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace vkskin::render {

/// One thing to draw: a mesh added to the Renderer (its indices) over skinned vertices in the
/// evaluator's output layout (vec4 position, then vec4 normal when the mesh has normals, then
/// vec4 tangent; `stride` bytes per vertex), e.g. Evaluator::vertex_range(i) of the last frame or
/// any buffer created with VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT in
/// that layout. The buffer must not change until render() returns.
struct DrawItem {
  uint32_t mesh = 0;
  gpu::OutputRange vertices;
  bool has_normals = true;  ///< false: flat shading from screen-space derivatives
  glm::vec3 color{0.80f, 0.62f, 0.45f};  ///< linear RGB
};

/// Job-style request (validate() throws; render() calls it).
struct SnapshotRequest {
  uint32_t width = 1280;
  uint32_t height = 720;
  std::optional<Camera> camera;  ///< none: frame_bounds of every item's skinned vertices
  float fov_y_deg = 40.0f;       ///< of the default camera
  std::span<const DrawItem> items;
  bool grid = true;
  glm::vec3 light_direction = glm::normalize(glm::vec3(-0.4f, 0.9f, 0.6f));  ///< towards the light
  glm::vec3 background{0.80f, 0.84f, 0.90f};                                   ///< linear RGB

  void validate(const vk::Context& ctx, size_t mesh_count) const;
};

struct Picture {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> rgba;  ///< width * height * 4 bytes, row 0 = top
  Camera camera;              ///< the camera used
  Bounds bounds;              ///< of the items' skinned vertices (device-side reduction)
  glm::mat4 view_proj{1.0f};  ///< what the vertex shader used (project_to_pixel maps with it)
  double gpu_ms = 0.0;        ///< host wall time of the two submits (bounds, draw + copy)
};

class Renderer {
 public:
  /// Throws Error when the context's queue cannot draw (no graphics bit on its family).
  explicit Renderer(vk::Context& ctx);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// Uploads the mesh's triangle list once (or remembers its vertex count when it has none).
  uint32_t add_mesh(const SkinnedMesh& mesh);
  size_t mesh_count() const;

  Picture render(const SnapshotRequest& request);

  uint32_t samples() const;  ///< MSAA sample count in use (4 where supported, else 1)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A colour per agent for crowd pictures (linear RGB): hues 0.618 turns apart (the golden ratio
/// spreads any number of them), saturation 0.55, value 0.85. Same index, same colour.
glm::vec3 agent_color(uint32_t index);

/// Largest width and height the device renders to (maxImageDimension2D and maxFramebuffer*).
glm::uvec2 max_picture_size(const vk::Context& ctx);

}  // namespace vkskin::render
