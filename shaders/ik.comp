#version 450
#extension GL_GOOGLE_include_directive : require
// SPDX-License-Identifier: MIT
// IK (SPEC 13) after composition, in two kinds of dispatch (docs/ik.md, "GPU"):
// - IK_STEP (one dispatch, a lane per instance): steps every foot lock of the instance on the
//   unlocked pose (as the CPU reference does, before any request is solved), and lists each
//   request with work to do in its slot's work list (a compacted list of instances, counted into
//   the slot's VkDispatchIndirectCommand). A two_bone request of weight 0 (an unlocked leg) is no
//   work: its result is written here and nothing else happens to it.
// - solve (one indirect dispatch per request slot, in slot order, so requests run in order): a
//   lane per listed instance solves its request on the world matrices the pose stage (and earlier
//   slots) left, then recomposes the request's subtree in place from the host's list of it: a
//   corrected joint takes its old world times S^-1 c S (c between its rotation and its scale, as
//   r_local * c), every other joint below moves with its nearest corrected ancestor.
// lavapipe runs both sides of every branch for the 8 lanes of a subgroup, so skipping in a branch
// saves nothing; the compacted lists make skipped work cost no lane at all. World matrices are
// read through the world_in texels (branch-free gathers), written through world_out. The loops
// (requests of an instance, a subtree) are bounded by kLoopBudget on the host.
#include "common.glsl"
#include "quat.glsl"
#include "ik.glsl"

layout(constant_id = 1) const uint IK_STEP = 0;

// Record k's texel n (IkRec, common.glsl): 0 type, start, mid, end; 1 list_base, list_count,
// result, pad; 2 target; 3 pole; 4 axis; 5 up; 6 offset; 7 twist. Writes go through iks[k].
uvec4 ik_u(uint k, uint n) { return texelFetch(ik_texels, int(8u * k + n)); }
vec4 ik_f(uint k, uint n) { return uintBitsToFloat(ik_u(k, n)); }

// world_in texel index of the instance's joint 0 is instances[i].world_r.
mat4 load_world(uint r) {
  return mat4(texelFetch(world_in, int(r)), texelFetch(world_in, int(r + 1u)), texelFetch(world_in, int(r + 2u)),
              texelFetch(world_in, int(r + 3u)));
}
vec3 load_origin(uint r) { return texelFetch(world_in, int(r + 3u)).xyz; }

void store_world(uint o, mat4 w, inout uvec4 exponents) {
  world_out[o] = w[0];
  world_out[o + 1u] = w[1];
  world_out[o + 2u] = w[2];
  world_out[o + 3u] = w[3];
  exponents = max(max(exponent_bits(w[0]), exponent_bits(w[1])), max(exponent_bits(w[2]), exponents));
  exponents = max(exponents, exponent_bits(w[3]));
}

