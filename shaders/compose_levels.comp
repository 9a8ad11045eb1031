// SPDX-License-Identifier: MIT
#version 450
#extension GL_GOOGLE_include_directive : require
// Stage 2a, alternative scheme kept for measurement (EvaluatorOptions::compose): one workgroup per
// instance, one thread per joint of a hierarchy level, a barrier between levels. Levels
// [block_first, block_first + block_count) per dispatch (the host bounds the loop work).
#include "common.glsl"
#include "quat.glsl"

void main() {
  uint i = pc.first_instance + pc.group_base + gl_WorkGroupID.x;
  uint joint_base = instances[i].joint_base;
  uint lr = instances[i].local_r;
  uint ww = instances[i].world_w;
  int lb = int(instances[i].level_base);
  mat4 root = instances[i].world;
  // levels[lb] = L; levels[lb + 1 + l] = first entry of level l (l = 0..L); joints from lb + 2 + L.
  int level_count = texelFetch(levels, lb).x;
  int joints_at = lb + 2 + level_count;
  uvec4 exponents = uvec4(0u);
  int level_end = min(level_count, int(pc.block_first + pc.block_count));
  for (int level = int(pc.block_first); level < level_end; ++level) {
    int begin = texelFetch(levels, lb + 1 + level).x;
    int end = texelFetch(levels, lb + 2 + level).x;
    for (int e = begin + int(gl_LocalInvocationID.x); e < end; e += int(WORKGROUP_SIZE)) {
      uint j = uint(texelFetch(levels, joints_at + e).x);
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
    memoryBarrierBuffer();
    barrier();
  }
  if (has_non_finite(exponents)) report_non_finite(STATUS_WORLD, i);
}
