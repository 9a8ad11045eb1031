// SPDX-License-Identifier: MIT
// Cameras for snapshots (no Vulkan): a look-at camera with a vertical field of view, the default
// framing of a bounding box, and the view-projection matrix the render shaders use (Vulkan clip
// space: depth 0..1, +y down, so that image row 0 is the top of the picture).
#pragma once

#include <glm/glm.hpp>

#include <cstdint>

namespace vkskin::render {

struct Bounds {
  glm::vec3 min{0.0f};
  glm::vec3 max{0.0f};
  glm::vec3 center() const { return 0.5f * (min + max); }
  float radius() const { return 0.5f * glm::length(max - min); }  // half the diagonal
};

struct Camera {
  glm::vec3 eye{0.0f, 0.0f, 1.0f};
  glm::vec3 target{0.0f};
  float fov_y_deg = 40.0f;
};

/// Throws vkskin::Error("camera", ...) when eye equals target, a coordinate is not finite, or the
/// field of view is outside (0, 180) degrees.
void validate_camera(const Camera& camera);

/// validate_camera, and the camera against what it shows: throws Error("camera", ...) when the
/// eye-to-target distance is below 1e-6 of the scene's size (the diagonal of `scene`; float32
/// cannot give such a view a direction: 0,0,1e-30 -> 0,0,0 underflows to NaN) or when the view
/// matrix is not finite.
void validate_view(const Camera& camera, const Bounds& scene);

/// The default camera: looks at the box's centre from the front-right and a little above (the
/// glTF front is +Z), from the nearest point on that ray where all 8 corners of the box are inside
/// the field of view with a 4% margin (so every agent inside the box is in the picture).
Camera frame_bounds(const Bounds& bounds, uint32_t width, uint32_t height, float fov_y_deg = 40.0f);

/// Near and far planes that hold `bounds` seen from `eye` (the ground needs none: grid.frag writes
/// its depth, clamped to the range).
struct DepthRange {
  float near_plane = 0.01f;
  float far_plane = 100.0f;
};
DepthRange depth_range(const Camera& camera, const Bounds& bounds);

/// Projection * view for Vulkan clip space (right-handed view, depth 0..1, y flipped). The up
/// vector is +Y, or +Z when the view direction is (nearly) vertical.
glm::mat4 view_projection(const Camera& camera, uint32_t width, uint32_t height, const DepthRange& depth);

/// The view ray through a point of the picture, as the ground shader makes it: forward + x * dx +
/// y * dy for normalized device coordinates x (right) and y (down) in [-1, 1], with length 1 along
/// the unit view direction `forward` (so eye + d * ray lies at view depth d). Same basis as
/// view_projection.
struct ViewRays {
  glm::vec3 forward{0.0f, 0.0f, -1.0f};
  glm::vec3 dx{1.0f, 0.0f, 0.0f};
  glm::vec3 dy{0.0f, -1.0f, 0.0f};
};
ViewRays view_rays(const Camera& camera, uint32_t width, uint32_t height);

/// Pixel position (x right, y down, pixel centres at +0.5) of a world point; w <= 0 means behind.
glm::vec3 project_to_pixel(const glm::mat4& view_proj, uint32_t width, uint32_t height, const glm::vec3& p);

}  // namespace vkskin::render
