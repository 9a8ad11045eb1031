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
float slerp_weight(float u, float x_minus_1) {
  float s = 1.0;
  for (int i = 8; i >= 1; --i) {
    float fi = float(i);
    s = 1.0 + ((u * u / (fi * (2.0 * fi + 1.0))) - fi / (2.0 * fi + 1.0)) * x_minus_1 * s;
  }
  return u * s;
}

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

// A proper rotation from m's columns (orthonormalize_gram_schmidt of math/rotation.cpp): identity
// when the first column vanishes, any perpendicular when the second is parallel to it.
mat3 orthonormalize_gram_schmidt(mat3 m) {
  float l0 = length(m[0]);
  if (!(l0 > 0.0)) return mat3(1.0);
  vec3 c0 = m[0] / l0;
  vec3 c1 = m[1];
  c1 -= c0 * dot(c0, c1);
  c1 -= c0 * dot(c0, c1);
  float l1 = length(c1);
  c1 = l1 > 1.9073486e-6 * length(m[1]) ? c1 / l1 : any_perpendicular(c0);  // 16 float epsilons
  return mat3(c0, c1, cross(c0, c1));
}

// Polar decomposition m = rotation * stretch with rotation proper (det +1), by the scaled Newton
// iteration Q <- (g Q + Q^-T / g) / 2 (Higham); converges quadratically from m. As
// math::polar_decompose and SPEC 3: a mirrored m (det < 0) has an orthogonal factor Q with
// det Q = -1, used as (-Q)(-S); a singular m (no inverse to iterate with) takes the Gram-Schmidt
// rotation of its columns and stretch = rotation^T m, so that m = rotation * stretch still holds.
// The loop runs at most 20 times (its share of the kernel's loop budget, see common.glsl).
void polar_decompose(mat3 m, out mat3 rotation, out mat3 stretch) {
  float det = determinant(m);
  if (is_singular(m, det)) {
    rotation = orthonormalize_gram_schmidt(m);
    stretch = transpose(rotation) * m;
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
