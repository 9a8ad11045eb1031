// SPDX-License-Identifier: MIT
#version 450
// Frustum culling of skinned instances (docs/gpu.md, "Culling and LOD"; the CPU reference is
// cpu::linear_blend_bounds + cpu::bounds_in_frustum). One lane per instance maps its mesh's joint
// spheres (joint space) by the joint world matrices the pose stage wrote, keeps their box, and in
// the dispatch that reaches its last joint grows the box (weight slack, float padding), tests it
// against the frustum planes and appends the instance to the visible list. Skin joints
// [block_first, block_first + block_count) per dispatch keep the per-lane loop under kLoopBudget;
// a lane carries its partial box from one dispatch to the next in `boxes`. The FINISH pass (one
// lane) turns the count into a VkDispatchIndirectCommand.
layout(local_size_x = 64) in;

// Per instance: x = vec4 index of joint 0's world matrix in `world`, y = mesh record, z = cull
// segment of an evaluator frame (NO_SEGMENT: none), w = the instance's rank in it.
layout(std430, set = 0, binding = 0) readonly buffer Instances { uvec4 instances[]; };
// Per mesh: x = first joint sphere, y = skin joint count, z = float bits of the weight slack.
layout(std430, set = 0, binding = 1) readonly buffer Meshes { uvec4 meshes[]; };
layout(set = 0, binding = 2) uniform samplerBuffer world;     // column-major mat4 per joint
layout(set = 0, binding = 3) uniform samplerBuffer spheres;   // joint-space centre, radius (< 0: unused)
layout(set = 0, binding = 4) uniform usamplerBuffer sphere_joints;  // skeleton joint of each sphere
// Per instance 2 texels: box min (w = 1 if a matrix was not finite), box max; the final box
// after the last dispatch (padding included).
layout(std430, set = 0, binding = 5) buffer Boxes { vec4 boxes[]; };
layout(std430, set = 0, binding = 6) buffer Visible {
  uint visible_count;
  uint dispatch_x, dispatch_y, dispatch_z;  // VkDispatchIndirectCommand at byte offset 4
  uint unbounded_count;                     // visible only because their bounds do not exist
  uint pad0, pad1, pad2;
  uint visible[];                           // instance indices, in no particular order
};
// Evaluator frames (docs/gpu.md, "Culling and LOD"): per instance 1 = visible (host-mapped, read after
// the fence); per segment {visible count, skin_matrices' VkDispatchIndirectCommand}, {skin's
// VkDispatchIndirectCommand, rows}; the segment's static {list_base, vertex workgroups, ranks};
// the visible ranks of each segment from its list_base, then the rank masks and skin.comp's rows.
layout(std430, set = 0, binding = 7) writeonly buffer Flags { uint flags[]; };
layout(std430, set = 0, binding = 8) buffer Segments { uvec4 segments[]; };
layout(std430, set = 0, binding = 9) readonly buffer SegmentInfo { uvec4 segment_info[]; };
// Also from window_base W the segments' visible-rank masks (32 ranks per word, a segment's from W +
// list_base / 32; zeroed by the host) and then skin.comp's rows (common.glsl's cull_list).
layout(std430, set = 0, binding = 10) buffer SegmentList { uint segment_list[]; };
#define NO_SEGMENT 0xffffffffu
#define CHUNK_INSTANCES 16u

layout(push_constant) uniform Push {
  vec4 planes[6];  // xyz unit normal, w = d: inside where dot(n, p) + d >= 0
  uint instance_count;
  uint block_first;
  uint block_count;
  uint finish;         // 1: the FINISH pass
  uint group_divisor;  // visible instances per indirect workgroup
  uint segment_count;  // evaluator frames: cull segments, 0 for a standalone cull
  uint segment_divisor;  // skin_matrices' workgroup size
  uint window_base;      // evaluator frames: W, a multiple of 128; the rows follow at W + W / 32
} pc;

// cpu::kBoundsPadding.
const float BOUNDS_PADDING = 1e-4;

// cpu::spectral_norm_bound: sqrt(min(trace(G), max row sum |G|)), G = A^T A.
float spectral_norm_bound(mat3 a) {
  vec3 d = vec3(dot(a[0], a[0]), dot(a[1], a[1]), dot(a[2], a[2]));
  vec3 o = abs(vec3(dot(a[0], a[1]), dot(a[0], a[2]), dot(a[1], a[2])));
  float rows = max(d.x + o.x + o.y, max(d.y + o.x + o.z, d.z + o.y + o.z));
  return sqrt(min(d.x + d.y + d.z, rows));
}

