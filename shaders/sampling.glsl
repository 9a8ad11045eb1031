// SPDX-License-Identifier: MIT
// Clip sampling shared by sample.comp and pose.comp: key lookup over each track's own times (a
// rate guess where the keys are near uniform), step / lerp / shortest-arc slerp / cubic Hermite,
// exactly as cpu::sample_track. Needs common.glsl and quat.glsl.
#ifndef VKSKIN_SAMPLING_GLSL
#define VKSKIN_SAMPLING_GLSL

#define INTERP_STEP 0u
#define INTERP_LINEAR 1u
#define INTERP_CUBIC 2u
#define TRACK_UNIFORM 0x100u

// Index k of the key at or before t, for first < t < last (the CPU reference's upper_bound - 1).
uint find_key(uvec4 d, uint track, float t) {
  uint n = d.z;
  uint lo = 0u, hi = n - 1u;  // invariant: times[lo] <= t < times[hi]
  if ((d.w & TRACK_UNIFORM) != 0u) {
    // Near-uniform keys: guess from the rate, then step to the exact answer (the host checked
    // that the guess is within one key).
    uvec4 p = texelFetch(tracks, int(track * 2u + 1u));
    float guess = floor((t - uintBitsToFloat(p.x)) * uintBitsToFloat(p.y));
    uint k = uint(clamp(guess, 0.0, float(n - 2u)));
    if (t < texelFetch(key_times, int(d.x + k)).x) k -= 1u;
    else if (t >= texelFetch(key_times, int(d.x + k + 1u)).x) k += 1u;
    return k;
  }
  while (hi - lo > 1u) {
    uint mid = (lo + hi) >> 1u;
    if (texelFetch(key_times, int(d.x + mid)).x <= t) lo = mid;
    else hi = mid;
  }
  return lo;
}

vec4 key_value(uint i) { return texelFetch(key_values, int(i)); }
float key_time(uint i) { return texelFetch(key_times, int(i)).x; }

// Where t falls in a track's key times: key k and the fraction u towards key k + 1, or exactly
// key k (before the first key, after the last, or a single key). It depends on the times only,
// so tracks that share their times share it.
struct KeySpan {
  uint k;
  float u;
  float dt;    // time from key k to key k + 1 (cubic tangents scale by it)
  bool exact;  // the value is key k itself
};

KeySpan locate(uvec4 d, uint track, float t) {
  uint n = d.z;
  if (n == 1u || t <= key_time(d.x)) return KeySpan(0u, 0.0, 0.0, true);
  if (t >= key_time(d.x + n - 1u)) return KeySpan(n - 1u, 0.0, 0.0, true);
  uint k = find_key(d, track, t);
  float t0 = key_time(d.x + k);
  float dt = key_time(d.x + k + 1u) - t0;
  return KeySpan(k, (t - t0) / dt, dt, false);
}

// The value of a non-empty track (descriptor d) at a located span.
vec4 interpolate(uvec4 d, KeySpan span, bool is_rotation) {
  uint interp = d.w & 0xffu;
  bool cubic = interp == INTERP_CUBIC;
  uint stride = cubic ? 3u : 1u;
  uint vbase = d.y + (cubic ? 1u : 0u);
  vec4 a = key_value(vbase + span.k * stride);
  if (span.exact || interp == INTERP_STEP) return a;
  vec4 b = key_value(vbase + (span.k + 1u) * stride);
  if (interp == INTERP_LINEAR) return is_rotation ? slerp_shortest(a, b, span.u) : a + (b - a) * span.u;
  // glTF 2.0 Appendix C: out-tangent of key k, in-tangent of key k + 1, scaled by the interval.
  vec4 m0 = key_value(d.y + 3u * span.k + 2u) * span.dt;
  vec4 m1 = key_value(d.y + 3u * (span.k + 1u)) * span.dt;
  vec4 h = hermite(a, m0, b, m1, span.u);
  return is_rotation ? normalize(h) : h;
}

// A track of the generic layout: read its descriptor; reuse the last key search while
// consecutive tracks share their times (the host stores equal times once).
vec4 sample_generic(uint track, float t, uint rest_texel, bool is_rotation, inout KeySpan span, inout uint span_times) {
  uvec4 d = texelFetch(tracks, int(track * 2u));
  if (d.z == 0u) return texelFetch(rest, int(rest_texel));
  if (d.x != span_times) {
    span = locate(d, track, t);
    span_times = d.x;
  }
  return interpolate(d, span, is_rotation);
}

// Joint j of a dense clip (INSTANCE_DENSE_CLIP): every track present, one shared set of key
// times, one interpolation, values track after track. d0 is the first track's descriptor and
// `span` the instance's one key search; track places are computed, not read.
uint dense_values_per_track(uvec4 d0) { return d0.z * ((d0.w & 0xffu) == INTERP_CUBIC ? 3u : 1u); }

void sample_dense_joint(uvec4 d0, uint values_per_track, uint j, KeySpan span, out vec4 translation,
                        out vec4 rotation, out vec4 scale) {
  uint v = d0.y + j * 3u * values_per_track;
  translation = interpolate(uvec4(d0.x, v, d0.zw), span, false);
  rotation = interpolate(uvec4(d0.x, v + values_per_track, d0.zw), span, true);
  scale = interpolate(uvec4(d0.x, v + 2u * values_per_track, d0.zw), span, false);
}

// sample_dense_joint for a LINEAR dense clip, the same arithmetic as interpolate() without the
// step and cubic code (lavapipe runs every side of a branch).
void sample_dense_joint_linear(uvec4 d0, uint values_per_track, uint j, KeySpan span, out vec4 translation,
                               out vec4 rotation, out vec4 scale) {
  uint v = d0.y + j * 3u * values_per_track + span.k;
  uint next = span.exact ? 0u : 1u;  // key k + 1 exists unless the span is exact
  vec4 ta = key_value(v), ra = key_value(v + values_per_track), sa = key_value(v + 2u * values_per_track);
  vec4 tb = key_value(v + next), rb = key_value(v + values_per_track + next);
  vec4 sb = key_value(v + 2u * values_per_track + next);
  translation = span.exact ? ta : ta + (tb - ta) * span.u;
  rotation = span.exact ? ra : slerp_shortest(ra, rb, span.u);
  scale = span.exact ? sa : sa + (sb - sa) * span.u;
}

#endif
