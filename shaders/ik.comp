#version 450
#extension GL_GOOGLE_include_directive : require
// SPDX-License-Identifier: MIT
// IK (SPEC 13) after composition, in two kinds of dispatch (docs/ik.md, "GPU"):
// - IK_KERNEL_STEP (one dispatch, a lane per instance): steps every foot lock of the instance on
//   the unlocked pose (as the CPU reference does, before any request is solved), and lists each
//   request with work to do in its slot's work list of its kind (a compacted list of instances,
//   counted into the list's VkDispatchIndirectCommand). A two_bone request of weight 0 (an
//   unlocked leg) is no work: its result is written here and nothing else happens to it. A
//   request marked IK_DIRECT (its slot is solved by a direct dispatch) is left alone.
// - solve (per request slot, in slot order, so requests run in order; one kernel per kind,
//   IK_KERNEL_TWO_BONE or IK_KERNEL_AIM): indirect over a work list, or direct over the pass's
//   instances where every one has a request of that kind in the slot and none is a foot lock (the
//   host decides, FramePlan::ik_slot_modes). A lane solves its request on the world matrices the
//   pose stage (and earlier slots) left, then recomposes the request's subtree in place from the
//   host's list of it: a corrected joint takes its old world times S^-1 c S (c between its
//   rotation and its scale, as r_local * c), every other joint below moves with its nearest
//   corrected ancestor.
// lavapipe runs both sides of every branch for the 8 lanes of a subgroup, so skipping in a branch
// saves nothing: the compacted lists make skipped work cost no lane at all, and a kernel per kind
// runs one solver, not both. World matrices are read through the world_in texels (branch-free
// gathers), written through world_out. The loops (requests of an instance, a subtree) are bounded
// by kLoopBudget on the host.
#include "common.glsl"
#include "quat.glsl"
#include "ik.glsl"
#ifdef PACKED_WORLD_STORES
#include "packed.glsl"
// The same bytes as world_out and iks, 32 per element (ik_packed.spv, where the device has
// shaderInt64): a world matrix in 2 stores instead of 4, a lock state in 1 instead of 2.
layout(std430, set = 0, binding = 8) buffer WorldOutPairs { u64vec4 world_out_pairs[]; };
layout(std430, set = 0, binding = 28) buffer IkRequestPairs { u64vec4 ik_pairs[]; };
#endif

#define IK_KERNEL_TWO_BONE 0u
#define IK_KERNEL_STEP 1u
#define IK_KERNEL_AIM 2u
layout(constant_id = 1) const uint IK_KERNEL = IK_KERNEL_TWO_BONE;

// Record k's texel n (IkRec, common.glsl): 0 type, start, mid, end; 1 list_base, list_count,
// result, pad; 2 target; 3 pole; 4 axis; 5 up; 6 offset; 7 twist. Writes go through iks[k]. A foot
// lock's state is texels 2-3: (P, weight), (the unlocked ankle, flags), written at once.
uvec4 ik_u(uint k, uint n) { return texelFetch(ik_texels, int(8u * k + n)); }
vec4 ik_f(uint k, uint n) { return uintBitsToFloat(ik_u(k, n)); }

// world_in texel index of the instance's joint 0 is instances[i].world_r.
mat4 load_world(uint r) {
  return mat4(texelFetch(world_in, int(r)), texelFetch(world_in, int(r + 1u)), texelFetch(world_in, int(r + 2u)),
              texelFetch(world_in, int(r + 3u)));
}
vec3 load_origin(uint r) { return texelFetch(world_in, int(r + 3u)).xyz; }

