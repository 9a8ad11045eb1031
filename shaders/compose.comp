// SPDX-License-Identifier: MIT
#version 450
#extension GL_GOOGLE_include_directive : require
// Stage 2a: local -> world. One instance per lane walking joints in parent-before-child order;
// the parent's world matrix is read back from this lane's own output. Joints [block_first,
// block_first + block_count) per dispatch.
#include "common.glsl"
#include "quat.glsl"

void main() {
  uint lane = gl_GlobalInvocationID.x;
  if (lane >= pc.instance_count) return;
  uint i = pc.first_instance + lane;
  uint joint_base = instances[i].joint_base;
  uint joint_count = instances[i].joint_count;
  uint first = pc.block_first;
  if (first >= joint_count) return;
  uint end = min(joint_count, first + pc.block_count);
  uvec4 exponents = uvec4(0u);
  uint lr = instances[i].local_r;
  uint ww = instances[i].world_w;
  mat4 root = instances[i].world;
  for (uint j = first; j < end; ++j) {
    int parent = texelFetch(parents, int(joint_base + j)).x;
    uint l = lr + j * 3u;
    mat4 local = trs_matrix(texelFetch(locals_in, int(l)).xyz, texelFetch(locals_in, int(l + 1u)),
                            texelFetch(locals_in, int(l + 2u)).xyz);
    mat4 p = root;
    if (parent >= 0) {
      uint pw = ww + uint(parent) * 4u;
      p = mat4(world_out[pw], world_out[pw + 1u], world_out[pw + 2u], world_out[pw + 3u]);
    }
    mat4 w = affine_mul(p, local);
    uint o = ww + j * 4u;
    world_out[o] = w[0];
    world_out[o + 1u] = w[1];
    world_out[o + 2u] = w[2];
    world_out[o + 3u] = w[3];
    exponents = max(max(exponent_bits(w[0]), exponent_bits(w[1])), max(exponent_bits(w[2]), exponents));
    exponents = max(exponents, exponent_bits(w[3]));
  }
  if (has_non_finite(exponents)) report_non_finite(STATUS_WORLD, i);
}
