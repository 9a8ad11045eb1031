// SPDX-License-Identifier: MIT
#version 450
#extension GL_GOOGLE_include_directive : require
// Stage 1 (the two-pass schemes): sample every joint's T, R, S into locals. One instance per lane
// walking its joints in order, joints [block_first, block_first + block_count) per dispatch. The
// default scheme fuses this with the composition (pose.comp).
#include "common.glsl"
#include "quat.glsl"
#include "sampling.glsl"
#include "layers.glsl"

void store_local(uint o, vec4 translation, vec4 rotation, vec4 scale) {
  locals_out[o] = vec4(translation.xyz, 0.0);
  locals_out[o + 1u] = rotation;
  locals_out[o + 2u] = vec4(scale.xyz, 0.0);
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
  uint out_base = instances[i].local_w;
  float t = instances[i].time;
  vec4 translation, rotation, scale;
  if (LAYERED && instances[i].layer_count > 0u) {
    load_layers(i);
    uint flags = instances[i].flags;
    if ((flags & INSTANCE_LAYERS_LINEAR) != 0u) {
      for (uint j = first; j < end; ++j) {
        blend_joint(joint_base, j, LAYERS_DENSE_LINEAR, translation, rotation, scale);
        store_local(out_base + j * 3u, translation, rotation, scale);
      }
    } else if ((flags & INSTANCE_LAYERS_DENSE) != 0u) {
      for (uint j = first; j < end; ++j) {
        blend_joint(joint_base, j, LAYERS_DENSE, translation, rotation, scale);
        store_local(out_base + j * 3u, translation, rotation, scale);
      }
    } else {
      for (uint j = first; j < end; ++j) {
        blend_joint(joint_base, j, LAYERS_ANY, translation, rotation, scale);
        store_local(out_base + j * 3u, translation, rotation, scale);
      }
    }
    return;
  }
  // Separate loops for the two clip layouts: a layout test inside one loop ran 3x slower on lavapipe.
  if ((instances[i].flags & INSTANCE_DENSE_CLIP) != 0u) {
    uvec4 d0 = texelFetch(tracks, int(track_base * 2u));
    uint values_per_track = dense_values_per_track(d0);
    KeySpan span = locate(d0, track_base, t);
    for (uint j = first; j < end; ++j) {
      sample_dense_joint(d0, values_per_track, j, span, translation, rotation, scale);
      store_local(out_base + j * 3u, translation, rotation, scale);
    }
    return;
  }
  KeySpan span = KeySpan(0u, 0.0, 0.0, true);
  uint span_times = 0xffffffffu;
  for (uint j = first; j < end; ++j) {
    uint tr = track_base + j * 3u;
    uint rest_texel = (joint_base + j) * 3u;
    translation = sample_generic(tr, t, rest_texel, false, span, span_times);
    rotation = sample_generic(tr + 1u, t, rest_texel + 1u, true, span, span_times);
    scale = sample_generic(tr + 2u, t, rest_texel + 2u, false, span, span_times);
    store_local(out_base + j * 3u, translation, rotation, scale);
  }
}
