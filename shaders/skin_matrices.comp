// SPDX-License-Identifier: MIT
#version 450
#extension GL_GOOGLE_include_directive : require
// Stage 2b: per instance and skin joint, J = world(skin joint) * inverse_bind, prepared for the
// skinning method: linear blend stores J's 3 rows (skin.comp derives the SPEC 3 normal matrix
// from them: arithmetic is cheaper than 3 more gathers there); dual quaternion stores the rigid
// part as a unit dual quaternion and the polar stretch (the CPU reference's two-phase scheme).
// Skin joints [block_first, block_first + block_count) per dispatch: with dual quaternions each
// costs up to 21 loop iterations (polar_decompose), so the host sizes blocks by that.
#include "common.glsl"
#include "quat.glsl"

layout(constant_id = 1) const uint DUAL_QUATERNION = 0;
const uint SKINMAT_TEXELS = DUAL_QUATERNION != 0u ? SKINMAT_TEXELS_DQ : SKINMAT_TEXELS_LB;

void main() {
  uint lane = gl_GlobalInvocationID.x;
  uint i = pc.first_instance + lane;
  if (pc.segment != NO_SEGMENT) {
    // A culled frame's indirect dispatch: a lane per visible entry of the segment (cull.comp).
    if (lane >= texelFetch(cull_segments, int(2u * pc.segment)).x) return;
    uint list_base = texelFetch(chunk_table, int(pc.group_base * CHUNK_TEXELS + 2u)).y;
    i = texelFetch(cull_order, int(list_base + cull_list_entry(list_base + lane))).x;
  } else if (lane >= pc.instance_count) {
    return;
  }
  uint skin_count = instances[i].skin_count;
  uint skin_base = instances[i].skin_base;
  uint wr = instances[i].world_r;
  uint out_base = instances[i].skinmat_w;
  uint first = pc.block_first;
  if (first >= skin_count) return;
  uint end = min(skin_count, first + pc.block_count);
  uvec4 exponents = uvec4(0u);
  for (uint k = first; k < end; ++k) {
    uint joint = texelFetch(skin_joints, int(skin_base + k)).x;
    uint w = wr + joint * 4u;
    mat4 world = mat4(texelFetch(world_in, int(w)), texelFetch(world_in, int(w + 1u)), texelFetch(world_in, int(w + 2u)),
                      texelFetch(world_in, int(w + 3u)));
    uint b = (skin_base + k) * 4u;
    mat4 ib = mat4(texelFetch(inverse_binds, int(b)), texelFetch(inverse_binds, int(b + 1u)),
                   texelFetch(inverse_binds, int(b + 2u)), texelFetch(inverse_binds, int(b + 3u)));
    mat4 m = world * ib;
    exponents = max(max(exponent_bits(m[0]), exponent_bits(m[1])), max(exponent_bits(m[2]), exponents));
    exponents = max(exponents, exponent_bits(m[3]));
    uint o = out_base + k * SKINMAT_TEXELS;
    if (DUAL_QUATERNION == 0u) {
      mat4 mt = transpose(m);
      // SPEC 3's singularity test is made here, once per joint, not per vertex and influence: its
      // verdict travels in the lowest mantissa bit of J3[0][0] (1 = singular), a change of at most
      // one ulp of that element (a relative 6e-8 of a position's share). A zero or denormal value
      // carries it as -0 (singular) or +0 instead: no texel fetch flushes those, and a zero stays
      // zero (a zero-scale joint must add nothing to tangents either).
      mat3 m3 = mat3(m);
      uint bits = floatBitsToUint(mt[0].x);
      bool tiny = (bits & 0x7f800000u) == 0u;
      if (is_singular(m3, determinant(m3))) {
        bits = tiny ? 0x80000000u : bits | 1u;
      } else {
        bits = tiny ? 0u : bits & ~1u;
      }
      mt[0].x = uintBitsToFloat(bits);
      skinmat_out[o] = mt[0];
      skinmat_out[o + 1u] = mt[1];
      skinmat_out[o + 2u] = mt[2];
    } else {
      mat3 rotation, stretch;
      polar_decompose(mat3(m), rotation, stretch);
      vec4 real, dual;
      dual_quat_from_rigid(canonical_sign(quat_from_rotation_matrix(rotation)), m[3].xyz, real, dual);
      skinmat_out[o] = real;
      skinmat_out[o + 1u] = dual;
      // The stretch is exactly symmetric (polar_decompose), so its 6 distinct elements take 2
      // texels instead of 3: one gather less per influence in skin.comp (stretch_from_texels).
      // The first texel's w = 1 marks a singular joint (SPEC 3), which skin.comp leaves out of normals.
      mat3 m3 = mat3(m);
      skinmat_out[o + 2u] = vec4(stretch[0][0], stretch[1][1], stretch[2][2], is_singular(m3, determinant(m3)) ? 1.0 : 0.0);
      skinmat_out[o + 3u] = vec4(stretch[0][1], stretch[0][2], stretch[1][2], 0.0);
    }
  }
  if (has_non_finite(exponents)) report_non_finite(STATUS_SKINMAT, i);
}
