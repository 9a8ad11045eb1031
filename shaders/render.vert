// SPDX-License-Identifier: MIT
#version 450
// Skinned vertices straight from the evaluator's output buffer, bound as a vertex buffer at the
// instance's vertex_range() offset with its stride: vec4 position, then vec4 normal when the mesh
// has normals (HAS_NORMALS = 0: location 1 aliases the position and is ignored).
layout(constant_id = 0) const uint HAS_NORMALS = 1;

layout(location = 0) in vec4 in_position;
layout(location = 1) in vec4 in_normal;

layout(push_constant) uniform DrawPush {
  mat4 view_proj;
  vec4 color;      // base colour, linear RGB
  vec4 eye;        // camera position (xyz)
  vec4 light_dir;  // direction towards the light (xyz, unit)
} pc;

layout(location = 0) out vec3 world_position;
layout(location = 1) out vec3 world_normal;

void main() {
  world_position = in_position.xyz;
  world_normal = HAS_NORMALS != 0 ? in_normal.xyz : vec3(0.0);
  gl_Position = pc.view_proj * vec4(in_position.xyz, 1.0);
}
