// SPDX-License-Identifier: MIT
#version 450
#extension GL_GOOGLE_include_directive : require
#include "render.glsl"

layout(constant_id = 0) const uint HAS_NORMALS = 1;

layout(push_constant) uniform DrawPush {
  mat4 view_proj;
  vec4 color;
  vec4 eye;
  vec4 light_dir;
} pc;

layout(location = 0) in vec3 world_position;
layout(location = 1) in vec3 world_normal;
layout(location = 0) out vec4 out_color;

void main() {
  // Without normals (or where the blended normal vanished): the face normal from the screen-space
  // derivatives of the position.
  vec3 n = HAS_NORMALS != 0 ? world_normal : vec3(0.0);
  if (dot(n, n) < 1e-12) n = cross(dFdx(world_position), dFdy(world_position));
  if (dot(n, n) < 1e-30) n = vec3(0.0, 1.0, 0.0);
  n = normalize(n);
  // Two-sided: the side facing the camera is lit (skins are often open meshes).
  if (dot(n, pc.eye.xyz - world_position) < 0.0) n = -n;
  const float lambert = max(dot(n, pc.light_dir.xyz), 0.0);
  out_color = vec4(linear_to_srgb(pc.color.rgb * (AMBIENT + DIFFUSE * lambert)), 1.0);
}
