// SPDX-License-Identifier: MIT
#version 450
// World-space bounds of skinned vertices for the snapshot camera, on the device (the vertices are
// never read back): one thread per vertex, atomicMin/Max on floats mapped to order-preserving
// uints. Min and max do not depend on the order of the atomics, so the result is deterministic.
// No loop (SPEC 8 loop bound).
layout(local_size_x = 64) in;

layout(set = 0, binding = 0) readonly buffer Vertices { vec4 vertices[]; };
layout(set = 0, binding = 1) buffer Bounds { uint bounds[6]; };  // ordered min xyz, max xyz

layout(push_constant) uniform BoundsPush {
  uint first;   // vec4 index of vertex `base` in `vertices`
  uint stride;  // vec4s per vertex
  uint count;   // vertices in this dispatch
  uint base;    // first vertex of this dispatch
} pc;

// Float bits to a uint with the same order (negative values reversed); NaN lands above +Inf or
// below -Inf, so the host sees a non-finite bound.
uint ordered(float f) {
  const uint u = floatBitsToUint(f);
  return (u & 0x80000000u) != 0u ? ~u : (u | 0x80000000u);
}

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= pc.count) return;
  const vec3 p = vertices[pc.first + (pc.base + i) * pc.stride].xyz;
  atomicMin(bounds[0], ordered(p.x));
  atomicMin(bounds[1], ordered(p.y));
  atomicMin(bounds[2], ordered(p.z));
  atomicMax(bounds[3], ordered(p.x));
  atomicMax(bounds[4], ordered(p.y));
  atomicMax(bounds[5], ordered(p.z));
}
