#version 450
#extension GL_GOOGLE_include_directive : require
// Stage 1: sample every joint's T, R, S. One instance per lane walking its joints in order
// (measured fastest on lavapipe: per-lane texel gathers, no barriers).
#include "common.glsl"
#include "quat.glsl"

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

// Samples a vec3 (is_rotation false) or quaternion track; an empty track gives the rest value.
vec4 sample_track(uint track, float t, vec4 rest_value, bool is_rotation) {
  uvec4 d = texelFetch(tracks, int(track * 2u));
  uint n = d.z;
  if (n == 0u) return rest_value;
  uint interp = d.w & 0xffu;
  bool cubic = interp == INTERP_CUBIC;
  uint stride = cubic ? 3u : 1u;
  uint vbase = d.y + (cubic ? 1u : 0u);
  if (t <= texelFetch(key_times, int(d.x)).x) return key_value(vbase);
  if (t >= texelFetch(key_times, int(d.x + n - 1u)).x) return key_value(vbase + (n - 1u) * stride);
  uint k = find_key(d, track, t);
  float t0 = texelFetch(key_times, int(d.x + k)).x;
  float dt = texelFetch(key_times, int(d.x + k + 1u)).x - t0;
  float u = (t - t0) / dt;
  vec4 a = key_value(vbase + k * stride);
  if (interp == INTERP_STEP) return a;
  vec4 b = key_value(vbase + (k + 1u) * stride);
  if (interp == INTERP_LINEAR) return is_rotation ? slerp_shortest(a, b, u) : a + (b - a) * u;
  // glTF 2.0 Appendix C: out-tangent of key k, in-tangent of key k + 1, scaled by the interval.
  vec4 m0 = key_value(d.y + 3u * k + 2u) * dt;
  vec4 m1 = key_value(d.y + 3u * (k + 1u)) * dt;
  vec4 h = hermite(a, m0, b, m1, u);
  return is_rotation ? normalize(h) : h;
}

void main() {
  uint lane = gl_GlobalInvocationID.x;
  if (lane >= pc.instance_count) return;
  uint i = pc.first_instance + lane;
  uint joint_base = instances[i].joint_base;
  uint joint_count = instances[i].joint_count;
  uint track_base = instances[i].track_base;
  uint out_base = instances[i].local_w;
  float t = instances[i].time;
  for (uint j = 0u; j < joint_count; ++j) {
    uint gj = (joint_base + j) * 3u;
    uint tr = track_base + j * 3u;
    vec4 translation = sample_track(tr, t, texelFetch(rest, int(gj)), false);
    vec4 rotation = sample_track(tr + 1u, t, texelFetch(rest, int(gj + 1u)), true);
    vec4 scale = sample_track(tr + 2u, t, texelFetch(rest, int(gj + 2u)), false);
    uint o = out_base + j * 3u;
    locals_out[o] = vec4(translation.xyz, 0.0);
    locals_out[o + 1u] = rotation;
    locals_out[o + 2u] = vec4(scale.xyz, 0.0);
  }
}
