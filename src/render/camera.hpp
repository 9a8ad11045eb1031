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

// Throws vkskin::Error("camera", ...) when eye equals target, a coordinate is not finite, or the
// field of view is outside (0, 180) degrees.
void validate_camera(const Camera& camera);

// The default camera: looks at the box's centre from the front-right and a little above (the
// glTF front is +Z), from the nearest point on that ray where all 8 corners of the box are inside
// the field of view with a 4% margin (so every agent inside the box is in the picture).
Camera frame_bounds(const Bounds& bounds, uint32_t width, uint32_t height, float fov_y_deg = 40.0f);

// Near and far planes that hold `bounds` and the ground square (half side `ground_half`, centred
// under the box) seen from `eye`.
struct DepthRange {
  float near_plane = 0.01f;
  float far_plane = 100.0f;
};
DepthRange depth_range(const Camera& camera, const Bounds& bounds, float ground_half);

// Projection * view for Vulkan clip space (right-handed view, depth 0..1, y flipped). The up
// vector is +Y, or +Z when the view direction is (nearly) vertical.
glm::mat4 view_projection(const Camera& camera, uint32_t width, uint32_t height, const DepthRange& depth);

// Pixel position (x right, y down, pixel centres at +0.5) of a world point; w <= 0 means behind.
glm::vec3 project_to_pixel(const glm::mat4& view_proj, uint32_t width, uint32_t height, const glm::vec3& p);

}  // namespace vkskin::render
