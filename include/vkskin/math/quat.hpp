// SPDX-License-Identifier: MIT
// Quaternion core used by every layer: construction in storage order, Hamilton algebra, shortest-arc
// slerp / nlerp, log / exp / pow, cubic Hermite, and TRS matrices. Templates serve float (GPU-side
// data) and double (reference). All functions are header-only.
//
// Conventions (SPEC section 1): storage (x, y, z, w); Hamilton product (i j = k); a unit quaternion q
// rotates a column vector v as v' = q v q*; q and -q are the same rotation.
#pragma once

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <glm/gtc/constants.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace vkskin {

/// Storage order is (x, y, z, w) as in glTF and SPEC section 1; GLM's constructor is (w, x, y, z).
template <class T>
glm::qua<T> quat_from_xyzw(T x, T y, T z, T w) {
  return glm::qua<T>(w, x, y, z);
}

template <class T>
glm::vec<4, T> quat_to_xyzw(const glm::qua<T>& q) {
  return {q.x, q.y, q.z, q.w};
}

template <class T>
glm::qua<T> quat_from_vec4(const glm::vec<4, T>& v) {
  return glm::qua<T>(v.w, v.x, v.y, v.z);
}

template <class T>
glm::qua<T> quat_identity() {
  return glm::qua<T>(T(1), T(0), T(0), T(0));
}

/// Vector (imaginary) part.
template <class T>
glm::vec<3, T> quat_vector_part(const glm::qua<T>& q) {
  return {q.x, q.y, q.z};
}

/// Pure quaternion (0, v), the form a vector takes inside q v q*.
template <class T>
glm::qua<T> quat_pure(const glm::vec<3, T>& v) {
  return glm::qua<T>(T(0), v.x, v.y, v.z);
}

template <class T>
T quat_dot(const glm::qua<T>& a, const glm::qua<T>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w;
}

template <class T>
T quat_length(const glm::qua<T>& q) {
  return std::sqrt(quat_dot(q, q));
}

/// Hamilton product a * b, written out so that it does not depend on GLM's operator.
template <class T>
glm::qua<T> quat_mul(const glm::qua<T>& a, const glm::qua<T>& b) {
  return glm::qua<T>(a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,   ///< w
                     a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,   ///< x
                     a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,   ///< y
                     a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w);  ///< z
}

template <class T>
glm::qua<T> quat_conjugate(const glm::qua<T>& q) {
  return glm::qua<T>(q.w, -q.x, -q.y, -q.z);
}

/// q^-1 = q* / |q|^2; the zero quaternion has no inverse and gives the zero quaternion back.
template <class T>
glm::qua<T> quat_inverse(const glm::qua<T>& q) {
  const T n2 = quat_dot(q, q);
  if (!(n2 > T(0))) {
    return glm::qua<T>(T(0), T(0), T(0), T(0));
  }
  const glm::qua<T> c = quat_conjugate(q);
  return glm::qua<T>(c.w / n2, c.x / n2, c.y / n2, c.z / n2);
}

/// Unit quaternion in the same direction. A zero (or non-finite-length) input gives the identity,
/// so that a degenerate key never poisons a pose with NaNs.
template <class T>
glm::qua<T> quat_normalize(const glm::qua<T>& q) {
  const T n = quat_length(q);
  if (!(n > T(0)) || !std::isfinite(n)) {
    return quat_identity<T>();
  }
  return glm::qua<T>(q.w / n, q.x / n, q.y / n, q.z / n);
}

/// A float quaternion normalized in double and rounded once per component (SPEC section 3). A float
/// q * (1 / len) rounds twice and leaves a length error that deep scaled rigs amplify. A zero or
/// non-finite length gives the zero quaternion back; callers reject it.
inline glm::quat quat_normalize_rounded(const glm::quat& q) {
  const double x = q.x, y = q.y, z = q.z, w = q.w;
  const double len = std::sqrt(x * x + y * y + z * z + w * w);
  if (!(len > 0.0) || !std::isfinite(len)) return glm::quat(0.0f, 0.0f, 0.0f, 0.0f);
  return glm::quat(float(w / len), float(x / len), float(y / len), float(z / len));
}

/// Rotates v by the unit quaternion q, i.e. the vector part of q (0, v) q*, expanded to
/// v + 2 w (u x v) + 2 u x (u x v) with u the vector part (two cross products instead of two products).
template <class T>
glm::vec<3, T> quat_rotate(const glm::qua<T>& q, const glm::vec<3, T>& v) {
  const glm::vec<3, T> u(q.x, q.y, q.z);
  const glm::vec<3, T> uv = glm::cross(u, v);
  const glm::vec<3, T> uuv = glm::cross(u, uv);
  return v + (uv * q.w + uuv) * T(2);
}

namespace detail {

/// sin(x) / x, exact to rounding also near 0 (Taylor series below the cut-over).
template <class T>
T sinc(T x) {
  const T ax = std::abs(x);
  if (ax < T(1e-4)) {
    const T x2 = x * x;
    return T(1) - x2 / T(6) + x2 * x2 / T(120);
  }
  return std::sin(x) / x;
}

/// Angle between two unit 4-vectors, 2 atan2(|a - b|, |a + b|): accurate for all angles, unlike
/// acos(dot) which loses half the digits near 0 (Kahan, "How Futile are Mindless Assessments...", 2006).
template <class T>
T quat_angle_between(const glm::qua<T>& a, const glm::qua<T>& b) {
  const glm::qua<T> d(a.w - b.w, a.x - b.x, a.y - b.y, a.z - b.z);
  const glm::qua<T> s(a.w + b.w, a.x + b.x, a.y + b.y, a.z + b.z);
  return T(2) * std::atan2(quat_length(d), quat_length(s));
}

}  // namespace detail

/// Spherical linear interpolation on the shorter arc (Shoemake 1985), u in [0, 1], unit inputs.
/// Flipping b to the same hemisphere bounds the 4D angle theta by pi/2, so sin(theta) never nears 0
/// at the far end; at the near end the weights are written as u sinc(u theta) / sinc(theta), which
/// stays exact as theta -> 0 instead of switching to a different formula. Result is renormalized.
template <class T>
glm::qua<T> slerp_shortest(const glm::qua<T>& a, glm::qua<T> b, T u) {
  if (quat_dot(a, b) < T(0)) {
    b = -b;
  }
  const T theta = detail::quat_angle_between(a, b);
  const T inv = T(1) / detail::sinc(theta);
  const T wa = (T(1) - u) * detail::sinc((T(1) - u) * theta) * inv;
  const T wb = u * detail::sinc(u * theta) * inv;
  return quat_normalize(a * wa + b * wb);
}

/// Normalized linear interpolation on the shorter arc: cheaper than slerp, same path, non-constant
/// angular velocity.
template <class T>
glm::qua<T> nlerp_shortest(const glm::qua<T>& a, glm::qua<T> b, T u) {
  if (quat_dot(a, b) < T(0)) {
    b = -b;
  }
  return quat_normalize(a * (T(1) - u) + b * u);
}

/// Quaternion logarithm: log q = (ln|q|, n acos(w / |q|)) with n the unit vector part. For a unit
/// q = (cos t, n sin t) this is the pure quaternion (0, n t), t in [0, pi]. No hemisphere flip: log q
/// and log(-q) differ (t versus pi - t). A negative real quaternion gives the axis x.
template <class T>
glm::qua<T> quat_log(const glm::qua<T>& q) {
  const T vn = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
  const T qn = std::sqrt(vn * vn + q.w * q.w);
  if (!(qn > T(0))) {
    return glm::qua<T>(-std::numeric_limits<T>::infinity(), T(0), T(0), T(0));
  }
  /// atan2 instead of acos keeps precision for angles near 0 and pi.
  const T t = std::atan2(vn, q.w);
  if (!(vn > T(0)) && q.w < T(0)) {
    /// (-|q|, 0): a half turn about an undetermined axis; x is the documented choice.
    return glm::qua<T>(std::log(qn), t, T(0), T(0));
  }
  const T k = vn > T(0) ? t / vn : T(1) / qn;  ///< limit of t / vn as vn -> 0 with w > 0
  return glm::qua<T>(std::log(qn), q.x * k, q.y * k, q.z * k);
}

/// Quaternion exponential: exp(w, v) = e^w (cos|v|, v sin|v| / |v|).
template <class T>
glm::qua<T> quat_exp(const glm::qua<T>& q) {
  const T vn = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
  const T ew = std::exp(q.w);
  const T k = ew * detail::sinc(vn);
  return glm::qua<T>(ew * std::cos(vn), q.x * k, q.y * k, q.z * k);
}

/// Log of a unit quaternion as a 3-vector n t (half the rotation vector), the tangent-space form used
/// by spline blending.
template <class T>
glm::vec<3, T> quat_log_unit(const glm::qua<T>& q) {
  return quat_vector_part(quat_log(q));
}

template <class T>
glm::qua<T> quat_exp_pure(const glm::vec<3, T>& v) {
  return quat_exp(quat_pure(v));
}

/// q^e = exp(e log q); for a unit q this scales the rotation angle by e about the same axis.
template <class T>
glm::qua<T> quat_pow(const glm::qua<T>& q, T e) {
  const glm::qua<T> l = quat_log(q);
  return quat_exp(glm::qua<T>(l.w * e, l.x * e, l.y * e, l.z * e));
}

/// Rotation angle in [0, pi] of the relative rotation a^-1 b (shorter arc), for unit inputs.
template <class T>
T quat_rotation_angle_between(const glm::qua<T>& a, const glm::qua<T>& b) {
  const T theta = detail::quat_angle_between(a, b);  ///< 4D angle, [0, pi]
  return T(2) * std::min(theta, T(glm::pi<T>()) - theta);
}

/// Cubic Hermite segment, u in [0, 1], tangents already scaled by the key interval (glTF 2.0 Appendix C).
template <class V, class T>
V hermite(const V& p0, const V& m0, const V& p1, const V& m1, T u) {
  const T u2 = u * u;
  const T u3 = u2 * u;
  return p0 * (T(2) * u3 - T(3) * u2 + T(1)) + m0 * (u3 - T(2) * u2 + u) + p1 * (T(3) * u2 - T(2) * u3) +
         m1 * (u3 - u2);
}

/// d/du of hermite(): derivative of the Hermite basis functions.
template <class V, class T>
V hermite_derivative(const V& p0, const V& m0, const V& p1, const V& m1, T u) {
  const T u2 = u * u;
  return p0 * (T(6) * u2 - T(6) * u) + m0 * (T(3) * u2 - T(4) * u + T(1)) + p1 * (T(6) * u - T(6) * u2) +
         m1 * (T(3) * u2 - T(2) * u);
}

/// local = T * R * S (SPEC section 1), column-major, acting on column vectors.
template <class T>
glm::mat<4, 4, T> trs_matrix(const glm::vec<3, T>& t, const glm::qua<T>& r, const glm::vec<3, T>& s) {
  glm::mat<3, 3, T> m = glm::mat3_cast(r);
  glm::mat<4, 4, T> out(T(1));
  for (int c = 0; c < 3; ++c) {
    out[c] = glm::vec<4, T>(m[c] * s[c], T(0));
  }
  out[3] = glm::vec<4, T>(t, T(1));
  return out;
}

}  // namespace vkskin
