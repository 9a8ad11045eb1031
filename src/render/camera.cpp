// SPDX-License-Identifier: MIT
#include "vkskin/render/camera.hpp"

#include "vkskin/model/error.hpp"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace vkskin::render {

namespace {
bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

bool finite(const glm::mat4& m) {
  for (int c = 0; c < 4; ++c) {
    if (!finite(glm::vec3(m[c])) || !std::isfinite(m[c][3])) return false;
  }
  return true;
}

// lookAtRH's up vector: +Y, or -Z when the view direction is (nearly) vertical.
glm::vec3 up_for(const glm::vec3& forward) {
  return std::abs(forward.y) > 0.999f ? glm::vec3(0.0f, 0.0f, -1.0f) : glm::vec3(0.0f, 1.0f, 0.0f);
}

std::string number(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", x);
  return text;
}
}  // namespace

void validate_camera(const Camera& camera) {
  if (!finite(camera.eye) || !finite(camera.target)) throw Error("camera", "eye and target must be finite");
  if (camera.eye == camera.target) throw Error("camera", "the eye is at the target point (no view direction)");
  if (!(camera.fov_y_deg > 0.0f && camera.fov_y_deg < 180.0f)) {
    throw Error("camera", "fov_y must be between 0 and 180 degrees");
  }
}

void validate_view(const Camera& camera, const Bounds& scene) {
  validate_camera(camera);
  const double distance = glm::length(glm::dvec3(camera.eye) - glm::dvec3(camera.target));
  const double size = glm::length(glm::dvec3(scene.max) - glm::dvec3(scene.min));
  if (!(distance >= 1e-6 * size)) {
    throw Error("camera", "the eye is " + number(distance) + " from the target, less than 1e-6 of the scene's size " +
                              number(size) + " (no usable view direction)");
  }
  const glm::vec3 forward = glm::normalize(camera.target - camera.eye);
  if (!finite(glm::lookAtRH(camera.eye, camera.target, up_for(forward)))) {
    throw Error("camera", "the view matrix is not finite (eye and target too close or too far for float32)");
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
  // Never inside the box's sphere (the near plane needs some distance).
  distance = std::max(distance, 1.05 * double(radius));
  camera.eye = camera.target + glm::vec3(dir * distance);
  return camera;
}

DepthRange depth_range(const Camera& camera, const Bounds& bounds) {
  const float farthest = glm::length(bounds.center() - camera.eye) + bounds.radius();
  DepthRange depth;
  depth.far_plane = std::max(farthest * 1.01f, 1e-3f);
  // A fixed ratio keeps the eye's surroundings visible wherever the eye is (inside the box too);
  // 1e-4 of the far plane is resolved well by a 32-bit float depth buffer.
  depth.near_plane = depth.far_plane * 1e-4f;
  return depth;
}

glm::mat4 view_projection(const Camera& camera, uint32_t width, uint32_t height, const DepthRange& depth) {
  const glm::mat4 view = glm::lookAtRH(camera.eye, camera.target, up_for(glm::normalize(camera.target - camera.eye)));
  glm::mat4 proj = glm::perspectiveRH_ZO(glm::radians(camera.fov_y_deg), float(width) / float(height),
                                         depth.near_plane, depth.far_plane);
  proj[1][1] = -proj[1][1];  // Vulkan's framebuffer y points down
  return proj * view;
}

ViewRays view_rays(const Camera& camera, uint32_t width, uint32_t height) {
  // lookAtRH's basis in double: right s = normalize(f x up), up u = s x f; a point at view depth 1
  // and device (x, y) lies at f + x aspect tan(fov/2) s - y tan(fov/2) u (y points down).
  const glm::dvec3 f = glm::normalize(glm::dvec3(camera.target) - glm::dvec3(camera.eye));
  const glm::dvec3 s = glm::normalize(glm::cross(f, glm::dvec3(up_for(glm::normalize(camera.target - camera.eye)))));
  const glm::dvec3 u = glm::cross(s, f);
  const double tan_y = std::tan(glm::radians(double(camera.fov_y_deg)) * 0.5);
  const double tan_x = tan_y * double(width) / double(height);
  return {glm::vec3(f), glm::vec3(s * tan_x), glm::vec3(-u * tan_y)};
}

glm::vec3 project_to_pixel(const glm::mat4& view_proj, uint32_t width, uint32_t height, const glm::vec3& p) {
  const glm::vec4 clip = view_proj * glm::vec4(p, 1.0f);
  const glm::vec2 ndc = glm::vec2(clip) / clip.w;
  return glm::vec3((ndc.x * 0.5f + 0.5f) * float(width), (ndc.y * 0.5f + 0.5f) * float(height), clip.w);
}

}  // namespace vkskin::render
