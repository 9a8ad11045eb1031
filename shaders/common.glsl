// SPDX-License-Identifier: MIT
// The one descriptor set layout every vkskin compute shader shares (src/gpu/layout.hpp mirrors
// the structs). Per-lane reads go through texel buffers: on lavapipe they are branch-free gathers
// while non-uniform storage-buffer reads become per-lane loops (shared/LAVAPIPE.md).
#ifndef VKSKIN_COMMON_GLSL
#define VKSKIN_COMMON_GLSL

layout(constant_id = 0) const uint WORKGROUP_SIZE = 64;
layout(local_size_x_id = 0) in;

struct InstanceRec {
  uint joint_base;   // first joint of the skeleton in the global joint arrays
  uint joint_count;
  uint track_base;   // first track of the clip (3 per joint: T, R, S); the skeleton's rest clip for none
  uint level_base;   // skeleton's entry in `levels` (level-barrier composition)
  uint local_w;      // vec4 index of joint 0's local pose in locals_out (relative to this pass)
  uint world_w;      // vec4 index of joint 0's world matrix in world_out (relative to this pass)
  uint local_r;      // the same places as absolute texel indices of locals_in / world_in
  uint world_r;
  uint skin_base;    // first skin joint of the mesh in skin_joints / inverse_binds
  uint skin_count;
  uint skinmat_w;    // vec4 index in skinmat_out (pass-relative)
  uint skinmat_r;    // absolute texel index in skinmat_in
  uint layer_base;   // first LayerRec of the instance's layer stack in `layers`
  uint layer_count;  // 0: the single clip of track_base / time / flags; 1..8: a layer stack (SPEC 9),
                     // normal layers first, their count in flags >> INSTANCE_NORMAL_SHIFT
  float time;        // clip-local seconds, wrapped on the host exactly as the CPU reference does
  uint flags;        // INSTANCE_* bits
  mat4 world;        // instance root transform
};

// Up to 16 instances of one mesh, skinned by one row of workgroups (thread per vertex). The chunk
// table (GpuChunk in src/gpu/evaluator.cpp) is read through texels, CHUNK_TEXELS uvec4 per chunk:
//   0: vertex_base (texel of vertex 0 in `vertices`), vertex_count, influence_base (texel of
//      vertex 0 in influence_joints/weights), influence_groups (texels per vertex, 4 slots each)
//   1: skinmat_r (absolute texel of instance 0's skinning matrices), skinmat_step (texels between
//      instances), vertex_w (vec4 index of instance 0's vertex 0 in vertices_out, pass-relative),
//      vertex_step
//   2: count (instances in this chunk), list_base (a cull segment's first entry, culled frames)
#define INSTANCE_DENSE_CLIP 1u  // the instance's clip has sampling.glsl's dense layout
#define INSTANCE_LAYERS_DENSE 2u  // layered: every layer's clip has the dense layout
#define INSTANCE_LAYERS_LINEAR 4u  // layered: ... and LINEAR interpolation
#define INSTANCE_DENSE_LINEAR 16u  // single clip: INSTANCE_DENSE_CLIP with LINEAR interpolation
#define INSTANCE_NORMAL_SHIFT 8u  // layered: flags >> 8 = the number of normal layers (listed first)

// One layer of a stack (GpuLayer in src/gpu/records.hpp), 32 bytes. A later device stage may
// write these records as the host does: plain values, times already wrapped.
struct LayerRec {
  uint track_base;  // first track of the layer's clip (3 per joint: T, R, S)
  uint flags;       // LAYER_* bits
  float time;       // clip-local seconds: wrap(time * speed), as InstanceRec::time
  float weight;     // in [0, 1]
  uint mask_base;   // first weight of the mask in `masks` (one per joint), or LAYER_NO_MASK
  uint ref_base;    // additive: texel of joint 0's reference translation in `reference_poses`
                    // (3 texels per joint: T, R xyzw, S)
  uint pad0;
  uint pad1;
};
#define LAYER_DENSE_CLIP 1u  // the layer's clip has sampling.glsl's dense layout
#define LAYER_ADDITIVE 2u    // additive layer (else normal)
#define LAYER_NO_MASK 0xffffffffu
#define MAX_LAYERS 8u

