// SPDX-License-Identifier: MIT
// Layer stacks (SPEC 9) for the pose stage: pose.comp (InstancePerLane) and sample.comp (the
// two-pass schemes) blend an instance's layers per joint exactly as cpu::sample_layer_stack does.
// Compiled in only where the pipeline's LAYERED specialization constant is true, so that batches
// without stacks run the single-clip kernel unchanged. Needs common.glsl, quat.glsl, sampling.glsl.
#ifndef VKSKIN_LAYERS_GLSL
#define VKSKIN_LAYERS_GLSL

layout(constant_id = 5) const bool LAYERED = false;

// The lane's stack, read once per instance (per-lane storage-buffer reads are loops on lavapipe):
// per layer its record, and for a dense clip its first track descriptor and its one key search.
uvec4 layer_rec[MAX_LAYERS];   // track_base, flags, time bits, weight bits
uvec2 layer_refs[MAX_LAYERS];  // mask_base, ref_base
uvec4 layer_d0[MAX_LAYERS];
KeySpan layer_span[MAX_LAYERS];
uint layer_n = 0u;
uint normal_n = 0u;  // normal layers come first (frame plan), then the additive ones

void load_layers(uint i) {
  uint base = instances[i].layer_base;
  layer_n = min(instances[i].layer_count, MAX_LAYERS);
  normal_n = min(instances[i].flags >> INSTANCE_NORMAL_SHIFT, layer_n);
  for (uint k = 0u; k < layer_n; ++k) {
    LayerRec l = layers[base + k];
    layer_rec[k] = uvec4(l.track_base, l.flags, floatBitsToUint(l.time), floatBitsToUint(l.weight));
    layer_refs[k] = uvec2(l.mask_base, l.ref_base);
    layer_span[k] = KeySpan(0u, 0.0, 0.0, true);
    layer_d0[k] = uvec4(0u);
    if ((l.flags & LAYER_DENSE_CLIP) != 0u) {
      uvec4 d0 = texelFetch(tracks, int(l.track_base * 2u));
      layer_d0[k] = d0;
      layer_span[k] = locate(d0, l.track_base, l.time);
    }
  }
}

// weight * mask[j] of layer k.
float layer_joint_weight(uint k, uint j) {
  float w = uintBitsToFloat(layer_rec[k].w);
  uint mask_base = layer_refs[k].x;
  return mask_base == LAYER_NO_MASK ? w : w * texelFetch(masks, int(mask_base + j)).x;
}

// Layer k's clip at joint j, with the single-clip sampler (dense: the layer's one key search).
// `kind` is a literal at each call: lavapipe runs both sides of a branch, so the instance's loops
// exist three times: any clips, dense clips only (INSTANCE_LAYERS_DENSE), dense LINEAR only.
#define LAYERS_ANY 0u
#define LAYERS_DENSE 1u
#define LAYERS_DENSE_LINEAR 2u
void sample_layer(uint k, uint joint_base, uint j, uint kind, out vec4 translation, out vec4 rotation,
                  out vec4 scale) {
  if (kind == LAYERS_DENSE_LINEAR) {
    uvec4 d0 = layer_d0[k];
    sample_dense_joint_linear(d0, dense_values_per_track(d0), j, layer_span[k], translation, rotation, scale);
    return;
  }
  if (kind == LAYERS_DENSE || (layer_rec[k].y & LAYER_DENSE_CLIP) != 0u) {
    uvec4 d0 = layer_d0[k];
    sample_dense_joint(d0, dense_values_per_track(d0), j, layer_span[k], translation, rotation, scale);
    return;
  }
  float t = uintBitsToFloat(layer_rec[k].z);
  KeySpan span = KeySpan(0u, 0.0, 0.0, true);
  uint span_times = 0xffffffffu;
  uint tr = layer_rec[k].x + j * 3u;
  uint rest_texel = (joint_base + j) * 3u;
  translation = sample_generic(tr, t, rest_texel, false, span, span_times);
  rotation = sample_generic(tr + 1u, t, rest_texel + 1u, true, span, span_times);
  scale = sample_generic(tr + 2u, t, rest_texel + 2u, false, span, span_times);
}

