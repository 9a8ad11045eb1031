#version 450
#extension GL_GOOGLE_include_directive : require
// SPDX-License-Identifier: MIT
// IK (SPEC 13) after composition: lane = instance, request slot pc.block_first (one dispatch per
// slot, so requests run in order). The request is solved on the world matrices the pose stage
// (and earlier slots) left, then its subtree is recomposed in place from the host's list of it:
// a corrected joint takes its old world times S^-1 c S (c between its rotation and its scale, as
// r_local * c), every other joint below moves with its nearest corrected ancestor. The loop runs
// over the subtree list only (the host bounds it by kLoopBudget).
#include "common.glsl"
#include "quat.glsl"
#include "ik.glsl"

mat4 load_world(uint o) { return mat4(world_out[o], world_out[o + 1u], world_out[o + 2u], world_out[o + 3u]); }

void store_world(uint o, mat4 w, inout uvec4 exponents) {
  world_out[o] = w[0];
  world_out[o + 1u] = w[1];
  world_out[o + 2u] = w[2];
  world_out[o + 3u] = w[3];
  exponents = max(max(exponent_bits(w[0]), exponent_bits(w[1])), max(exponent_bits(w[2]), exponents));
  exponents = max(exponents, exponent_bits(w[3]));
}

// The joint's own local scale: the column lengths of inverse(parent world) * world.
vec3 local_scale(uint joint_base, uint ww, mat4 root, uint j, mat4 world) {
  int parent = texelFetch(parents, int(joint_base + j)).x;
  mat4 p = parent >= 0 ? load_world(ww + uint(parent) * 4u) : root;
  mat3 local = inverse(mat3(p)) * mat3(world);
  return vec3(length(local[0]), length(local[1]), length(local[2]));
}

// world * S^-1 c S: the correction c applied between the joint's rotation and its scale.
mat4 corrected(mat4 world, vec3 s, vec4 c) {
  mat3 rc = mat3_cast(c);
  mat3 m = mat3(rc[0] * s.x, rc[1] * s.y, rc[2] * s.z);  // c S
  m = mat3(m[0] / s, m[1] / s, m[2] / s);                // S^-1 c S (row scaling)
  mat3 w3 = mat3(world) * m;
  return mat4(vec4(w3[0], 0.0), vec4(w3[1], 0.0), vec4(w3[2], 0.0), world[3]);
}

void main() {
  uint lane = gl_GlobalInvocationID.x;
  if (lane >= pc.instance_count) return;
  uint i = pc.first_instance + lane;
  uint slot = pc.block_first;
  uint count = ik_lists[2u * i + 1u];
  if (slot >= count) return;
  uint k = ik_lists[2u * i] + slot;
  uint joint_base = instances[i].joint_base;
  uint ww = instances[i].world_w;
  mat4 root = instances[i].world;
  uint type = iks[k].type;
  uint start = iks[k].start, mid = iks[k].mid;
  mat4 ws = load_world(ww + start * 4u);
  vec4 c_start, c_mid = IK_IDENTITY;
  uint result;
  mat4 wm = ws, we = ws;
  if ((type & IK_AIM) != 0u) {
    vec4 target = iks[k].target;
    if ((type & IK_TARGET_INSTANCE) != 0u) target.xyz = instances[iks[k].pad].world[3].xyz;
    solve_aim(ws, iks[k].axis.xyz, iks[k].up.xyz, iks[k].offset.xyz, target, iks[k].pole.xyz, iks[k].twist,
              c_start, result);
    if ((type & IK_LIMIT) != 0u) c_start = limited(c_start, vec2(iks[k].pole.w, iks[k].offset.w));
  } else {
    wm = load_world(ww + mid * 4u);
    we = load_world(ww + iks[k].end * 4u);
    vec4 target = iks[k].target, pole = iks[k].pole;
    if ((type & IK_FOOT_LOCK) != 0u) {
      // Scenes: the lock steps once per frame here, on the unlocked pose (ik.glsl step_foot_lock).
      vec4 params = iks[k].up;
      uint flags = uint(params.w);
      float model_y = transform_point(affine_inverse(root), we[3].xyz).y;
      step_foot_lock(ws[3].xyz, wm[3].xyz, we[3].xyz, model_y, params, target, flags);
      iks[k].target = target;
      iks[k].up.w = float(flags);
      iks[k].offset = vec4(we[3].xyz, 0.0);
      pole = vec4(lock_pole(ws[3].xyz, wm[3].xyz, we[3].xyz, mat3(wm), iks[k].axis.xyz), pole.w);
    }
    solve_two_bone(ws, wm, we, type, iks[k].axis.xyz, target, pole, iks[k].twist, c_start, c_mid, result);
  }
  iks[k].result = result;
  // An identity correction leaves the pose bit for bit (weight 0 is the input pose).
  if (c_start == IK_IDENTITY && c_mid == IK_IDENTITY) return;
  mat4 ws_new = corrected(ws, local_scale(joint_base, ww, root, start, ws), c_start);
  mat4 move_start = ws_new * affine_inverse(ws);
  mat4 wm_new = corrected(move_start * wm, local_scale(joint_base, ww, root, mid, wm), c_mid);
  mat4 move_mid = wm_new * affine_inverse(wm);
  // IK_KEEP_END: the end's new origin with its old rotation (its local rotation recomputed).
  vec3 end_shift = transform_point(move_mid, we[3].xyz) - we[3].xyz;
  uvec4 exponents = uvec4(0u);
  uint base = iks[k].list_base, n = iks[k].list_count;
  for (uint e = 0u; e < n; ++e) {
    uint entry = ik_lists[base + e];
    uint j = entry & ((1u << IK_TAG_SHIFT) - 1u);
    uint tag = entry >> IK_TAG_SHIFT;
    uint o = ww + j * 4u;
    mat4 w;
    if (tag == IK_TAG_END) {
      w = load_world(o);
      w[3].xyz += end_shift;
    } else {
      w = tag == IK_TAG_START ? ws_new : (tag == IK_TAG_MID ? wm_new : (tag == IK_TAG_BELOW_MID ? move_mid : move_start) * load_world(o));
    }
    store_world(o, w, exponents);
  }
  if (has_non_finite(exponents)) report_non_finite(STATUS_WORLD, i);
}