#define CHUNK_INSTANCES 16
#define CHUNK_TEXELS 3

layout(std430, set = 0, binding = 0) readonly buffer Instances { InstanceRec instances[]; };
layout(set = 0, binding = 1) uniform isamplerBuffer parents;
layout(set = 0, binding = 2) uniform samplerBuffer rest;
layout(set = 0, binding = 3) uniform usamplerBuffer tracks;
layout(set = 0, binding = 4) uniform samplerBuffer key_times;
layout(set = 0, binding = 5) uniform samplerBuffer key_values;
layout(std430, set = 0, binding = 6) writeonly buffer LocalsOut { vec4 locals_out[]; };
layout(set = 0, binding = 7) uniform samplerBuffer locals_in;
layout(std430, set = 0, binding = 8) buffer WorldOut { vec4 world_out[]; };
layout(set = 0, binding = 9) uniform samplerBuffer world_in;
layout(set = 0, binding = 10) uniform usamplerBuffer skin_joints;
layout(set = 0, binding = 11) uniform samplerBuffer inverse_binds;
layout(std430, set = 0, binding = 12) writeonly buffer SkinMatOut { vec4 skinmat_out[]; };
layout(set = 0, binding = 13) uniform samplerBuffer skinmat_in;
layout(set = 0, binding = 14) uniform samplerBuffer vertices;
layout(set = 0, binding = 15) uniform usamplerBuffer influence_joints;
layout(set = 0, binding = 16) uniform samplerBuffer influence_weights;
layout(std430, set = 0, binding = 17) writeonly buffer VerticesOut { vec4 vertices_out[]; };
layout(set = 0, binding = 18) uniform usamplerBuffer chunk_table;
layout(set = 0, binding = 19) uniform isamplerBuffer levels;
// Per-frame outcome the host reads after the fence (host-mapped, zeroed before each submit):
// kernels that produce a non-finite value set a STATUS_* bit, and the lowest instance to blame.
layout(std430, set = 0, binding = 20) buffer FrameStatus {
  uint status_flags;
  uint status_instance;
  uint status_redone;  // vertex rows the second skinning dispatch redid
};

