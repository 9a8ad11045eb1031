#include "render/camera.hpp"

#include "model/error.hpp"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace vkskin::render {

namespace {
bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
}  // namespace

void validate_camera(const Camera& camera) {
  if (!finite(camera.eye) || !finite(camera.target)) throw Error("camera", "eye and target must be finite");
  if (camera.eye == camera.target) throw Error("camera", "the eye is at the target point (no view direction)");
  if (!(camera.fov_y_deg > 0.0f && camera.fov_y_deg < 180.0f)) {
    throw Error("camera", "fov_y must be between 0 and 180 degrees");
  }
}

Camera frame_bounds(const Bounds& bounds, uint32_t width, uint32_t height, float fov_y_deg) {
  Camera camera;
  camera.fov_y_deg = fov_y_deg;
  camera.target = bounds.center();
  const float radius = std::max(bounds.radius(), 1e-3f);
  const double tan_y = std::tan(glm::radians(double(fov_y_deg)) * 0.5);
  const double tan_x = tan_y * double(width) / double(height);
  const glm::dvec3 dir = glm::normalize(glm::dvec3(0.55, 0.35, 1.0));  // from the target to the eye
  const glm::dvec3 right = glm::normalize(glm::cross(glm::dvec3(0, 1, 0), dir));
  const glm::dvec3 up = glm::cross(dir, right);
  // The nearest eye on the ray from which all 8 corners lie inside the frustum: a corner at
  // offset o from the centre sits at depth d - o.dir and must have |o.right| <= tan_x * depth and
  // |o.up| <= tan_y * depth. 4% margin on each side.
  double distance = 0.0;
  for (int i = 0; i < 8; ++i) {
    const glm::dvec3 corner((i & 1) ? bounds.max.x : bounds.min.x, (i & 2) ? bounds.max.y : bounds.min.y,
                            (i & 4) ? bounds.max.z : bounds.min.z);
    const glm::dvec3 o = corner - glm::dvec3(camera.target);
    const double along = glm::dot(o, dir);
    distance = std::max(distance, along + std::abs(glm::dot(o, right)) / (0.92 * tan_x));
    distance = std::max(distance, along + std::abs(glm::dot(o, up)) / (0.92 * tan_y));
  }
  // Never inside the box's sphere (the near plane and the grid's fade need some distance).
  distance = std::max(distance, 1.05 * double(radius));
  camera.eye = camera.target + glm::vec3(dir * distance);
  return camera;
}

DepthRange depth_range(const Camera& camera, const Bounds& bounds, float ground_half) {
  const glm::vec3 c = bounds.center();
  float farthest = glm::length(c - camera.eye) + bounds.radius();
  for (int i = 0; i < 4; ++i) {
    const glm::vec3 corner(c.x + ((i & 1) ? ground_half : -ground_half), 0.0f,
                           c.z + ((i & 2) ? ground_half : -ground_half));
    farthest = std::max(farthest, glm::length(corner - camera.eye));
  }
  DepthRange depth;
  depth.far_plane = std::max(farthest * 1.01f, 1e-3f);
  // A fixed ratio keeps the eye's surroundings visible wherever the eye is (inside the box too);
  // 1e-4 of the far plane is resolved well by a 32-bit float depth buffer.
  depth.near_plane = depth.far_plane * 1e-4f;
  return depth;
}

glm::mat4 view_projection(const Camera& camera, uint32_t width, uint32_t height, const DepthRange& depth) {
  const glm::vec3 forward = glm::normalize(camera.target - camera.eye);
  const glm::vec3 up = std::abs(forward.y) > 0.999f ? glm::vec3(0.0f, 0.0f, -1.0f) : glm::vec3(0.0f, 1.0f, 0.0f);
  const glm::mat4 view = glm::lookAtRH(camera.eye, camera.target, up);
  glm::mat4 proj = glm::perspectiveRH_ZO(glm::radians(camera.fov_y_deg), float(width) / float(height),
                                         depth.near_plane, depth.far_plane);
  proj[1][1] = -proj[1][1];  // Vulkan's framebuffer y points down
  return proj * view;
}

glm::vec3 project_to_pixel(const glm::mat4& view_proj, uint32_t width, uint32_t height, const glm::vec3& p) {
  const glm::vec4 clip = view_proj * glm::vec4(p, 1.0f);
  const glm::vec2 ndc = glm::vec2(clip) / clip.w;
  return glm::vec3((ndc.x * 0.5f + 0.5f) * float(width), (ndc.y * 0.5f + 0.5f) * float(height), clip.w);
}

}  // namespace vkskin::render
