// SPDX-License-Identifier: MIT
#version 450
// The conventional skinning kernel, kept only as the yardstick for bench's
// skin_speedup_vs_baseline (SPEC section 7): one thread per (vertex, instance), 64 threads per
// workgroup, each joint's skinning matrix as 3 vec4 rows in a storage buffer, every vertex
// attribute read with a plain storage-buffer load, linear blend, float vec4 position + vec4 normal
// out. This is the shape Godot, Wicked Engine and Unreal use; it is deliberately not tuned for
// lavapipe (see shaders/skin.comp for the production kernel).
//
// Dispatch: x covers the vertices, y the instances of one output binding (outputs above
// maxStorageBufferRange are split over several bindings by src/gpu/baseline_skinner.cpp).

layout(local_size_x = 64) in;

layout(std430, set = 0, binding = 0) readonly buffer Positions { vec4 positions[]; };
layout(std430, set = 0, binding = 1) readonly buffer Normals { vec4 normals[]; };
// influence_groups uvec4 / vec4 per vertex: 4 influences each, unused slots weight 0.
layout(std430, set = 0, binding = 2) readonly buffer InfluenceJoints { uvec4 influence_joints[]; };
layout(std430, set = 0, binding = 3) readonly buffer InfluenceWeights { vec4 influence_weights[]; };
// [instance][skin joint] 3 rows of world(joint) * inverse_bind.
layout(std430, set = 0, binding = 4) readonly buffer Palettes { vec4 palette_rows[]; };
// [instance of this binding][vertex] position (w = 1), normal (w = 0); instance_stride vec4s apart.
layout(std430, set = 0, binding = 5) writeonly buffer Skinned { vec4 skinned[]; };

layout(push_constant) uniform Push {
  uint vertex_count;
  uint skin_joint_count;
  uint influence_groups;
  uint has_normals;
  uint first_instance;  // of this binding, into the palettes
  uint instance_stride; // vec4s per instance in the output binding
} pc;

void main() {
  uint v = gl_GlobalInvocationID.x;
  if (v >= pc.vertex_count) return;
  uint local_instance = gl_WorkGroupID.y;
  uint palette_base = (pc.first_instance + local_instance) * pc.skin_joint_count * 3u;

  vec4 position = vec4(positions[v].xyz, 1.0);
  vec3 normal = pc.has_normals != 0u ? normals[v].xyz : vec3(0.0);
  vec3 p = vec3(0.0), n = vec3(0.0);
  for (uint g = 0u; g < pc.influence_groups; ++g) {
    uvec4 joints = influence_joints[v * pc.influence_groups + g];
    vec4 weights = influence_weights[v * pc.influence_groups + g];
    for (int s = 0; s < 4; ++s) {
      uint m = palette_base + joints[s] * 3u;
      vec4 r0 = palette_rows[m], r1 = palette_rows[m + 1u], r2 = palette_rows[m + 2u];
      float w = weights[s];
      p += w * vec3(dot(r0, position), dot(r1, position), dot(r2, position));
      // SPEC section 3 blends per-joint normal matrices inverse(J)^T. Its rows are the cross
      // products of J's rows over det(J), so the same three loads serve positions and normals.
      vec3 c0 = cross(r1.xyz, r2.xyz), c1 = cross(r2.xyz, r0.xyz), c2 = cross(r0.xyz, r1.xyz);
      float det = dot(r0.xyz, c0);
      float scale = w == 0.0 ? 0.0 : w / det;  // padding slots may name a singular joint
      n += scale * vec3(dot(c0, normal), dot(c1, normal), dot(c2, normal));
    }
  }
  uint o = local_instance * pc.instance_stride + v * 2u;
  skinned[o] = vec4(p, 1.0);
  float len = length(n);
  skinned[o + 1u] = vec4(len > 0.0 ? n / len : vec3(0.0), 0.0);
}