// SPEC 9 at joint j. Normal layers: w_i = weight_i * mask_i[j], W = sum w_i; the rest joins with
// 1 - W when W < 1, else the sums are divided by W; rotation = normalize(sum s_i w_i q_i) with
// s_i aligning q_i to the first term of non-zero weight. A joint with a single term takes it as
// sampled (bit for bit, as the CPU reference). A layer of weight 0 at j is not sampled: the
// layers to sample are bits of `pending`, visited lowest first (stack order) by do-while loops,
// not tested by a branch. gallivm runs both sides of every branch, but leaves a loop once no
// lane is active at its end: a do-while runs as many bodies as the busiest lane needs (at least
// one), where a loop testing at the top runs one more with no lane active (README Performance).
void blend_joint(uint joint_base, uint j, uint kind, out vec4 translation, out vec4 rotation, out vec4 scale) {
  float total = 0.0;
  uint pending = 0u;
  for (uint k = 0u; k < layer_n; ++k) {
    float w = layer_joint_weight(k, j);
    if (k < normal_n) total += w;
    pending |= (w > 0.0 ? 1u : 0u) << k;
  }
  uint additive = pending & ~((1u << normal_n) - 1u);
  pending &= (1u << normal_n) - 1u;
  uint terms = 0u;
  vec4 t_sum = vec4(0.0), s_sum = vec4(0.0), q_sum = vec4(0.0), q_first = vec4(0.0);
  vec4 t1 = vec4(0.0), r1 = vec4(0.0, 0.0, 0.0, 1.0), s1 = vec4(1.0);
  if (pending != 0u) do {
    uint k = uint(findLSB(pending));
    pending &= pending - 1u;
    float w = layer_joint_weight(k, j);
    vec4 t, r, s;
    sample_layer(k, joint_base, j, kind, t, r, s);
    if (terms == 0u) {
      q_first = r;
      t1 = t;
      r1 = r;
      s1 = s;
    }
    t_sum += w * t;
    s_sum += w * s;
    q_sum += (dot(r, q_first) >= 0.0 ? w : -w) * r;
    ++terms;
  } while (pending != 0u);
  if (total < 1.0) {
    uint rest_texel = (joint_base + j) * 3u;
    vec4 t = texelFetch(rest, int(rest_texel)), r = texelFetch(rest, int(rest_texel + 1u));
    vec4 s = texelFetch(rest, int(rest_texel + 2u));
    float w = 1.0 - total;
    if (terms == 0u) {
      q_first = r;
      t1 = t;
      r1 = r;
      s1 = s;
    }
    t_sum += w * t;
    s_sum += w * s;
    q_sum += (dot(r, q_first) >= 0.0 ? w : -w) * r;
    ++terms;
    total = 1.0;
  }
  if (terms == 1u) {
    translation = t1;
    rotation = r1;
    scale = s1;
  } else {
    translation = t_sum / total;
    scale = s_sum / total;
    // dot(q_sum, q_first) >= w_first > 0: never zero.
    rotation = normalize(q_sum);
  }

  // Additive layers in stack order: t += w (t_a - t_r); r = r * slerp(identity, conj(r_r) r_a, w)
  // on the shorter arc; s *= 1 + w (s_a / s_r - 1), factor 1 where s_r is 0. A component whose
  // sample equals its reference is left untouched (as the CPU reference).
  if (additive != 0u) do {
    uint k = uint(findLSB(additive));
    additive &= additive - 1u;
    float w = layer_joint_weight(k, j);
    vec4 ta, ra, sa;
    sample_layer(k, joint_base, j, kind, ta, ra, sa);
    uint ref_texel = layer_refs[k].y + j * 3u;
    vec3 tr = texelFetch(reference_poses, int(ref_texel)).xyz;
    vec4 rr = texelFetch(reference_poses, int(ref_texel + 1u));
    vec3 sr = texelFetch(reference_poses, int(ref_texel + 2u)).xyz;
    if (any(notEqual(ta.xyz, tr))) translation.xyz += w * (ta.xyz - tr);
    if (any(notEqual(ra, rr))) {
      // slerp_shortest flips d where d.w = dot(identity, d) < 0: the shorter arc.
      vec4 d = quat_mul(quat_conjugate(rr), ra);
      rotation = quat_mul(rotation, slerp_shortest(vec4(0.0, 0.0, 0.0, 1.0), d, w));
    }
    bvec3 zero = equal(sr, vec3(0.0));
    vec3 factor = 1.0 + w * (sa.xyz / mix(sr, vec3(1.0), zero) - 1.0);
    bvec3 apply = bvec3(!zero.x && sa.x != sr.x, !zero.y && sa.y != sr.y, !zero.z && sa.z != sr.z);
    scale.xyz = mix(scale.xyz, scale.xyz * factor, apply);
  } while (additive != 0u);
}

#endif
