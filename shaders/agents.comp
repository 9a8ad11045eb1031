// SPDX-License-Identifier: MIT
#version 450
// The agent stage (SPEC 10 on the device; src/gpu/agents.hpp, docs/scenes.md "Agent stage"): one agent
// per lane. The host gives each agent's motion and phase of the frame (binding 12, computed in
// double: the phase is a recurrence over every earlier frame, which float32 cannot carry through
// an hour of scene time); here its place on the path (arc-length table, then Newton on the
// piece), heading and world matrix, the locomotion blend; writes its instances' world matrices and
// its layer records' time and weight (the tables the pose stage reads next) and its state.
// Names mirror src/scene (path.cpp, motion.cpp, locomotion.cpp), the reference in double.
layout(constant_id = 0) const uint WORKGROUP_SIZE = 64;
layout(local_size_x_id = 0) in;

// Mirror of InstanceRec / LayerRec in common.glsl (GpuInstance / GpuLayer in records.hpp): only
// `world` and `time` / `weight` are written here.
struct InstanceRec {
  uvec4 head0, head1, head2, head3;  // joint_base .. flags, untouched
  mat4 world;
};
struct LayerRec {
  uint track_base, flags;
  float time, weight;
  uint mask_base, ref_base, pad0, pad1;
};

layout(std430, set = 0, binding = 0) buffer Instances { InstanceRec instances[]; };
layout(std430, set = 0, binding = 1) buffer Layers { LayerRec layers[]; };
// Per agent 4 vec4 (AgentState in agents.cpp): (0, phase, distance, speed),
// (position, travelled), (heading cos, sin, segment, u), (weight first, weight second, first, second).
layout(std430, set = 0, binding = 2) buffer State { vec4 state[]; };
// Per agent 2 float texels: (start, cruise, ease_in, ease_out), (cruise_time, length, 0, 0) (the
// motion itself comes from the host: only the length is read);
// 2 uint texels: (character, path, ramp | end << 8, instance_first), (instance_count, record_first,
// own_first, own_count).
layout(set = 0, binding = 3) uniform samplerBuffer agent_f;
layout(set = 0, binding = 4) uniform usamplerBuffer agent_u;
// Per path: (segment texel base, segment count, piece texel base, piece count). In path_f a
// segment is 5 texels (b0..b3 with w = control polygon length on b0; still_forward.xy,
// still_backward.xy), a piece 1 texel (u0, u1, end length, segment).
layout(set = 0, binding = 5) uniform usamplerBuffer path_u;
layout(set = 0, binding = 6) uniform samplerBuffer path_f;
// Per character: (forward x, forward z, scale, idle duration), (clip first, clip count, has idle, 0);
// per clip (speed, duration, 0, 0); per own layer (speed, duration, loop ? 1 : 0, 0).
layout(set = 0, binding = 7) uniform samplerBuffer character_f;
layout(set = 0, binding = 8) uniform usamplerBuffer character_u;
layout(set = 0, binding = 9) uniform samplerBuffer clip_f;
layout(set = 0, binding = 10) uniform samplerBuffer own_f;
// Per agent from record_first, per instance, per stack layer: the index of its LayerRec.
layout(set = 0, binding = 11) uniform usamplerBuffer layer_records;
// Per agent, this frame: (distance, speed, travelled, direction), (phase, t0, t1, t2), (t3 .. t6):
// t_k the clip-local times of the stack's layers after the locomotion clips (idle, own layers).
layout(std430, set = 0, binding = 12) readonly buffer Motions { vec4 motion_in[]; };

layout(push_constant) uniform Push {
  uint agent_count;
  uint frame;  // the frame computed (scene time itself stays on the host, in double)
} pc;

const uint MAX_SEARCH = 32u;  // binary search steps over a piece table (pieces < 2^24)
const uint NEWTON_STEPS = 4u;
const float ZERO_DIRECTION = 1e-6;  // the reference's 1e-12 of the segment's size, as float resolves it

// A segment's control points, loaded once per use: the Newton steps evaluate its derivative
// 40 times (texel fetches are the cost here, not the arithmetic).
struct Segment {
  vec3 b0, b1, b2, b3;
  float size;  // control polygon length
};

Segment load_segment(uint st) {
  vec4 b0 = texelFetch(path_f, int(st));
  return Segment(b0.xyz, texelFetch(path_f, int(st + 1u)).xyz, texelFetch(path_f, int(st + 2u)).xyz,
                 texelFetch(path_f, int(st + 3u)).xyz, b0.w);
}

vec3 bezier_derivative(Segment g, float u) {
  float v = 1.0 - u;
  return 3.0 * (v * v * (g.b1 - g.b0) + 2.0 * v * u * (g.b2 - g.b1) + u * u * (g.b3 - g.b2));
}

float bezier_speed(Segment g, float u) { return length(bezier_derivative(g, u)); }

