// SPDX-License-Identifier: MIT
// SPEC 13's solvers in float, mirroring src/cpu/ik.cpp name for name (docs/ik.md). No
// trigonometric function is called: Mesa lowers acos / atan to low-degree polynomials (1e-5..1e-3
// rad on lavapipe, quat.glsl), so every angle is carried as a half-angle quaternion built from
// its cosine and sine: the same rotations, exact to float rounding.
#ifndef VKSKIN_IK_GLSL
#define VKSKIN_IK_GLSL

#include "quat.glsl"

#define IK_AIM 1u            // IkRec::type bit 0: aim (else two_bone)
#define IK_HAS_MID_AXIS 2u   // two_bone: mid_axis given
#define IK_FOOT_LOCK 4u      // two_bone driven by the lock state in its record (scenes, step_foot_lock)
#define IK_KEEP_END 8u       // two_bone: the end keeps its world rotation (IK_TAG_END)
#define IK_TARGET_INSTANCE 16u  // aim: target = instances[pad].world translation
#define IK_LIMIT 32u         // aim: largest turn, (cos, sin) of its half in (pole.w, offset.w)
#define IK_DIRECT 64u        // solved by a direct dispatch over its pass (ik.comp): the step leaves it alone
#define IK_REACHED 1u        // IkRec::result bits
#define IK_STRAIGHT 2u       // two_bone without mid_axis on a straight chain (an error on the host)
#define IK_TAG_SHIFT 24u     // ik_lists entry: joint | tag << 24
#define IK_TAG_BELOW_MID 0u  // a joint below mid: moves with mid
#define IK_TAG_START 1u      // the start (aim: the aimed joint)
#define IK_TAG_MID 2u
#define IK_TAG_BELOW_START 3u  // a joint below start, not below mid: moves with start
#define IK_TAG_END 4u        // IK_KEEP_END: the end and below move by the end's translation only
#define IK_LOCK_ON_REACH 4u  // lock state flag: `follow` put P on the reach sphere this frame

const vec4 IK_IDENTITY = vec4(0.0, 0.0, 0.0, 1.0);

mat4 affine_inverse(mat4 m) {
  mat3 inv = inverse(mat3(m));
  return mat4(vec4(inv[0], 0.0), vec4(inv[1], 0.0), vec4(inv[2], 0.0), vec4(-(inv * m[3].xyz), 1.0));
}

vec3 transform_point(mat4 m, vec3 p) { return mat3(m) * p + m[3].xyz; }

// p in the space of joint `world` (inv its affine inverse), as transform_point(inv, p), but with
// the difference taken first: inv's translation -(R^-1 t) cancels R^-1 p to within float
// rounding of |p| (1e-7 m at 1.5 m from the origin, 2e-5 rad in the direction to a target 5 mm
// away), while p - t is exact or rounded relative to the difference itself.
vec3 joint_space_point(mat4 inv, mat4 world, vec3 p) { return mat3(inv) * (p - world[3].xyz); }

bool ik_singular(mat4 m) {
  mat3 m3 = mat3(m);
  return is_singular(m3, determinant(m3));
}

// Rotation by angle theta = acos(c) (theta in [0, pi]) about a unit axis, times `sign` (+-1) for
// -theta, from 1 - c and 1 + c given apart (each in [0, 2]): near c = -1 a float c keeps 1 + c only
// to ~1e-7, whose square root would turn a knee by ~5e-4 rad.
vec4 axis_acos_halves(vec3 unit_axis, float one_minus_c, float one_plus_c, float sign) {
  return normalize(vec4(unit_axis * (sign * sqrt(0.5 * one_minus_c)), sqrt(0.5 * one_plus_c)));
}

// The rotation about `unit_axis` by atan2(s, c) (s >= 0; s and c the sine and cosine times
// `scale`, so that a product of lengths need not be divided out): the half angle from
// (s, scale + c) or, past 90 degrees where scale + c cancels, from (scale - c, s).
vec4 axis_atan2(vec3 unit_axis, float s, float c, float scale) {
  vec2 h = c >= 0.0 ? vec2(s, scale + c) : vec2(scale - c, s);
  h = normalize(h);
  return vec4(unit_axis * h.x, h.y);
}
vec4 axis_atan2(vec3 unit_axis, float s, float c) { return axis_atan2(unit_axis, s, c, 1.0); }