layout(std430, set = 0, binding = 21) readonly buffer Layers { LayerRec layers[]; };
layout(set = 0, binding = 22) uniform samplerBuffer masks;
layout(set = 0, binding = 23) uniform samplerBuffer reference_poses;
// Culled frames (docs/gpu.md, "Culling and LOD"), written by cull.comp: per cull segment (a pass's
// skinned instances of one mesh, ranked in chunk order) the visible ranks from the segment's
// list_base (chunk texel 2.y of its first chunk, a multiple of 32), in no particular order, 4 per
// texel; from texel pc.cull_rows + list_base, skin.comp's rows of the segment: {first rank, mask
// of the visible ranks first..first + 31, of the next 32, their count (<= 16)}, in rank order; per
// segment 2 texels, texel 0 = {visible count, skin_matrices' indirect dispatch}, texel 1 = {skin's
// indirect dispatch (x, rows, 1), rows}; and the instance of each rank.
layout(set = 0, binding = 24) uniform usamplerBuffer cull_list;
// Entry e of the visible-rank list.
uint cull_list_entry(uint e) {
  uvec4 q = texelFetch(cull_list, int(e >> 2u));
  uint c = e & 3u;
  return c < 2u ? (c == 0u ? q.x : q.y) : (c == 2u ? q.z : q.w);
}
layout(set = 0, binding = 25) uniform usamplerBuffer cull_segments;
layout(set = 0, binding = 26) uniform usamplerBuffer cull_order;
#define NO_SEGMENT 0xffffffffu
// The skinning redo list (docs/conventions.md, "Singular joints"): skin.comp's first dispatch computes only the
// regular formula and appends each vertex row it could not finish that way (SPEC 3's fallback
// cases) to its region; the second dispatch, indirect over the region, redoes those rows with the
// full formula. Per region a header of 4 words at flag_header: {x, y, z} a
// VkDispatchIndirectCommand (zeroed before the frame, filled by the appends), then the entry
// count; entries from flag_base, 2 words each: vertex, row of the first dispatch.
layout(std430, set = 0, binding = 27) buffer SkinFlags { uint skin_flags[]; };
#define FLAG_COUNT 3u
// IK requests (SPEC 13; GpuIk in records.hpp): written by the host, `result` by ik.comp.
struct IkRec {
  uint type;  // IK_AIM | IK_HAS_MID_AXIS (ik.glsl)
  uint start, mid, end;  // evaluator joint order; aim: all three the aimed joint
  uint list_base, list_count;  // the subtree in ik_lists
  uint result;  // IK_REACHED | IK_STRAIGHT
  uint pad;
  vec4 target;  // w = weight
  vec4 pole;    // aim: w = cos of half the largest turn; foot lock: (the unlocked end, flags)
  vec4 axis;    // mid_axis (two_bone, w = soften) or forward (aim)
  vec4 up;
  vec4 offset;
  vec4 twist;   // (sin(t / 2), cos(t / 2), t != 0, 0)
};
layout(std430, set = 0, binding = 28) buffer IkRequests { IkRec iks[]; };
// Per instance (first IkRec, count), then every request's subtree: joint | tag << IK_TAG_SHIFT,
// then the per-frame work lists of ik.comp (written by its step dispatch, headers zeroed per frame).
layout(std430, set = 0, binding = 29) buffer IkLists { uint ik_lists[]; };
// The IkRec records again, as 8 uvec4 texels each (ik.comp's reads: branch-free gathers).
layout(set = 0, binding = 30) uniform usamplerBuffer ik_texels;
// The InstanceRec records again, as 8 uvec4 texels each (ik.comp's per-lane reads: a mat4 from
// the storage binding is 16 loops over the lanes on lavapipe). Texel 1: local_w, world_w,
// local_r, world_r; texels 4-7: the root transform's columns.
layout(set = 0, binding = 31) uniform usamplerBuffer instance_texels;
uvec4 instance_texel(uint i, uint n) { return texelFetch(instance_texels, int(8u * i + n)); }
mat4 instance_root(uint i) {
  return mat4(uintBitsToFloat(instance_texel(i, 4u)), uintBitsToFloat(instance_texel(i, 5u)),
              uintBitsToFloat(instance_texel(i, 6u)), uintBitsToFloat(instance_texel(i, 7u)));
}

layout(push_constant) uniform Push {
  uint first_instance;  // this pass's instances: [first_instance, first_instance + instance_count)
  uint instance_count;
  uint group_base;      // first chunk (skin) or first instance (level composition) of this dispatch
  uint group_count;
  // The block of loop work of this dispatch (joints, skin joints or hierarchy levels): kernels
  // are split into dispatches so that no lane's loops reach a driver's iteration bound
  // (lavapipe: 65,535 in total per lane, shared/LAVAPIPE.md). The host sizes the blocks.
  uint block_first;
  uint block_count;
  uint segment;  // NO_SEGMENT, or the cull segment an indirect skin_matrices / skin dispatch runs
  // Skin dispatches: the word of their redo region's header and of its first entry in skin_flags,
  // and (tests) non-zero to send every vertex row to the second dispatch.
  uint flag_header;
  uint flag_base;
  uint redo_all;
  uint cull_rows;  // culled skin dispatches: the texel of the rows in cull_list (Culler::row_texel_base)
} pc;

#define STATUS_WORLD 1u     // a joint world matrix is not finite
#define STATUS_SKINMAT 2u   // a skinning matrix (world * inverse_bind) is not finite
#define STATUS_VERTEX 4u    // a skinned position, normal or tangent is not finite

// Non-finite detection without float compares (which fast-math may fold away): the exponent
// bits of Inf and NaN are all ones. Kernels keep a running max of exponents and test it once.
uvec4 exponent_bits(vec4 v) { return floatBitsToUint(v) & 0x7f800000u; }
bool has_non_finite(uvec4 exponent_max) { return any(equal(exponent_max, uvec4(0x7f800000u))); }
void report_non_finite(uint flag, uint instance) {
  atomicOr(status_flags, flag);
  atomicMin(status_instance, instance);
}

// Texels per skin joint in skinmat: linear blend, the 3 rows of J = world * inverse_bind; dual
// quaternion, real, dual and the 3 columns of the polar stretch.
#define SKINMAT_TEXELS_LB 3u
#define SKINMAT_TEXELS_DQ 4u

#endif