void store_world(uint o, mat4 w, inout uvec4 exponents) {
#ifdef PACKED_WORLD_STORES
  // o is a multiple of 4 (64-byte joint matrices at 16-byte aligned instance places).
  world_out_pairs[o >> 1u] = bits_of(w[0], w[1]);
  world_out_pairs[(o >> 1u) + 1u] = bits_of(w[2], w[3]);
#else
  world_out[o] = w[0];
  world_out[o + 1u] = w[1];
  world_out[o + 2u] = w[2];
  world_out[o + 3u] = w[3];
#endif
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

// Work list `list` = 2 slot + kind (0 two_bone, 1 aim) (push constants of the step dispatch:
// flag_header = list 0's header word, 4 words per list, {x, y, z} a VkDispatchIndirectCommand and
// the entry count; flag_base = list 0's entries, block_count words per list, this pass's from
// first_instance on).
void append_work(uint list, uint i) {
  uint header = pc.flag_header + 4u * list;
  uint e = atomicAdd(ik_lists[header + 3u], 1u);
  if (e % WORKGROUP_SIZE == 0u) atomicAdd(ik_lists[header], 1u);
  if (e == 0u) {
    ik_lists[header + 1u] = 1u;
    ik_lists[header + 2u] = 1u;
  }
  ik_lists[pc.flag_base + list * pc.block_count + pc.first_instance + e] = i;
}

// A foot lock's state (texels 2-3 of record k): P and the weight, the unlocked ankle and the flags.
void store_lock_state(uint k, vec4 target_weight, vec3 ankle, uint flags) {
#ifdef PACKED_WORLD_STORES
  ik_pairs[4u * k + 1u] = bits_of(target_weight, vec4(ankle, float(flags)));
#else
  iks[k].target = target_weight;
  iks[k].pole = vec4(ankle, float(flags));
#endif
}

void step_instance(uint i) {
  // count: the records up to the last one not IK_DIRECT (the host's).
  uint first = ik_lists[2u * i], count = ik_lists[2u * i + 1u];
  if (count == 0u) return;
  uint wr = instance_texel(i, 1u).w;  // world_r
  mat4 root = instance_root(i);
  // Model-space y = row 1 of inverse(mat3(root)) (a cofactor row over the determinant) . (p - t).
  vec3 row_y = cross(root[2].xyz, root[0].xyz) / dot(root[0].xyz, cross(root[1].xyz, root[2].xyz));
  for (uint r = 0u; r < count; ++r) {
    uint k = first + r;
    uvec4 joints = ik_u(k, 0u);  // type, start, mid, end
    vec4 target = ik_f(k, 2u);
    if ((joints.x & IK_FOOT_LOCK) != 0u) {
      // Scenes: the lock steps once per frame here, on the unlocked pose (ik.glsl step_foot_lock).
      vec4 params = ik_f(k, 5u);
      uint flags = uint(ik_f(k, 3u).w);
      vec3 hip = load_origin(wr + joints.y * 4u), knee = load_origin(wr + joints.z * 4u);
      vec3 ankle = load_origin(wr + joints.w * 4u);
      step_foot_lock(hip, knee, ankle, dot(row_y, ankle - root[3].xyz), params, ik_f(k, 7u).w != 0.0, target, flags);
      store_lock_state(k, target, ankle, flags);
    }
    // two_bone with weight 0: no correction, not reached, nothing else computed (docs/ik.md).
    bool aim = (joints.x & IK_AIM) != 0u;
    if ((joints.x & IK_DIRECT) == 0u) {
      if (!aim && !(target.w > 0.0)) {
        iks[k].result = 0u;
      } else {
        append_work(2u * r + (aim ? 1u : 0u), i);
      }
    }
  }
}

// Entry e of a request's subtree list: the joint (the list starts at the request's top joint).
uint subtree_joint(uint base, uint e) { return ik_lists[base + e] & ((1u << IK_TAG_SHIFT) - 1u); }

// The aim of record k, then its subtree: the aimed joint corrected, every joint below it moved
// with it (the list's other tags are all IK_TAG_BELOW_START).
void solve_aim_request(uint i, uint k, uint joint_base, uint ww, uint wr, mat4 root, uvec4 joints, vec4 target,
                       vec4 pole, vec4 axis, vec4 twist) {
  uint start = joints.y;
  mat4 ws = load_world(wr + start * 4u), inv_start = affine_inverse(ws);
  vec4 offset = ik_f(k, 6u), c;
  uint result;
  if ((joints.x & IK_TARGET_INSTANCE) != 0u) target.xyz = uintBitsToFloat(instance_texel(ik_u(k, 1u).w, 7u).xyz);
  solve_aim(ws, inv_start, axis.xyz, ik_f(k, 5u).xyz, offset.xyz, target, pole.xyz, twist, c, result);
  if ((joints.x & IK_LIMIT) != 0u) c = limited(c, vec2(pole.w, offset.w));
  iks[k].result = result;
  // An identity correction leaves the pose bit for bit (weight 0 is the input pose).
  if (c == IK_IDENTITY) return;
  mat4 ws_new = corrected(ws, local_scale(joint_base, wr, root, start, ws), c);
  mat4 move = affine_mul(ws_new, inv_start);
  uvec4 exponents = uvec4(0u);
  uvec2 list = ik_u(k, 1u).xy;  // list_base, list_count
  store_world(ww + start * 4u, ws_new, exponents);
  for (uint e = 1u; e < list.y; ++e) {
    uint j = subtree_joint(list.x, e);
    store_world(ww + j * 4u, affine_mul(move, load_world(wr + j * 4u)), exponents);
  }
  if (has_non_finite(exponents)) report_non_finite(STATUS_WORLD, i);
}

// The two_bone request of record k, then its subtree by tag.
void solve_two_bone_request(uint i, uint k, uint joint_base, uint ww, uint wr, mat4 root, uvec4 joints, vec4 target,
                            vec4 pole, vec4 axis, vec4 twist) {
  uint type = joints.x, start = joints.y, mid = joints.z;
  mat4 ws = load_world(wr + start * 4u), wm = load_world(wr + mid * 4u), we = load_world(wr + joints.w * 4u);
  mat4 inv_start = affine_inverse(ws), inv_mid = affine_inverse(wm);
  vec4 c_start, c_mid;
  uint result;
  // soften in axis.w; a foot lock's pole from the pose (its record's pole texel holds its state).
  if ((type & IK_FOOT_LOCK) != 0u) pole.xyz = lock_pole(ws[3].xyz, wm[3].xyz, we[3].xyz, mat3(wm), axis.xyz);
  // A lock that `follow` put on its reach sphere: the target's distance is the reach (ik.glsl).
  float on_reach = (type & IK_FOOT_LOCK) != 0u && (uint(pole.w) & IK_LOCK_ON_REACH) != 0u ? ik_f(k, 5u).z : 0.0;
  solve_two_bone(ws, wm, we, inv_start, inv_mid, type, axis.xyz, target, vec4(pole.xyz, axis.w), twist, on_reach, c_start,
                 c_mid, result);
  iks[k].result = result;
  if (c_start == IK_IDENTITY && c_mid == IK_IDENTITY) return;
  mat4 ws_new = corrected(ws, local_scale(joint_base, wr, root, start, ws), c_start);
  mat4 move_start = affine_mul(ws_new, inv_start);
  mat4 wm_new = corrected(affine_mul(move_start, wm), local_scale(joint_base, wr, root, mid, wm), c_mid);
  mat4 move_mid = affine_mul(wm_new, inv_mid);
  // IK_KEEP_END: the end's new origin with its old rotation (its local rotation recomputed).
  vec3 end_shift = transform_point(move_mid, we[3].xyz) - we[3].xyz;
  uvec4 exponents = uvec4(0u);
  uvec2 list = ik_u(k, 1u).xy;  // list_base, list_count
  for (uint e = 0u; e < list.y; ++e) {
    uint entry = ik_lists[list.x + e];
    uint j = entry & ((1u << IK_TAG_SHIFT) - 1u);
    uint tag = entry >> IK_TAG_SHIFT;
    mat4 w;
    if (tag == IK_TAG_END) {
      w = load_world(wr + j * 4u);
      w[3].xyz += end_shift;
    } else {
      w = tag == IK_TAG_START ? ws_new
                              : (tag == IK_TAG_MID ? wm_new : affine_mul(tag == IK_TAG_BELOW_MID ? move_mid : move_start, load_world(wr + j * 4u)));
    }
    store_world(ww + j * 4u, w, exponents);
  }
  if (has_non_finite(exponents)) report_non_finite(STATUS_WORLD, i);
}

// A corrected joint takes world * S^-1 c S (corrected), every other joint of the subtree moves
// with its nearest corrected ancestor: new * inverse(old), the inverses the solvers used.
void solve_request(uint i, uint k) {
  uint joint_base = instance_texel(i, 0u).x;
  uvec4 places = instance_texel(i, 1u);  // local_w, world_w, local_r, world_r
  uint ww = places.y, wr = places.w;
  mat4 root = instance_root(i);
  uvec4 joints = ik_u(k, 0u);  // type, start, mid, end
  vec4 target = ik_f(k, 2u), pole = ik_f(k, 3u), axis = ik_f(k, 4u), twist = ik_f(k, 7u);
  if (IK_KERNEL == IK_KERNEL_AIM) {
    solve_aim_request(i, k, joint_base, ww, wr, root, joints, target, pole, axis, twist);
  } else {
    solve_two_bone_request(i, k, joint_base, ww, wr, root, joints, target, pole, axis, twist);
  }
}

void main() {
  if (pc.instance_count == 0u) return;  // a warm-up dispatch (Recorder::warm_up)
  uint lane = gl_GlobalInvocationID.x;
  if (IK_KERNEL == IK_KERNEL_STEP) {
    if (lane < pc.instance_count) step_instance(pc.first_instance + lane);
    return;
  }
  // Slot pc.block_first. group_count 1: direct, a lane per instance of the pass; else over the
  // work list whose header word is flag_header and first entry flag_base.
  uint i;
  if (pc.group_count == 1u) {
    if (lane >= pc.instance_count) return;
    i = pc.first_instance + lane;
  } else {
    if (lane >= ik_lists[pc.flag_header + 3u]) return;
    i = ik_lists[pc.flag_base + lane];
  }
  solve_request(i, ik_lists[2u * i] + pc.block_first);
}