// The CPU's (cross(u, v), |u||v| + u.v), normalized, from h = u/|u| + v/|v|: for nearly opposite
// u and v both cross(u, v) and |u||v| + u.v are float sums that cancel (~1e-7 of |u||v| left, 7e-5
// rad at 0.15 degrees from opposite), while h is exact where they cancel and gives the same
// quaternion as (cross(u/|u|, h), |h|^2 / 2).
vec4 shortest_arc(vec3 u, vec3 v) {
  float lu = length(u), lv = length(v);
  if (!(lu > 0.0) || !(lv > 0.0)) return IK_IDENTITY;
  vec3 uh = u / lu;
  vec3 h = uh + v / lv;
  float real = 0.5 * dot(h, h);  // 1 + cos
  if (real < 1e-6) {
    vec3 t = abs(u.x) > abs(u.z) ? vec3(-u.y, u.x, 0.0) : vec3(0.0, -u.z, u.y);
    return normalize(vec4(t, 0.0));
  }
  return normalize(vec4(cross(uh, h), real));
}

// The rotation about unit_axis turning plane normal n onto r (SPEC 13 step 3).
vec4 plane_rotation(vec3 unit_axis, vec3 n, vec3 r) {
  vec3 nn = normalize(n), rn = normalize(r);
  return axis_atan2(unit_axis, length(cross(nn, rn)), dot(nn, rn));
}

vec4 weighted(vec4 c, float weight) {
  if (c.w < 0.0) c = -c;
  if (weight >= 1.0) return c;
  float w = max(weight, 0.0);
  return normalize(vec4(w * c.xyz, (1.0 - w) + w * c.w));
}

// twist: (sin(t / 2), cos(t / 2)) from the host (double), z = 1 when the twist is not 0.
vec4 twist_about(vec3 unit_axis, vec4 twist) { return vec4(unit_axis * twist.x, twist.y); }

