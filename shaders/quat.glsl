// SPDX-License-Identifier: MIT
// Quaternion and dual-quaternion math shared by the compute shaders. Names and formulas mirror
// src/math/quat.hpp and src/cpu/reference.cpp so that both backends answer the same.
// Quaternions are vec4(x, y, z, w), Hamilton product, rotating column vectors (SPEC 1).
#ifndef VKSKIN_QUAT_GLSL
#define VKSKIN_QUAT_GLSL

vec4 quat_mul(vec4 a, vec4 b) {
  return vec4(a.w * b.xyz + b.w * a.xyz + cross(a.xyz, b.xyz), a.w * b.w - dot(a.xyz, b.xyz));
}

vec4 quat_conjugate(vec4 q) { return vec4(-q.xyz, q.w); }

vec3 quat_rotate(vec4 q, vec3 v) {
  vec3 t = 2.0 * cross(q.xyz, v);
  return v + q.w * t + cross(q.xyz, t);
}

// Spherical linear interpolation on the shorter arc, without trigonometry: Mesa lowers acos/atan
// to low-degree polynomials (errors of 1e-5..1e-3 rad on lavapipe). The weights sin(u t)/sin(t)
// are the series in (cos t - 1) of Eberly, "A Fast and Accurate Algorithm for Computing SLERP"
// (2011), 8 terms; arcs wider than 90 degrees are first halved at the exact midpoint, keeping
// cos t >= 0.7 where the weights' error is below 5e-9.
// Written out term by term (i = 8 .. 1: 1 / (i (2i + 1)) and i / (2i + 1)) rather than as a loop.
#define SLERP_TERM(a, b) s = 1.0 + (u2 * (a) - (b)) * x_minus_1 * s
float slerp_weight(float u, float x_minus_1) {
  float u2 = u * u;
  float s = 1.0;
  SLERP_TERM(1.0 / 136.0, 8.0 / 17.0);
  SLERP_TERM(1.0 / 105.0, 7.0 / 15.0);
  SLERP_TERM(1.0 / 78.0, 6.0 / 13.0);
  SLERP_TERM(1.0 / 55.0, 5.0 / 11.0);
  SLERP_TERM(1.0 / 36.0, 4.0 / 9.0);
  SLERP_TERM(1.0 / 21.0, 3.0 / 7.0);
  SLERP_TERM(1.0 / 10.0, 2.0 / 5.0);
  SLERP_TERM(1.0 / 3.0, 1.0 / 3.0);
  return u * s;
}
#undef SLERP_TERM

vec4 slerp_shortest(vec4 a, vec4 b, float u) {
  if (dot(a, b) < 0.0) b = -b;
  if (dot(a, b) < 0.7071) {
    vec4 mid = normalize(a + b);
    if (u < 0.5) {
      b = mid;
      u = 2.0 * u;
    } else {
      a = mid;
      u = 2.0 * u - 1.0;
    }
  }
  float x_minus_1 = dot(a, b) - 1.0;
  return normalize(a * slerp_weight(1.0 - u, x_minus_1) + b * slerp_weight(u, x_minus_1));
}

// Cubic Hermite segment, tangents already scaled by the key interval (glTF 2.0 Appendix C).
vec3 hermite(vec3 p0, vec3 m0, vec3 p1, vec3 m1, float u) {
  float u2 = u * u, u3 = u2 * u;
  return p0 * (2.0 * u3 - 3.0 * u2 + 1.0) + m0 * (u3 - 2.0 * u2 + u) + p1 * (3.0 * u2 - 2.0 * u3) + m1 * (u3 - u2);
}
vec4 hermite(vec4 p0, vec4 m0, vec4 p1, vec4 m1, float u) {
  float u2 = u * u, u3 = u2 * u;
  return p0 * (2.0 * u3 - 3.0 * u2 + 1.0) + m0 * (u3 - 2.0 * u2 + u) + p1 * (3.0 * u2 - 2.0 * u3) + m1 * (u3 - u2);
}

// glm::mat3_cast for a unit quaternion.
mat3 mat3_cast(vec4 q) {
  float xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z;
  float xy = q.x * q.y, xz = q.x * q.z, yz = q.y * q.z;
  float wx = q.w * q.x, wy = q.w * q.y, wz = q.w * q.z;
  return mat3(vec3(1.0 - 2.0 * (yy + zz), 2.0 * (xy + wz), 2.0 * (xz - wy)),
              vec3(2.0 * (xy - wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz + wx)),
              vec3(2.0 * (xz + wy), 2.0 * (yz - wx), 1.0 - 2.0 * (xx + yy)));
}

// local = T * R * S, column-major.
mat4 trs_matrix(vec3 t, vec4 r, vec3 s) {
  mat3 m = mat3_cast(r);
  return mat4(vec4(m[0] * s.x, 0.0), vec4(m[1] * s.y, 0.0), vec4(m[2] * s.z, 0.0), vec4(t, 1.0));
}