// 8-point Gauss-Legendre of the speed over [a, b] (math::gauss_legendre_8).
float piece_length(Segment g, float a, float b) {
  const vec4 node = vec4(0.18343464249564980494, 0.52553240991632898582, 0.79666647741362673959,
                         0.96028985649753623168);
  const vec4 weight = vec4(0.36268378337836198297, 0.31370664587788728734, 0.22238103445337447054,
                           0.10122853629037625915);
  float half_len = 0.5 * (b - a), mid = 0.5 * (a + b), sum = 0.0;
  for (int i = 0; i < 4; ++i) {
    sum += weight[i] * (bezier_speed(g, mid - half_len * node[i]) + bezier_speed(g, mid + half_len * node[i]));
  }
  return sum * half_len;
}

// scene::locate: u(d) as (segment, u). Binary search for the first piece ending at or beyond d,
// then safeguarded Newton on the piece.
vec2 locate(uvec4 path, float len, float d) {
  uint seg_base = path.x, seg_count = path.y, piece_base = path.z, pieces = path.w;
  if (!(d > 0.0)) return vec2(0.0, 0.0);
  if (d >= len) return vec2(float(seg_count - 1u), 1.0);
  uint lo = 0u, hi = pieces;
  for (uint it = 0u; it < MAX_SEARCH && lo < hi; ++it) {
    uint mid = (lo + hi) / 2u;
    if (texelFetch(path_f, int(piece_base + mid)).z < d) {
      lo = mid + 1u;
    } else {
      hi = mid;
    }
  }
  uint k = min(lo, pieces - 1u);
  vec4 piece = texelFetch(path_f, int(piece_base + k));
  uint seg = uint(piece.w);
  Segment g = load_segment(seg_base + seg * 5u);
  float start = k == 0u ? 0.0 : texelFetch(path_f, int(piece_base + k - 1u)).z;
  float target = d - start, piece_len = piece.z - start;
  float u0 = piece.x, ulo = piece.x, uhi = piece.y;
  if (!(piece_len > 0.0)) return vec2(float(seg), u0);
  float u = ulo + (uhi - ulo) * clamp(target / piece_len, 0.0, 1.0);
  // Converged when the residual is within a few float ulps of the lengths involved: a step
  // below the parameter's resolution must not fall back to bisection (it would jump away).
  float resolved = 4.0 * 1.2e-7 * piece.z;
  for (uint it = 0u; it < NEWTON_STEPS; ++it) {
    float f = piece_length(g, u0, u) - target;
    if (abs(f) <= resolved) break;
    if (f < 0.0) {
      ulo = u;
    } else {
      uhi = u;
    }
    float v = bezier_speed(g, u);
    float next = v > 0.0 ? u - f / v : 0.5 * (ulo + uhi);
    if (next == u) break;
    if (!(next > ulo && next < uhi)) next = 0.5 * (ulo + uhi);
    u = next;
  }
  return vec2(float(seg), u);
}

vec3 path_position(Segment g, float u) {
  float v = 1.0 - u;
  return v * v * v * g.b0 + 3.0 * v * v * u * g.b1 + 3.0 * v * u * u * g.b2 + u * u * u * g.b3;
}

// scene::travel_direction: the horizontal tangent; where it vanishes the limit of the direction
// behind the point along the travel (ahead of it at the start), from the higher derivatives; then
// the segment's still direction. (0, 0) where there is none.
vec2 travel_direction(Segment g, uint st, float u, float direction, bool at_start) {
  vec3 b0 = g.b0, b1 = g.b1, b2 = g.b2, b3 = g.b3;
  float zero = ZERO_DIRECTION * max(g.size, 1e-30);
  vec2 d1 = bezier_derivative(g, u).xz * direction;
  if (length(d1) > zero) return normalize(d1);
  vec2 d2 = (6.0 * ((1.0 - u) * (b2 - 2.0 * b1 + b0) + u * (b3 - 2.0 * b2 + b1))).xz * (at_start ? 1.0 : -1.0);
  if (length(d2) > zero) return normalize(d2);
  vec2 d3 = (6.0 * (b3 - 3.0 * b2 + 3.0 * b1 - b0)).xz * direction;
  if (length(d3) > zero) return normalize(d3);
  vec4 still = texelFetch(path_f, int(st + 4u));
  return direction >= 0.0 ? still.xy : still.zw;
}

// The blend interval: k with s_k <= v < s_k+1 and a (k = count - 1, a = 0 at or above the fastest;
// k = -1 below the slowest). Returns (k, a).
vec2 find_interval(uint clip_first, uint clips, float v) {
  if (v < texelFetch(clip_f, int(clip_first)).x) return vec2(-1.0, 0.0);
  if (v >= texelFetch(clip_f, int(clip_first + clips - 1u)).x) return vec2(float(clips - 1u), 0.0);
  uint k = 0u;
  for (uint c = 1u; c + 1u < clips; ++c) {
    if (texelFetch(clip_f, int(clip_first + c)).x <= v) k = c;
  }
  float s0 = texelFetch(clip_f, int(clip_first + k)).x, s1 = texelFetch(clip_f, int(clip_first + k + 1u)).x;
  return vec2(float(k), (v - s0) / (s1 - s0));
}

