// SPDX-License-Identifier: MIT
#version 450
#extension GL_GOOGLE_include_directive : require
// Stages 1 and 2a fused (ComposeScheme::InstancePerLane, the default): one instance per lane
// walks its joints in parent-before-child order, samples each joint and composes it onto its
// parent's world matrix, writing only the world matrices: no locals round trip through memory.
// For most joints of real skeletons (chains) the parent is the previous joint, kept in registers.
// A dispatch walks joints [block_first, block_first + block_count) (see common.glsl): the next
// block picks the parent chain up from world_out.
#include "common.glsl"
#include "quat.glsl"
#include "sampling.glsl"
#include "layers.glsl"

#ifdef PACKED_WORLD_STORES
#include "packed.glsl"
// The same bytes as world_out, 32 per element: a world matrix takes 2 stores instead of 4.
layout(std430, set = 0, binding = 8) buffer WorldOutPairs { u64vec4 world_out_pairs[]; };
#endif

mat4 load_world(uint o) { return mat4(world_out[o], world_out[o + 1u], world_out[o + 2u], world_out[o + 3u]); }

// world(j) = world(parent) * T R S, stored; `previous` becomes world(j).
void compose_joint(uint joint_base, uint j, uint ww, mat4 root, vec4 translation, vec4 rotation, vec4 scale,
                   inout mat4 previous, inout uvec4 exponents) {
  mat4 local = trs_matrix(translation.xyz, rotation, scale.xyz);
  int parent = texelFetch(parents, int(joint_base + j)).x;
  mat4 p = root;
  if (parent == int(j) - 1) {
    p = previous;
  } else if (parent >= 0) {
    p = load_world(ww + uint(parent) * 4u);
  }
  mat4 w = affine_mul(p, local);
  uint o = ww + j * 4u;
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
  // Columns 0-2 have w = 0 and column 3 has w = 1, so one max per column covers all 12 values.
  exponents = max(max(exponent_bits(w[0]), exponent_bits(w[1])), max(exponent_bits(w[2]), exponents));
  exponents = max(exponents, exponent_bits(w[3]));
  previous = w;
}

void main() {
  uint lane = gl_GlobalInvocationID.x;
  if (lane >= pc.instance_count) return;
  uint i = pc.first_instance + lane;
  uint joint_base = instances[i].joint_base;
  uint joint_count = instances[i].joint_count;
  uint first = pc.block_first;
  if (first >= joint_count) return;
  uint end = min(joint_count, first + pc.block_count);
  uint track_base = instances[i].track_base;
  uint ww = instances[i].world_w;
  float t = instances[i].time;
  mat4 root = instances[i].world;
  mat4 previous = first == 0u ? root : load_world(ww + (first - 1u) * 4u);
  uvec4 exponents = uvec4(0u);
  vec4 translation, rotation, scale;
  // Separate loops for the two clip layouts (see sample.comp), and for layer stacks (only in the
  // LAYERED pipeline: the branch is compiled away elsewhere).
  if (LAYERED && instances[i].layer_count > 0u) {
    load_layers(i);
    uint flags = instances[i].flags;
    if ((flags & INSTANCE_LAYERS_LINEAR) != 0u) {
      for (uint j = first; j < end; ++j) {
        blend_joint(joint_base, j, LAYERS_DENSE_LINEAR, translation, rotation, scale);
        compose_joint(joint_base, j, ww, root, translation, rotation, scale, previous, exponents);
      }
    } else if ((flags & INSTANCE_LAYERS_DENSE) != 0u) {
      for (uint j = first; j < end; ++j) {
        blend_joint(joint_base, j, LAYERS_DENSE, translation, rotation, scale);
        compose_joint(joint_base, j, ww, root, translation, rotation, scale, previous, exponents);
      }
    } else {
      for (uint j = first; j < end; ++j) {
        blend_joint(joint_base, j, LAYERS_ANY, translation, rotation, scale);
        compose_joint(joint_base, j, ww, root, translation, rotation, scale, previous, exponents);
      }
    }
  } else if ((instances[i].flags & INSTANCE_DENSE_LINEAR) != 0u) {
    // The usual exporter output: no step / cubic code (lavapipe runs every side of a branch).
    uvec4 d0 = texelFetch(tracks, int(track_base * 2u));
    uint values_per_track = dense_values_per_track(d0);
    KeySpan span = locate(d0, track_base, t);
    for (uint j = first; j < end; ++j) {
      sample_dense_joint_linear(d0, values_per_track, j, span, translation, rotation, scale);
      compose_joint(joint_base, j, ww, root, translation, rotation, scale, previous, exponents);
    }
  } else if ((instances[i].flags & INSTANCE_DENSE_CLIP) != 0u) {
    uvec4 d0 = texelFetch(tracks, int(track_base * 2u));
    uint values_per_track = dense_values_per_track(d0);
    KeySpan span = locate(d0, track_base, t);
    for (uint j = first; j < end; ++j) {
      sample_dense_joint(d0, values_per_track, j, span, translation, rotation, scale);
      compose_joint(joint_base, j, ww, root, translation, rotation, scale, previous, exponents);
    }
  } else {
    KeySpan span = KeySpan(0u, 0.0, 0.0, true);
    uint span_times = 0xffffffffu;
    for (uint j = first; j < end; ++j) {
      uint tr = track_base + j * 3u;
      uint rest_texel = (joint_base + j) * 3u;
      translation = sample_generic(tr, t, rest_texel, false, span, span_times);
      rotation = sample_generic(tr + 1u, t, rest_texel + 1u, true, span, span_times);
      scale = sample_generic(tr + 2u, t, rest_texel + 2u, false, span, span_times);
      compose_joint(joint_base, j, ww, root, translation, rotation, scale, previous, exponents);
    }
  }
  if (has_non_finite(exponents)) report_non_finite(STATUS_WORLD, i);
}