// parent * local for affine matrices (last rows 0 0 0 1): 39 multiply-adds instead of mat4's 64.
mat4 affine_mul(mat4 parent, mat4 local) {
  mat3 p3 = mat3(parent);
  return mat4(vec4(p3 * local[0].xyz, 0.0), vec4(p3 * local[1].xyz, 0.0), vec4(p3 * local[2].xyz, 0.0),
              vec4(p3 * local[3].xyz + parent[3].xyz, 1.0));
}

// Quaternion of a proper rotation matrix (Shepperd's method: the largest diagonal term pivots).
vec4 quat_from_rotation_matrix(mat3 m) {
  float trace = m[0][0] + m[1][1] + m[2][2];
  vec4 q;
  if (trace > 0.0) {
    float s = sqrt(trace + 1.0) * 2.0;
    q = vec4((m[1][2] - m[2][1]) / s, (m[2][0] - m[0][2]) / s, (m[0][1] - m[1][0]) / s, 0.25 * s);
  } else if (m[0][0] > m[1][1] && m[0][0] > m[2][2]) {
    float s = sqrt(1.0 + m[0][0] - m[1][1] - m[2][2]) * 2.0;
    q = vec4(0.25 * s, (m[1][0] + m[0][1]) / s, (m[2][0] + m[0][2]) / s, (m[1][2] - m[2][1]) / s);
  } else if (m[1][1] > m[2][2]) {
    float s = sqrt(1.0 + m[1][1] - m[0][0] - m[2][2]) * 2.0;
    q = vec4((m[1][0] + m[0][1]) / s, 0.25 * s, (m[2][1] + m[1][2]) / s, (m[2][0] - m[0][2]) / s);
  } else {
    float s = sqrt(1.0 + m[2][2] - m[0][0] - m[1][1]) * 2.0;
    q = vec4((m[2][0] + m[0][2]) / s, (m[2][1] + m[1][2]) / s, 0.25 * s, (m[0][1] - m[1][0]) / s);
  }
  return normalize(q);
}

// The CPU reference's canonical sign (cpu::kCanonicalSignComponent, reference.hpp): the first of
// w, x, y, z with |component| > 1e-4 is made positive. Only hemisphere ties depend on it.
vec4 canonical_sign(vec4 q) {
  float c = abs(q.w) > 1e-4 ? q.w : (abs(q.x) > 1e-4 ? q.x : (abs(q.y) > 1e-4 ? q.y : q.z));
  return c < 0.0 ? -q : q;
}

// The hemisphere rule of dual quaternion skinning (cpu::kHemisphereTie): a term is flipped when
// dot(pivot, q) < -1e-5; rotations 180 degrees apart are a tie and keep their canonical sign.
bool hemisphere_flips(vec4 pivot, vec4 q) { return dot(pivot, q) < -1e-5; }
float hemisphere_sign(vec4 pivot, vec4 q) { return hemisphere_flips(pivot, q) ? -1.0 : 1.0; }

// SPEC 3's singular joint: |det(J3)| <= 1e-12 * max(1, |J3|^3), |J3| the largest absolute element
// (the CPU reference applies the same rule). Such a joint adds nothing to normals.
bool is_singular(mat3 m, float det) {
  vec3 a = max(max(abs(m[0]), abs(m[1])), abs(m[2]));
  // max(1, L^3) = max(1, L)^3, divided out one factor at a time: L^3 would overflow float from
  // L = 7e12 and make every large joint look singular.
  float scale = max(1.0, max(max(a.x, a.y), a.z));
  return abs(det) / scale / scale / scale <= 1e-12;
}

vec3 any_perpendicular(vec3 n) {
  // Cross with the coordinate axis least aligned with n (math/rotation.cpp).
  vec3 a = abs(n);
  vec3 e = (a.x <= a.y && a.x <= a.z) ? vec3(1.0, 0.0, 0.0) : (a.y <= a.z ? vec3(0.0, 1.0, 0.0) : vec3(0.0, 0.0, 1.0));
  return normalize(cross(n, e));
}

// One Jacobi rotation of columns p and q (and of V's): Rutishauser's stable form, as
// math/rotation.cpp's polar_from_svd; skipped when the columns are already orthogonal.
void jacobi_pair(inout vec3 ap, inout vec3 aq, inout vec3 vp, inout vec3 vq, inout bool rotated) {
  float alpha = dot(ap, ap), beta = dot(aq, aq), gamma = dot(ap, aq);
  if (!(abs(gamma) > 1.1920929e-7 * sqrt(alpha * beta))) return;
  rotated = true;
  float zeta = (beta - alpha) / (2.0 * gamma);
  float t = (zeta >= 0.0 ? 1.0 : -1.0) / (abs(zeta) + sqrt(1.0 + zeta * zeta));
  float c = inversesqrt(1.0 + t * t);
  float sn = c * t;
  vec3 p = ap, q = aq, x = vp, y = vq;
  ap = p * c - q * sn;
  aq = p * sn + q * c;
  vp = x * c - y * sn;
  vq = x * sn + y * c;
}