// Below the duration, as gpu::clip_local_time keeps a looping time.
float below(float t, float duration) { return t >= duration ? uintBitsToFloat(floatBitsToUint(duration) - 1u) : t; }

void main() {
  uint a = gl_GlobalInvocationID.x;
  if (a >= pc.agent_count) return;
  vec4 p1 = texelFetch(agent_f, int(a * 2u + 1u));
  uvec4 q0 = texelFetch(agent_u, int(a * 2u));
  uvec4 q1 = texelFetch(agent_u, int(a * 2u + 1u));
  uvec4 cu = texelFetch(character_u, int(q0.x));
  uint clip_first = cu.x, clips = cu.y;
  bool has_idle = cu.z != 0u;
  // distance, speed, travelled, direction (+1 along the path, -1 on a pingpong return).
  vec4 m = motion_in[a * 3u];
  vec4 m1 = motion_in[a * 3u + 1u], m2 = motion_in[a * 3u + 2u];
  float phase = m1.x;
  float later_time[7] = float[7](m1.y, m1.z, m1.w, m2.x, m2.y, m2.z, m2.w);
  uvec4 path = texelFetch(path_u, int(q0.y));
  vec2 where = locate(path, p1.y, m.x);
  uint st = path.x + uint(where.x) * 5u;
  Segment g = load_segment(st);
  vec3 position = path_position(g, where.y);
  vec2 direction = travel_direction(g, st, where.y, m.w, m.z <= 0.0);
  vec4 cf = texelFetch(character_f, int(q0.x));
  vec2 heading = vec2(1.0, 0.0);
  if (direction != vec2(0.0)) {
    // scene::heading_rotation: angle(direction) - angle(forward) as (cos, sin).
    heading = normalize(vec2(direction.y * cf.y + direction.x * cf.x, direction.x * cf.y - direction.y * cf.x));
  }
  float scale = cf.z;
  mat4 world = mat4(vec4(heading.x * scale, 0.0, -heading.y * scale, 0.0), vec4(0.0, scale, 0.0, 0.0),
                    vec4(heading.y * scale, 0.0, heading.x * scale, 0.0), vec4(position, 1.0));
  for (uint k = 0u; k < q1.x; ++k) instances[q0.w + k].world = world;

  // scene::locomotion_blend.
  vec2 iv = find_interval(clip_first, clips, m.y);
  uint first = 0u, second = 0u;
  float w_first = 1.0, w_second = 0.0;
  bool second_idle = false;
  if (iv.x < 0.0) {
    if (has_idle) {
      second_idle = true;
      w_first = clamp(m.y / texelFetch(clip_f, int(clip_first)).x, 0.0, 1.0);
      w_second = 1.0 - w_first;
    }
  } else {
    first = uint(iv.x);
    second = min(first + 1u, clips - 1u);
    w_first = 1.0 - iv.y;
    w_second = iv.y;
  }
  // The stack's times and weights (own layers keep their planned weights), then every instance's
  // copy of the records.
  float slot_time[8];
  float slot_weight[8];
  uint slots = 0u;
  for (uint c = 0u; c < clips && slots < 8u; ++c) {
    float duration = texelFetch(clip_f, int(clip_first + c)).y;
    slot_time[slots] = below(phase * duration, duration);
    slot_weight[slots] = (c == first ? w_first : 0.0) + (c == second && !second_idle ? w_second : 0.0);
    ++slots;
  }
  uint later = 0u;
  if (has_idle && slots < 8u) {
    // Idle loops in scene time.
    slot_time[slots] = later_time[min(later, 6u)];
    slot_weight[slots] = second_idle ? w_second : 0.0;
    ++slots;
    ++later;
  }
  uint weighted = slots;
  for (uint k = 0u; k < q1.w && slots < 8u; ++k) {
    slot_time[slots] = later_time[min(later, 6u)];
    slot_weight[slots] = 0.0;
    ++slots;
    ++later;
  }
  for (uint k = 0u; k < q1.x; ++k) {
    for (uint j = 0u; j < slots; ++j) {
      uint r = texelFetch(layer_records, int(q1.y + k * slots + j)).x;
      layers[r].time = slot_time[j];
      if (j < weighted) layers[r].weight = slot_weight[j];
    }
  }

  state[a * 4u] = vec4(0.0, phase, m.x, m.y);
  state[a * 4u + 1u] = vec4(position, m.z);
  state[a * 4u + 2u] = vec4(heading, where.x, where.y);
  state[a * 4u + 3u] = vec4(w_first, w_second, float(first), float(second_idle ? clips : second));
}