// One of skin.comp's rows: {first rank, mask of ranks first..first + 31, of the next 32, count}.
void write_row(uint at, uvec4 row) {
  segment_list[at] = row.x;
  segment_list[at + 1u] = row.y;
  segment_list[at + 2u] = row.z;
  segment_list[at + 3u] = row.w;
}

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (pc.finish != 0u) {
    if (i == 0u) {
      dispatch_x = (visible_count + pc.group_divisor - 1u) / pc.group_divisor;
      dispatch_y = 1u;
      dispatch_z = 1u;
    }
    if (i < pc.segment_count) {
      uint n = segments[2u * i].x;
      segments[2u * i] = uvec4(n, (n + pc.segment_divisor - 1u) / pc.segment_divisor, 1u, 1u);
      // skin.comp's rows, in rank order: runs of up to CHUNK_INSTANCES visible ranks within 64
      // consecutive ones, each {first rank, mask of ranks first..first + 31, of the next 32, count}.
      // One loop over the visible ranks (the host caps a segment at kMaxCullSegment ranks).
      uint list_base = segment_info[i].x, ranks = segment_info[i].z;
      uint masks = pc.window_base + list_base / 32u, row_words = pc.window_base + pc.window_base / 32u + 4u * list_base;
      uint rows = 0u, first = 0u, lo = 0u, hi = 0u, in_row = 0u, word = 0u, bits = 0u;
      uint words = (ranks + 31u) / 32u;
      while (word < words || bits != 0u) {
        if (bits == 0u) {
          bits = segment_list[masks + word];
          ++word;
          continue;
        }
        uint r = 32u * (word - 1u) + uint(findLSB(bits));
        bits &= bits - 1u;
        if (in_row == CHUNK_INSTANCES || (in_row != 0u && r >= first + 64u)) {
          write_row(row_words + 4u * rows, uvec4(first, lo, hi, in_row));
          ++rows;
          in_row = 0u;
        }
        if (in_row == 0u) {
          first = r;
          lo = 0u;
          hi = 0u;
        }
        uint offset = r - first;
        if (offset < 32u) {
          lo |= 1u << offset;
        } else {
          hi |= 1u << (offset - 32u);
        }
        ++in_row;
      }
      if (in_row != 0u) {
        write_row(row_words + 4u * rows, uvec4(first, lo, hi, in_row));
        ++rows;
      }
      segments[2u * i + 1u] = uvec4(segment_info[i].y, rows, 1u, rows);
    }
    return;
  }
  if (i >= pc.instance_count) return;
  uvec4 inst = instances[i];
  uvec4 mesh = meshes[inst.y];
  uint count = mesh.y;
  uint first = pc.block_first;
  // A mesh record without joints (a skin without joints, or no mesh) has no bound: the instance
  // is decided in the first dispatch, visible and counted as unbounded.
  if (first >= max(count, 1u)) return;
  uint end = min(count, first + pc.block_count);
  vec3 lo = vec3(3.0e38), hi = vec3(-3.0e38);
  uint exponents = 0u;
  if (first > 0u) {
    vec4 a = boxes[2u * i], b = boxes[2u * i + 1u];
    lo = a.xyz;
    hi = b.xyz;
    exponents = a.w != 0.0 ? 0x7f800000u : 0u;
  }
  for (uint k = first; k < end; ++k) {
    vec4 s = texelFetch(spheres, int(mesh.x + k));
    uint w = inst.x + texelFetch(sphere_joints, int(mesh.x + k)).x * 4u;
    mat4 m = mat4(texelFetch(world, int(w)), texelFetch(world, int(w + 1u)), texelFetch(world, int(w + 2u)),
                  texelFetch(world, int(w + 3u)));
    // Integer exponent tests survive fast-math (common.glsl's rule): all bits set is Inf or NaN.
    uvec4 e = max(max(floatBitsToUint(m[0]) & 0x7f800000u, floatBitsToUint(m[1]) & 0x7f800000u),
            max(floatBitsToUint(m[2]) & 0x7f800000u, floatBitsToUint(m[3]) & 0x7f800000u));
    vec3 c = (m * vec4(s.xyz, 1.0)).xyz;
    float r = spectral_norm_bound(mat3(m)) * s.w;
    if (s.w >= 0.0) {
      exponents = max(exponents, max(max(e.x, e.y), max(e.z, e.w)));
      lo = min(lo, c - vec3(r));
      hi = max(hi, c + vec3(r));
    }
  }
  bool bad = exponents == 0x7f800000u || count == 0u;
  if (end < count) {
    boxes[2u * i] = vec4(lo, bad ? 1.0 : 0.0);
    boxes[2u * i + 1u] = vec4(hi, 0.0);
    return;
  }
  // cpu::finish: the box's circumsphere, grown by (slack + padding) * (|centre| + radius).
  vec3 centre = (lo + hi) * 0.5;
  float radius = length(hi - lo) * 0.5;
  float grow = (uintBitsToFloat(mesh.z) + BOUNDS_PADDING) * (length(centre) + radius);
  lo -= vec3(grow);
  hi += vec3(grow);
  radius += grow;
  bad = bad || !(lo.x <= hi.x && lo.y <= hi.y && lo.z <= hi.z) || (floatBitsToUint(radius) & 0x7f800000u) == 0x7f800000u;
  bool inside = true;
  for (int p = 0; p < 6; ++p) {
    vec4 plane = pc.planes[p];
    // The box corner farthest along the normal (cpu::aabb_in_frustum), and the sphere test.
    vec3 corner = mix(lo, hi, greaterThanEqual(plane.xyz, vec3(0.0)));
    // Float rounding of the distances themselves: a few ulps of their terms.
    float slop = 1e-6 * (abs(dot(plane.xyz, corner)) + abs(plane.w));
    if (dot(plane.xyz, corner) + plane.w < -slop) inside = false;
    if (dot(plane.xyz, centre) + plane.w < -radius - slop) inside = false;
  }
  boxes[2u * i] = vec4(lo, bad ? 1.0 : 0.0);
  boxes[2u * i + 1u] = vec4(hi, radius);
  if (bad) atomicAdd(unbounded_count, 1u);
  bool keep = inside || bad;
  if (keep) visible[atomicAdd(visible_count, 1u)] = i;
  if (pc.segment_count != 0u) {
    flags[i] = keep ? 1u : 0u;
    if (keep && inst.z != NO_SEGMENT) {
      uint list_base = segment_info[inst.z].x;
      segment_list[list_base + atomicAdd(segments[2u * inst.z].x, 1u)] = inst.w;
      // For skin.comp's rows (the FINISH pass): the rank's bit in the segment's mask.
      atomicOr(segment_list[pc.window_base + list_base / 32u + inst.w / 32u], 1u << (inst.w % 32u));
    }
  }
}