// The joint's own local scale: the column lengths of inverse(parent world) * world.
vec3 local_scale(uint joint_base, uint wr, mat4 root, uint j, mat4 world) {
  int parent = texelFetch(parents, int(joint_base + j)).x;
  mat4 p = parent >= 0 ? load_world(wr + uint(parent) * 4u) : root;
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

// Work list of slot r (push constants of the step dispatch: flag_header = slot 0's header word,
// 4 words per slot, {x, y, z} a VkDispatchIndirectCommand and the entry count; flag_base = slot
// 0's entries, block_count words per slot, this pass's from first_instance on).
void append_work(uint r, uint i) {
  uint header = pc.flag_header + 4u * r;
  uint e = atomicAdd(ik_lists[header + 3u], 1u);
  if (e % WORKGROUP_SIZE == 0u) atomicAdd(ik_lists[header], 1u);
  if (e == 0u) {
    ik_lists[header + 1u] = 1u;
    ik_lists[header + 2u] = 1u;
  }
  ik_lists[pc.flag_base + r * pc.block_count + pc.first_instance + e] = i;
}

void step_instance(uint i) {
  uint first = ik_lists[2u * i], count = ik_lists[2u * i + 1u];
  if (count == 0u) return;
  uint wr = instances[i].world_r;
  mat4 root = instances[i].world;
  // Model-space y = row 1 of inverse(mat3(root)) (a cofactor row over the determinant) . (p - t).
  vec3 row_y = cross(root[2].xyz, root[0].xyz) / dot(root[0].xyz, cross(root[1].xyz, root[2].xyz));
  for (uint r = 0u; r < count; ++r) {
    uint k = first + r;
    uvec4 joints = ik_u(k, 0u);  // type, start, mid, end
    vec4 target = ik_f(k, 2u);
    if ((joints.x & IK_FOOT_LOCK) != 0u) {
      // Scenes: the lock steps once per frame here, on the unlocked pose (ik.glsl step_foot_lock).
      vec4 params = ik_f(k, 5u);
      uint flags = uint(params.w);
      vec3 hip = load_origin(wr + joints.y * 4u), knee = load_origin(wr + joints.z * 4u);
      vec3 ankle = load_origin(wr + joints.w * 4u);
      step_foot_lock(hip, knee, ankle, dot(row_y, ankle - root[3].xyz), params, ik_f(k, 7u).w != 0.0, target, flags);
      iks[k].target = target;
      iks[k].up.w = float(flags);
      iks[k].offset = vec4(ankle, 0.0);
    }
    // two_bone with weight 0: no correction, not reached, nothing else computed (docs/ik.md).
    if ((joints.x & IK_AIM) == 0u && !(target.w > 0.0)) {
      iks[k].result = 0u;
    } else {
      append_work(r, i);
    }
  }
}

void solve_request(uint i, uint k) {
  uint joint_base = instances[i].joint_base;
  uint ww = instances[i].world_w, wr = instances[i].world_r;
  mat4 root = instances[i].world;
  uvec4 joints = ik_u(k, 0u);  // type, start, mid, end
  uint type = joints.x, start = joints.y, mid = joints.z;
  vec4 target = ik_f(k, 2u), pole = ik_f(k, 3u), axis = ik_f(k, 4u), twist = ik_f(k, 7u);
  mat4 ws = load_world(wr + start * 4u);
  vec4 c_start, c_mid = IK_IDENTITY;
  uint result;
  mat4 wm = ws, we = ws;
  if ((type & IK_AIM) != 0u) {
    vec4 offset = ik_f(k, 6u);
    if ((type & IK_TARGET_INSTANCE) != 0u) target.xyz = instances[ik_u(k, 1u).w].world[3].xyz;
    solve_aim(ws, axis.xyz, ik_f(k, 5u).xyz, offset.xyz, target, pole.xyz, twist, c_start, result);
    if ((type & IK_LIMIT) != 0u) c_start = limited(c_start, vec2(pole.w, offset.w));
  } else {
    wm = load_world(wr + mid * 4u);
    we = load_world(wr + joints.w * 4u);
    if ((type & IK_FOOT_LOCK) != 0u) {
      pole = vec4(lock_pole(ws[3].xyz, wm[3].xyz, we[3].xyz, mat3(wm), axis.xyz), pole.w);
    }
    solve_two_bone(ws, wm, we, type, axis.xyz, target, pole, twist, c_start, c_mid, result);
  }
  iks[k].result = result;
  // An identity correction leaves the pose bit for bit (weight 0 is the input pose).
  if (c_start == IK_IDENTITY && c_mid == IK_IDENTITY) return;
  mat4 ws_new = corrected(ws, local_scale(joint_base, wr, root, start, ws), c_start);
  mat4 move_start = ws_new * affine_inverse(ws);
  mat4 wm_new = corrected(move_start * wm, local_scale(joint_base, wr, root, mid, wm), c_mid);
  mat4 move_mid = wm_new * affine_inverse(wm);
  // IK_KEEP_END: the end's new origin with its old rotation (its local rotation recomputed).
  vec3 end_shift = transform_point(move_mid, we[3].xyz) - we[3].xyz;
  uvec4 exponents = uvec4(0u);
  uvec2 list = ik_u(k, 1u).xy;  // list_base, list_count
  uint base = list.x, n = list.y;
  for (uint e = 0u; e < n; ++e) {
    uint entry = ik_lists[base + e];
    uint j = entry & ((1u << IK_TAG_SHIFT) - 1u);
    uint tag = entry >> IK_TAG_SHIFT;
    mat4 w;
    if (tag == IK_TAG_END) {
      w = load_world(wr + j * 4u);
      w[3].xyz += end_shift;
    } else {
      w = tag == IK_TAG_START ? ws_new
                              : (tag == IK_TAG_MID ? wm_new : (tag == IK_TAG_BELOW_MID ? move_mid : move_start) * load_world(wr + j * 4u));
    }
    store_world(ww + j * 4u, w, exponents);
  }
  if (has_non_finite(exponents)) report_non_finite(STATUS_WORLD, i);
}

void main() {
  if (pc.instance_count == 0u) return;  // a warm-up dispatch (Recorder::warm_up)
  uint lane = gl_GlobalInvocationID.x;
  if (IK_STEP != 0u) {
    if (lane < pc.instance_count) step_instance(pc.first_instance + lane);
    return;
  }
  // Slot pc.block_first: flag_header = its header word, flag_base = its first entry.
  if (lane >= ik_lists[pc.flag_header + 3u]) return;
  uint i = ik_lists[pc.flag_base + lane];
  solve_request(i, ik_lists[2u * i] + pc.block_first);
}