// solve_two_bone of src/cpu/ik.cpp on float world matrices (inv_start, inv_mid: the affine
// inverses of start_world and mid_world, which the caller reuses).
// on_reach > 0: the target is known to lie at on_reach (l1 + l2) from the start (a foot lock that
// `follow` put on its reach sphere), which is taken instead of its float distance: for a straight
// leg (reach 1) L - d measured in float is rounding (~3e-7 L), whose square root in the knee's
// half angle turned the knee by ~1e-3 rad where the CPU's double distance leaves it straight.
void solve_two_bone(mat4 start_world, mat4 mid_world, mat4 end_world, mat4 inv_start, mat4 inv_mid, uint type,
                    vec3 given_axis, vec4 target_weight, vec4 pole_soften, vec4 twist, float on_reach,
                    out vec4 c_start, out vec4 c_mid, out uint result) {
  c_start = IK_IDENTITY;
  c_mid = IK_IDENTITY;
  result = 0u;
  float weight = target_weight.w;
  if (!(weight > 0.0) || ik_singular(start_world) || ik_singular(mid_world)) return;
  vec3 start_mid_ms = -joint_space_point(inv_mid, mid_world, start_world[3].xyz);
  vec3 mid_end_ms = joint_space_point(inv_mid, mid_world, end_world[3].xyz);
  vec3 mid_axis = given_axis;
  if ((type & IK_HAS_MID_AXIS) == 0u) {
    vec3 axis = cross(mid_end_ms, start_mid_ms);
    float len = length(axis);
    if (len > 1e-4 * length(start_mid_ms) * length(mid_end_ms)) {
      mid_axis = axis / len;
    } else if ((type & IK_FOOT_LOCK) == 0u) {
      result = IK_STRAIGHT;
      return;
    }  // a straight locked leg bends about its rest hinge (given_axis)
  }
  vec3 start_mid_ss = joint_space_point(inv_start, start_world, mid_world[3].xyz);
  vec3 start_end_ss = joint_space_point(inv_start, start_world, end_world[3].xyz);
  float l1 = length(start_mid_ss);
  float l2 = length(start_end_ss - start_mid_ss);
  if (!(l1 > 0.0) || !(l2 > 0.0)) return;

  vec3 target_ss = joint_space_point(inv_start, start_world, target_weight.xyz);
  float d = length(target_ss);
  float da = (l1 + l2) * clamp(pole_soften.w, 0.0, 1.0);
  float ds = l1 + l2 - da;
  float gap = l1 + l2 - d;  // (l1 + l2) - d_soft, kept apart for the knee's 1 + cos below
  if (on_reach > 0.0) {
    d = on_reach * (l1 + l2);
    gap = (1.0 - on_reach) * (l1 + l2);
  }
  float d_soft = d;
  if (d > da && d > 0.0 && ds > 0.0) {
    float a = (d - da) / ds;
    float a3 = (a + 3.0) * (a + 3.0);
    gap = ds * 81.0 / (a3 * a3);
    d_soft = da + ds - gap;
    target_ss *= d_soft / d;
  }
  if (weight >= 1.0 && d <= da && d > abs(l1 - l2)) result = IK_REACHED;

  // Law of cosines, cos_new = (l1^2 + l2^2 - d_soft^2) / (2 l1 l2), as 1 + cos_new =
  // ((l1 + l2) - d_soft)((l1 + l2) + d_soft) / (2 l1 l2) and 1 - cos_new =
  // (d_soft - |l1 - l2|)(d_soft + |l1 - l2|) / (2 l1 l2): a softened target far beyond reach
  // leaves a gap of ~1e-10 that c itself could not hold.
  float inv_2l1l2 = 1.0 / (2.0 * l1 * l2);
  float l_diff = abs(l1 - l2);
  float one_plus_new = clamp(gap * (l1 + l2 + d_soft) * inv_2l1l2, 0.0, 2.0);
  float one_minus_new = clamp((d_soft - l_diff) * (d_soft + l_diff) * inv_2l1l2, 0.0, 2.0);
  // The pose's knee angle, acos(cos_old) of the same law, taken as atan2 of the sine and cosine
  // between the bones at the knee (mid -> start, mid -> end): for a nearly straight leg the law's
  // 1 + cos_old is lost to the float pose's rounding (~1e-4 rad at the knee).
  float bent = dot(cross(start_mid_ms, mid_axis), mid_end_ms) < 0.0 ? -1.0 : 1.0;
  vec3 bone1 = start_mid_ss, bone2 = start_end_ss - start_mid_ss;
  float bones = l1 * l2;  // |bone1| |bone2|
  vec4 knee_old = axis_atan2(mid_axis * bent, length(cross(bone1, bone2)), -dot(bone1, bone2), bones);
  c_mid = quat_mul(axis_acos_halves(mid_axis, one_minus_new, one_plus_new, 1.0), quat_conjugate(knee_old));

  mat3 to_start = mat3(inv_start) * mat3(mid_world);
  vec3 mid_end_ss_new = to_start * quat_rotate(c_mid, mid_end_ms);
  vec4 r1 = shortest_arc(start_mid_ss + mid_end_ss_new, target_ss);
  c_start = r1;
  float t_len = length(target_ss);
  if (t_len > 0.0) {
    vec3 axis = target_ss / t_len;
    vec3 pole_ss = mat3(inv_start) * pole_soften.xyz;
    vec3 ref_normal = cross(target_ss, pole_ss);
    if (length(ref_normal) > 0.0) {
      vec3 chain_normal = quat_rotate(r1, to_start * mid_axis);
      vec3 turn_axis = dot(chain_normal, pole_ss) < 0.0 ? -axis : axis;
      c_start = quat_mul(plane_rotation(turn_axis, chain_normal, ref_normal), c_start);
    }
    if (twist.z != 0.0) c_start = quat_mul(twist_about(axis, twist), c_start);
  }
  c_start = weighted(c_start, weight);
  c_mid = weighted(c_mid, weight);
}