void swap_columns(inout vec3 a, inout vec3 b, inout vec3 va, inout vec3 vb, inout float sa, inout float sb) {
  if (sa < sb) {
    vec3 t = a; a = b; b = t;
    t = va; va = vb; vb = t;
    float f = sa; sa = sb; sb = f;
  }
}

// math::nearest_rotation_decompose in float (one-sided Jacobi SVD m = U diag(s) V^T, U proper):
// rotation = U diag(1, 1, det V) V^T, the nearest proper rotation, for SPEC 3's singular joints
// (no mirror rule: their determinant counts as zero). m is first divided by its largest element so
// that no squared norm overflows. At most 12 sweeps (3 column pairs each, unrolled): cyclic
// Jacobi converges quadratically, 3x3 float in 4 to 6.
mat3 nearest_rotation(mat3 m) {
  vec3 e = max(max(abs(m[0]), abs(m[1])), abs(m[2]));
  float largest = max(max(e.x, e.y), e.z);
  if (!(largest > 0.0)) return mat3(1.0);
  vec3 a0 = m[0] / largest, a1 = m[1] / largest, a2 = m[2] / largest;
  vec3 v0 = vec3(1.0, 0.0, 0.0), v1 = vec3(0.0, 1.0, 0.0), v2 = vec3(0.0, 0.0, 1.0);
  for (int sweep = 0; sweep < 12; ++sweep) {
    bool rotated = false;
    jacobi_pair(a0, a1, v0, v1, rotated);
    jacobi_pair(a0, a2, v0, v2, rotated);
    jacobi_pair(a1, a2, v1, v2, rotated);
    if (!rotated) break;
  }
  float s0 = length(a0), s1 = length(a1), s2 = length(a2);
  // Decreasing singular values (a sorting network of three compare-swaps).
  swap_columns(a0, a1, v0, v1, s0, s1);
  swap_columns(a1, a2, v1, v2, s1, s2);
  swap_columns(a0, a1, v0, v1, s0, s1);
  mat3 u = mat3(1.0);
  if (s0 > 0.0) {
    u[0] = a0 / s0;
    vec3 u1 = s1 > 1.9073486e-6 * s0 ? a1 / s1 : any_perpendicular(u[0]);  // 16 float epsilons
    u[1] = normalize(u1 - u[0] * dot(u[0], u1));
    u[2] = cross(u[0], u[1]);
  }
  mat3 v = mat3(v0, v1, v2);
  if (determinant(v) < 0.0) u[2] = -u[2];
  return u * transpose(v);
}

// Polar decomposition m = rotation * stretch with rotation proper (det +1), by the scaled Newton
// iteration Q <- (g Q + Q^-T / g) / 2 (Higham); converges quadratically from m. As
// math::polar_decompose and SPEC 3: a mirrored m (det < 0) has an orthogonal factor Q with
// det Q = -1, used as (-Q)(-S); a singular m (SPEC 3's test, as cpu::skin_dual_quaternion) takes
// the nearest proper rotation (nearest_rotation, math::nearest_rotation_decompose) and stretch =
// sym(rotation^T m), so that m = rotation * stretch still holds. The branches loop at most 12 and 20
// times; lanes that diverge run both (the host counts 33 per joint against the loop budget).
void polar_decompose(mat3 m, out mat3 rotation, out mat3 stretch) {
  float det = determinant(m);
  if (is_singular(m, det)) {
    rotation = nearest_rotation(m);
    stretch = transpose(rotation) * m;
    stretch = 0.5 * (stretch + transpose(stretch));
    return;
  }
  mat3 q = m;
  for (int i = 0; i < 20; ++i) {
    mat3 qit = transpose(inverse(q));
    float g = sqrt(sqrt(dot(qit[0], qit[0]) + dot(qit[1], qit[1]) + dot(qit[2], qit[2])) /
                   sqrt(dot(q[0], q[0]) + dot(q[1], q[1]) + dot(q[2], q[2])));
    mat3 next = 0.5 * (g * q + qit / g);
    mat3 d = next - q;
    q = next;
    if (dot(d[0], d[0]) + dot(d[1], d[1]) + dot(d[2], d[2]) < 1e-14) break;
  }
  // The exact stretch is symmetric; symmetrize away the iteration's last rounding.
  stretch = transpose(q) * m;
  stretch = 0.5 * (stretch + transpose(stretch));
  if (det < 0.0) {
    q = -q;
    stretch = -stretch;
  }
  rotation = q;
}

// Unit dual quaternion real + eps * dual of rotation r then translation t: dual = 0.5 * (t, 0) * r.
void dual_quat_from_rigid(vec4 r, vec3 t, out vec4 real, out vec4 dual) {
  real = r;
  dual = 0.5 * quat_mul(vec4(t, 0.0), r);
}

#endif