// solve_aim of src/cpu/ik.cpp (inv: the affine inverse of joint_world).
void solve_aim(mat4 joint_world, mat4 inv, vec3 forward_in, vec3 up_in, vec3 offset, vec4 target_weight, vec3 pole,
               vec4 twist, out vec4 c, out uint result) {
  c = IK_IDENTITY;
  result = 0u;
  if (ik_singular(joint_world)) return;
  vec3 t = joint_space_point(inv, joint_world, target_weight.xyz);
  float t2 = dot(t, t);
  float along = dot(forward_in, offset);
  float across2 = dot(offset, offset) - along * along;
  if (across2 > t2 || !(t2 > 0.0)) return;
  result = IK_REACHED;
  vec3 forward = offset + forward_in * (sqrt(t2 - across2) - along);
  vec4 r1 = shortest_arc(forward, t);
  c = r1;
  vec3 axis = t / sqrt(t2);
  vec3 up = quat_rotate(r1, up_in);
  vec3 joint_normal = cross(up, t);
  vec3 ref_normal = cross(mat3(inv) * pole, t);
  if (length(joint_normal) > 0.0 && length(ref_normal) > 0.0) {
    vec3 turn_axis = dot(ref_normal, up) < 0.0 ? -axis : axis;
    c = quat_mul(plane_rotation(turn_axis, joint_normal, ref_normal), c);
  }
  if (twist.z != 0.0) c = quat_mul(twist_about(axis, twist), c);
  c = weighted(c, target_weight.w);
}

// scene::limited of src/cpu/ik.cpp: a turn larger than the limit (c.w < cos of its half; c.w >= 0)
// becomes the same axis turned by the limit.
vec4 limited(vec4 c, vec2 half_limit) {
  float s = length(c.xyz);
  if (!(c.w < half_limit.x) || !(s > 0.0)) return c;
  return vec4(c.xyz * (half_limit.y / s), half_limit.x);
}

// follow_target of src/scene/foot_lock.cpp: the least fraction s by which P moved toward the
// animated ankle a brings it within `limit` of the hip (P + s (a - P); s < 1: on the sphere).
float follow_fraction(vec3 p, vec3 a, vec3 hip, float limit) {
  vec3 u = p - hip, v = a - p;
  float qa = dot(v, v), qb = dot(u, v), qc = dot(u, u) - limit * limit;
  float root = sqrt(max(0.0, qb * qb - qa * qc));
  return -qb + root > 0.0 ? min(1.0, qc / (-qb + root)) : 1.0;
}

// scene::step_foot_locks of src/scene/foot_lock.cpp for one leg: the lock state (P, weight) and
// flags (1 locked, 2 planted, IK_LOCK_ON_REACH) stepped by one frame from the unlocked hip, knee
// and ankle.
void step_foot_lock(vec3 hip, vec3 knee, vec3 ankle, float model_y, vec4 params, bool follow, inout vec4 target_weight,
                    inout uint flags) {
  bool planted = model_y <= params.x;
  float limit = params.z * (distance(hip, knee) + distance(knee, ankle));
  flags &= ~IK_LOCK_ON_REACH;
  if ((flags & 1u) != 0u) {
    bool beyond = distance(target_weight.xyz, hip) > limit;
    if (planted && beyond && follow) {
      float s = distance(ankle, hip) <= limit ? follow_fraction(target_weight.xyz, ankle, hip, limit) : 1.0;
      target_weight.xyz += s * (ankle - target_weight.xyz);
      if (s < 1.0) flags |= IK_LOCK_ON_REACH;
    } else if (!planted || beyond) {
      flags &= ~1u;
      target_weight.w = max(0.0, target_weight.w - params.y);
    }
  } else if (planted && (flags & 2u) == 0u) {
    flags |= 1u;
    target_weight = vec4(ankle, 1.0);
  } else {
    target_weight.w = max(0.0, target_weight.w - params.y);
  }
  flags = planted ? (flags | 2u) : (flags & ~2u);
}

// The lock's pole: the knee's direction from the hip-ankle line; a straight leg: the direction
// its hinge (mid_axis in knee space) bends it to.
vec3 lock_pole(vec3 hip, vec3 knee, vec3 ankle, mat3 knee_world, vec3 mid_axis) {
  vec3 line = ankle - hip;
  float len = length(line);
  vec3 pole = knee - hip;
  if (len > 0.0) pole -= line * (dot(pole, line) / (len * len));
  if (!(length(pole) > 1e-6 * distance(hip, knee)) && len > 0.0) pole = cross(knee_world * mid_axis, line);
  return length(pole) > 0.0 ? pole : vec3(0.0, 1.0, 0.0);
}

#endif
