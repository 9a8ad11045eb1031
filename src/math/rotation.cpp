// SPDX-License-Identifier: MIT
#include "vkskin/math/rotation.hpp"

#include <glm/gtc/matrix_access.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>

namespace vkskin {

namespace {

// Element at row r, column c (GLM indexes columns first).
template <class T>
T at(const glm::mat<3, 3, T>& m, int r, int c) {
  return m[c][r];
}

template <class T>
T frobenius(const glm::mat<3, 3, T>& m) {
  T s = T(0);
  for (int c = 0; c < 3; ++c) {
    s += glm::dot(m[c], m[c]);
  }
  return std::sqrt(s);
}

// Levi-Civita sign of the axis triple (i, j, 3 - i - j): +1 for cyclic (x y z, y z x, z x y).
int parity_sign(int i, int j) {
  return j == (i + 1) % 3 ? 1 : -1;
}

// Angle c of a rotation about axis k from its matrix.
template <class T>
T angle_about_axis(const glm::mat<3, 3, T>& m, int k) {
  const int p = (k + 1) % 3;
  const int q = (k + 2) % 3;
  return std::atan2(at(m, q, p) - at(m, p, q), at(m, p, p) + at(m, q, q));
}

template <class T>
glm::vec<3, T> any_perpendicular(const glm::vec<3, T>& n) {
  // Cross with the coordinate axis least aligned with n.
  const glm::vec<3, T> a = glm::abs(n);
  glm::vec<3, T> e(T(0));
  if (a.x <= a.y && a.x <= a.z) {
    e.x = T(1);
  } else if (a.y <= a.z) {
    e.y = T(1);
  } else {
    e.z = T(1);
  }
  return glm::normalize(glm::cross(n, e));
}

}  // namespace

// --- Euler order names ---------------------------------------------------------------------------

std::string_view euler_order_name(EulerOrder order) {
  switch (order) {
    case EulerOrder::XYZ: return "XYZ";
    case EulerOrder::XZY: return "XZY";
    case EulerOrder::YXZ: return "YXZ";
    case EulerOrder::YZX: return "YZX";
    case EulerOrder::ZXY: return "ZXY";
    case EulerOrder::ZYX: return "ZYX";
    case EulerOrder::XYX: return "XYX";
    case EulerOrder::XZX: return "XZX";
    case EulerOrder::YXY: return "YXY";
    case EulerOrder::YZY: return "YZY";
    case EulerOrder::ZXZ: return "ZXZ";
    case EulerOrder::ZYZ: return "ZYZ";
  }
  return "?";
}

std::optional<EulerOrder> parse_euler_order(std::string_view name) {
  if (name.size() != 3) {
    return std::nullopt;
  }
  char up[3];
  for (int i = 0; i < 3; ++i) {
    up[i] = static_cast<char>(std::toupper(static_cast<unsigned char>(name[static_cast<std::size_t>(i)])));
  }
  const std::string_view u(up, 3);
  for (EulerOrder o : kAllEulerOrders) {
    if (euler_order_name(o) == u) {
      return o;
    }
  }
  return std::nullopt;
}

std::array<int, 3> euler_order_axes(EulerOrder order) {
  const std::string_view n = euler_order_name(order);
  return {n[0] - 'X', n[1] - 'X', n[2] - 'X'};
}

bool is_proper_euler(EulerOrder order) {
  const auto a = euler_order_axes(order);
  return a[0] == a[2];
}

// --- elementary rotations ------------------------------------------------------------------------

template <class T>
glm::mat<3, 3, T> axis_rotation_matrix(int axis, T angle) {
  const int p = (axis + 1) % 3;
  const int q = (axis + 2) % 3;
  const T c = std::cos(angle);
  const T s = std::sin(angle);
  glm::mat<3, 3, T> m(T(1));
  m[p][p] = c;
  m[q][q] = c;
  m[p][q] = s;   // row q, column p
  m[q][p] = -s;  // row p, column q
  return m;
}

template <class T>
glm::qua<T> axis_rotation_quat(int axis, T angle) {
  glm::qua<T> q(std::cos(angle / T(2)), T(0), T(0), T(0));
  q[axis] = std::sin(angle / T(2));  // GLM's operator[] indexes x, y, z, w
  return q;
}

template <class T>
glm::mat<3, 3, T> quat_to_matrix(const glm::qua<T>& q_in) {
  const glm::qua<T> q = quat_normalize(q_in);
  const T x = q.x, y = q.y, z = q.z, w = q.w;
  glm::mat<3, 3, T> m;
  m[0] = {T(1) - T(2) * (y * y + z * z), T(2) * (x * y + w * z), T(2) * (x * z - w * y)};
  m[1] = {T(2) * (x * y - w * z), T(1) - T(2) * (x * x + z * z), T(2) * (y * z + w * x)};
  m[2] = {T(2) * (x * z + w * y), T(2) * (y * z - w * x), T(1) - T(2) * (x * x + y * y)};
  return m;
}

template <class T>
glm::qua<T> matrix_to_quat(const glm::mat<3, 3, T>& m) {
  const T m00 = at(m, 0, 0), m11 = at(m, 1, 1), m22 = at(m, 2, 2);
  const T tr = m00 + m11 + m22;
  T x, y, z, w;
  // Shepperd 1978: take the square root of the largest of 4w^2, 4x^2, 4y^2, 4z^2 so that the
  // divisor is never small.
  if (tr >= m00 && tr >= m11 && tr >= m22) {
    const T r = std::sqrt(std::max(T(0), T(1) + tr));
    const T f = T(0.5) / r;
    w = T(0.5) * r;
    x = (at(m, 2, 1) - at(m, 1, 2)) * f;
    y = (at(m, 0, 2) - at(m, 2, 0)) * f;
    z = (at(m, 1, 0) - at(m, 0, 1)) * f;
  } else if (m00 >= m11 && m00 >= m22) {
    const T r = std::sqrt(std::max(T(0), T(1) + m00 - m11 - m22));
    const T f = T(0.5) / r;
    x = T(0.5) * r;
    w = (at(m, 2, 1) - at(m, 1, 2)) * f;
    y = (at(m, 0, 1) + at(m, 1, 0)) * f;
    z = (at(m, 0, 2) + at(m, 2, 0)) * f;
  } else if (m11 >= m22) {
    const T r = std::sqrt(std::max(T(0), T(1) - m00 + m11 - m22));
    const T f = T(0.5) / r;
    y = T(0.5) * r;
    w = (at(m, 0, 2) - at(m, 2, 0)) * f;
    x = (at(m, 0, 1) + at(m, 1, 0)) * f;
    z = (at(m, 1, 2) + at(m, 2, 1)) * f;
  } else {
    const T r = std::sqrt(std::max(T(0), T(1) - m00 - m11 + m22));
    const T f = T(0.5) / r;
    z = T(0.5) * r;
    w = (at(m, 1, 0) - at(m, 0, 1)) * f;
    x = (at(m, 0, 2) + at(m, 2, 0)) * f;
    y = (at(m, 1, 2) + at(m, 2, 1)) * f;
  }
  glm::qua<T> q(w, x, y, z);
  if (q.w < T(0)) {
    q = -q;
  }
  return quat_normalize(q);
}

// --- axis-angle ----------------------------------------------------------------------------------

template <class T>
glm::mat<3, 3, T> axis_angle_to_matrix(const glm::vec<3, T>& axis, T angle) {
  const T len = glm::length(axis);
  if (!(len > T(0))) {
    return glm::mat<3, 3, T>(T(1));
  }
  const glm::vec<3, T> k = axis / len;
  // Rodrigues 1840: R = I + sin(t) K + (1 - cos(t)) K^2 with K the cross-product matrix of k.
  glm::mat<3, 3, T> K(T(0));
  K[0][1] = k.z;  // K[col][row]
  K[1][0] = -k.z;
  K[0][2] = -k.y;
  K[2][0] = k.y;
  K[1][2] = k.x;
  K[2][1] = -k.x;
  return glm::mat<3, 3, T>(T(1)) + K * std::sin(angle) + (K * K) * (T(1) - std::cos(angle));
}

template <class T>
glm::qua<T> axis_angle_to_quat(const glm::vec<3, T>& axis, T angle) {
  const T len = glm::length(axis);
  if (!(len > T(0))) {
    return quat_identity<T>();
  }
  const glm::vec<3, T> v = axis * (std::sin(angle / T(2)) / len);
  return glm::qua<T>(std::cos(angle / T(2)), v.x, v.y, v.z);
}

template <class T>
AxisAngle<T> quat_to_axis_angle(const glm::qua<T>& q_in) {
  glm::qua<T> q = quat_normalize(q_in);
  if (q.w < T(0)) {
    q = -q;
  }
  const glm::vec<3, T> v(q.x, q.y, q.z);
  const T s = glm::length(v);
  AxisAngle<T> out;
  if (!(s > T(0))) {
    return out;
  }
  out.axis = v / s;
  // atan2 keeps precision at both ends, where acos(w) or asin(|v|) would not.
  out.angle = T(2) * std::atan2(s, q.w);
  return out;
}

template <class T>
AxisAngle<T> matrix_to_axis_angle(const glm::mat<3, 3, T>& m) {
  return quat_to_axis_angle(matrix_to_quat(m));
}

template <class T>
glm::qua<T> rotation_vector_to_quat(const glm::vec<3, T>& v) {
  return quat_exp_pure(v * T(0.5));
}

template <class T>
glm::vec<3, T> quat_to_rotation_vector(const glm::qua<T>& q) {
  const AxisAngle<T> aa = quat_to_axis_angle(q);
  return aa.axis * aa.angle;
}

// --- Euler angles --------------------------------------------------------------------------------

template <class T>
glm::mat<3, 3, T> euler_to_matrix(EulerOrder order, const glm::vec<3, T>& angles) {
  const auto ax = euler_order_axes(order);
  return axis_rotation_matrix(ax[0], angles[0]) * axis_rotation_matrix(ax[1], angles[1]) *
         axis_rotation_matrix(ax[2], angles[2]);
}

template <class T>
glm::qua<T> euler_to_quat(EulerOrder order, const glm::vec<3, T>& angles) {
  const auto ax = euler_order_axes(order);
  return quat_mul(quat_mul(axis_rotation_quat(ax[0], angles[0]), axis_rotation_quat(ax[1], angles[1])),
                  axis_rotation_quat(ax[2], angles[2]));
}

template <class T>
glm::vec<3, T> matrix_to_euler(EulerOrder order, const glm::mat<3, 3, T>& r) {
  const auto ax = euler_order_axes(order);
  const int i = ax[0];
  const int j = ax[1];
  const int k = 3 - i - j;  // the axis not among the first two
  const T s = T(parity_sign(i, j));
  const bool proper = ax[0] == ax[2];

  T a, b, c;
  bool locked;
  if (!proper) {
    // R(i,k) = s sin b, |cos b| = |row i without column k|.
    const T cb = std::hypot(at(r, i, i), at(r, i, j));
    b = std::atan2(s * at(r, i, k), cb);
    locked = cb <= euler_gimbal_threshold<T>();
    if (!locked) {
      a = std::atan2(-s * at(r, j, k), at(r, k, k));
    }
  } else {
    // R(i,i) = cos b, sin b = |row i without column i|.
    const T sb = std::hypot(at(r, i, j), at(r, i, k));
    b = std::atan2(sb, at(r, i, i));
    locked = sb <= euler_gimbal_threshold<T>();
    if (!locked) {
      a = std::atan2(at(r, j, i), -s * at(r, k, i));
    }
  }
  if (locked) {
    // Gimbal lock: the first and third axes coincide; column j equals R_i(a) e_j, which fixes a
    // when c = 0 (documented choice).
    a = std::atan2(s * at(r, k, j), at(r, j, j));
    c = T(0);
  } else {
    // The third angle from what remains after undoing the first two, so that a's rounding error
    // near the lock is compensated instead of propagated (as in Eigen's eulerAngles).
    const glm::mat<3, 3, T> rest =
        axis_rotation_matrix(j, -b) * axis_rotation_matrix(i, -a) * r;
    c = angle_about_axis(rest, ax[2]);
  }
  return {a, b, c};
}

template <class T>
glm::vec<3, T> quat_to_euler(EulerOrder order, const glm::qua<T>& q) {
  return matrix_to_euler(order, quat_to_matrix(q));
}

// --- checks and repair ---------------------------------------------------------------------------

template <class T>
T orthonormality_error(const glm::mat<3, 3, T>& m) {
  const glm::mat<3, 3, T> g = glm::transpose(m) * m;
  T e = T(0);
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) {
      e = std::max(e, std::abs(g[c][r] - (r == c ? T(1) : T(0))));
    }
  }
  return e;
}

template <class T>
bool is_rotation(const glm::mat<3, 3, T>& m, T tol) {
  // NaN compares false, so a non-finite matrix is never a rotation.
  return orthonormality_error(m) <= tol && std::abs(glm::determinant(m) - T(1)) <= tol;
}

template <class T>
glm::mat<3, 3, T> orthonormalize_gram_schmidt(const glm::mat<3, 3, T>& m) {
  const T l0 = glm::length(m[0]);
  if (!(l0 > T(0)) || !std::isfinite(l0)) {
    return glm::mat<3, 3, T>(T(1));
  }
  const glm::vec<3, T> c0 = m[0] / l0;
  glm::vec<3, T> c1 = m[1];
  // Two passes of modified Gram-Schmidt ("twice is enough", Giraud et al. 2005).
  for (int pass = 0; pass < 2; ++pass) {
    c1 -= c0 * glm::dot(c0, c1);
  }
  const T l1 = glm::length(c1);
  if (l1 > std::numeric_limits<T>::epsilon() * T(16) * glm::length(m[1])) {
    c1 /= l1;
  } else {
    c1 = any_perpendicular(c0);
  }
  glm::mat<3, 3, T> out;
  out[0] = c0;
  out[1] = c1;
  out[2] = glm::cross(c0, c1);
  return out;
}

namespace {

// Polar factors from a one-sided Jacobi SVD (Hestenes 1958; Demmel and Veselic 1992 for its
// relative accuracy on graded matrices): rotate pairs of columns of A = M V until they are
// orthogonal, then A = U Sigma. Robust for any condition number and for singular M.
template <class T>
PolarDecomposition<T> polar_from_svd(const glm::mat<3, 3, T>& m, bool allow_mirror = true) {
  glm::mat<3, 3, T> a = m;
  glm::mat<3, 3, T> v(T(1));
  const T eps = std::numeric_limits<T>::epsilon();
  for (int sweep = 0; sweep < 64; ++sweep) {
    bool rotated = false;
    for (int p = 0; p < 2; ++p) {
      for (int q = p + 1; q < 3; ++q) {
        const T alpha = glm::dot(a[p], a[p]);
        const T beta = glm::dot(a[q], a[q]);
        const T gamma = glm::dot(a[p], a[q]);
        if (!(std::abs(gamma) > eps * std::sqrt(alpha * beta))) continue;
        rotated = true;
        // Rutishauser's stable Jacobi rotation: t = tan of the angle zeroing a_p . a_q.
        const T zeta = (beta - alpha) / (T(2) * gamma);
        const T t = (zeta >= T(0) ? T(1) : T(-1)) / (std::abs(zeta) + std::sqrt(T(1) + zeta * zeta));
        const T c = T(1) / std::sqrt(T(1) + t * t);
        const T sn = c * t;
        const glm::vec<3, T> ap = a[p], aq = a[q], vp = v[p], vq = v[q];
        a[p] = ap * c - aq * sn;
        a[q] = ap * sn + aq * c;
        v[p] = vp * c - vq * sn;
        v[q] = vp * sn + vq * c;
      }
    }
    if (!rotated) break;
  }
  // Singular values in decreasing order.
  T sigma[3] = {glm::length(a[0]), glm::length(a[1]), glm::length(a[2])};
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2 - i; ++j) {
      if (sigma[j] < sigma[j + 1]) {
        std::swap(sigma[j], sigma[j + 1]);
        std::swap(a[j], a[j + 1]);
        std::swap(v[j], v[j + 1]);
      }
    }
  }
  // U = [u0, u1, u0 x u1] (proper); directions with no singular value to give them are completed
  // orthogonally, and a zero matrix gets U = V = I.
  const T tiny = eps * T(16) * sigma[0];
  glm::mat<3, 3, T> u(T(1));
  if (sigma[0] > T(0)) {
    u[0] = a[0] / sigma[0];
    u[1] = sigma[1] > tiny ? a[1] / sigma[1] : any_perpendicular(u[0]);
    u[1] = glm::normalize(u[1] - u[0] * glm::dot(u[0], u[1]));
    u[2] = glm::cross(u[0], u[1]);
  }
  // M = U diag(s0, s1, s2) V^T with s2 = u2 . (M v2) signed.
  const T s2 = glm::dot(u[2], a[2]);
  const T det_v = glm::determinant(v);
  // Mirrored: det m < 0 with a numerically non-zero smallest singular value.
  const bool mirrored = allow_mirror && s2 * det_v < T(0) && std::abs(s2) > tiny;
  glm::mat<3, 3, T> d(T(1));
  PolarDecomposition<T> out;
  if (mirrored) {
    // Q = U diag(1, 1, sign s2) V^T has det -1; rotation = -Q (SPEC section 3).
    d[2][2] = s2 < T(0) ? T(-1) : T(1);
    out.rotation = -(u * d * glm::transpose(v));
    out.reflection = true;
  } else {
    // The nearest proper rotation: det(U diag(1, 1, det V) V^T) = +1.
    d[2][2] = det_v < T(0) ? T(-1) : T(1);
    out.rotation = u * d * glm::transpose(v);
  }
  glm::mat<3, 3, T> st = glm::transpose(out.rotation) * m;
  out.stretch = (st + glm::transpose(st)) * T(0.5);
  out.svd = true;
  return out;
}

}  // namespace

template <class T>
PolarDecomposition<T> nearest_rotation_decompose(const glm::mat<3, 3, T>& m) {
  PolarDecomposition<T> out;
  if (!std::isfinite(frobenius(m))) {
    out.stretch = m;
    return out;
  }
  return polar_from_svd(m, false);
}

template <class T>
PolarDecomposition<T> polar_decompose(const glm::mat<3, 3, T>& m, T tol, int max_iterations) {
  PolarDecomposition<T> out;
  const T norm = frobenius(m);
  const T det = glm::determinant(m);
  if (!std::isfinite(norm)) {
    out.stretch = m;
    return out;
  }
  if (!(norm > T(0)) || std::abs(det) <= std::numeric_limits<T>::epsilon() * norm * norm * norm) {
    return polar_from_svd(m);
  }
  glm::mat<3, 3, T> x = m;
  bool scaled = true;
  bool finishing = false;
  const T sqrt_tol = std::sqrt(tol);
  for (int it = 0; it < max_iterations; ++it) {
    const glm::mat<3, 3, T> xi_t = glm::transpose(glm::inverse(x));
    // Higham 1986: Newton for the polar factor with Frobenius-norm scaling gamma, which brings the
    // singular values towards 1 fast; scaling is dropped near convergence (quadratic phase).
    T g = T(1);
    if (scaled) {
      g = std::sqrt(frobenius(xi_t) / frobenius(x));
    }
    const glm::mat<3, 3, T> next = (x * g + xi_t * (T(1) / g)) * T(0.5);
    const T diff = frobenius(next - x);
    const T nn = frobenius(next);
    x = next;
    out.iterations = it + 1;
    if (diff <= tol * nn || finishing) {
      out.converged = true;
      break;
    }
    if (diff <= T(1e-2) * nn) {
      scaled = false;
    }
    // Quadratic convergence: one more step after the difference falls below sqrt(tol) suffices.
    if (diff <= sqrt_tol * nn) {
      finishing = true;
    }
  }
  if (!out.converged) {
    const int iterations = out.iterations;
    out = polar_from_svd(m);
    out.iterations = iterations;
    return out;
  }
  glm::mat<3, 3, T> s = glm::transpose(x) * m;
  s = (s + glm::transpose(s)) * T(0.5);
  if (glm::determinant(x) < T(0)) {
    x = -x;
    s = -s;
    out.reflection = true;
  }
  out.rotation = x;
  out.stretch = s;
  return out;
}

template <class T>
TrsDecomposition<T> decompose_trs(const glm::mat<4, 4, T>& m, T tol) {
  TrsDecomposition<T> out;
  out.translation = glm::vec<3, T>(m[3]);
  out.projective = std::abs(m[0][3]) > tol || std::abs(m[1][3]) > tol || std::abs(m[2][3]) > tol ||
                   std::abs(m[3][3] - T(1)) > tol;

  glm::vec<3, T> n[3];
  bool zero[3];
  T largest = T(0);
  for (int c = 0; c < 3; ++c) {
    out.scale[c] = glm::length(glm::vec<3, T>(m[c]));
    largest = std::max(largest, out.scale[c]);
  }
  const T tiny = std::numeric_limits<T>::epsilon() * T(16) * std::max(T(1), largest);
  int zeros = 0;
  for (int c = 0; c < 3; ++c) {
    zero[c] = !(out.scale[c] > tiny);
    zeros += zero[c] ? 1 : 0;
    n[c] = zero[c] ? glm::vec<3, T>(T(0)) : glm::vec<3, T>(m[c]) / out.scale[c];
  }
  // A zero-scale axis carries no direction: rebuild it (and, if needed, a second one) orthogonally.
  if (zeros == 1) {
    const int k = zero[0] ? 0 : (zero[1] ? 1 : 2);
    const glm::vec<3, T> cr = glm::cross(n[(k + 1) % 3], n[(k + 2) % 3]);
    const T l = glm::length(cr);
    if (l > tiny) {
      n[k] = cr / l;
    } else {
      zero[(k + 2) % 3] = true;  // the other two are parallel: treat as two zero axes
      zeros = 2;
    }
  }
  if (zeros == 2) {
    const int r = !zero[0] ? 0 : (!zero[1] ? 1 : 2);
    n[(r + 1) % 3] = any_perpendicular(n[r]);
    n[(r + 2) % 3] = glm::cross(n[r], n[(r + 1) % 3]);
  } else if (zeros == 3) {
    n[0] = {T(1), T(0), T(0)};
    n[1] = {T(0), T(1), T(0)};
    n[2] = {T(0), T(0), T(1)};
  }
  for (int a = 0; a < 3; ++a) {
    for (int b = a + 1; b < 3; ++b) {
      out.shear = std::max(out.shear, std::abs(glm::dot(n[a], n[b])));
    }
  }
  out.has_shear = out.shear > tol;

  glm::mat<3, 3, T> basis(n[0], n[1], n[2]);
  if (glm::determinant(basis) < T(0)) {
    // Documented choice: the reflection goes into scale.x.
    basis[0] = -basis[0];
    out.scale.x = -out.scale.x;
    out.negative_determinant = true;
  }
  const PolarDecomposition<T> p = polar_decompose(basis);
  out.rotation = matrix_to_quat(p.rotation);
  return out;
}

// --- explicit instantiations ---------------------------------------------------------------------

#define VKSKIN_INSTANTIATE_ROTATION(T)                                                                  \
  template glm::mat<3, 3, T> axis_rotation_matrix<T>(int, T);                                         \
  template glm::qua<T> axis_rotation_quat<T>(int, T);                                                 \
  template glm::mat<3, 3, T> quat_to_matrix<T>(const glm::qua<T>&);                                   \
  template glm::qua<T> matrix_to_quat<T>(const glm::mat<3, 3, T>&);                                   \
  template glm::mat<3, 3, T> axis_angle_to_matrix<T>(const glm::vec<3, T>&, T);                       \
  template glm::qua<T> axis_angle_to_quat<T>(const glm::vec<3, T>&, T);                               \
  template AxisAngle<T> quat_to_axis_angle<T>(const glm::qua<T>&);                                    \
  template AxisAngle<T> matrix_to_axis_angle<T>(const glm::mat<3, 3, T>&);                            \
  template glm::qua<T> rotation_vector_to_quat<T>(const glm::vec<3, T>&);                             \
  template glm::vec<3, T> quat_to_rotation_vector<T>(const glm::qua<T>&);                             \
  template glm::mat<3, 3, T> euler_to_matrix<T>(EulerOrder, const glm::vec<3, T>&);                   \
  template glm::qua<T> euler_to_quat<T>(EulerOrder, const glm::vec<3, T>&);                           \
  template glm::vec<3, T> matrix_to_euler<T>(EulerOrder, const glm::mat<3, 3, T>&);                   \
  template glm::vec<3, T> quat_to_euler<T>(EulerOrder, const glm::qua<T>&);                           \
  template T orthonormality_error<T>(const glm::mat<3, 3, T>&);                                       \
  template bool is_rotation<T>(const glm::mat<3, 3, T>&, T);                                          \
  template glm::mat<3, 3, T> orthonormalize_gram_schmidt<T>(const glm::mat<3, 3, T>&);                \
  template PolarDecomposition<T> polar_decompose<T>(const glm::mat<3, 3, T>&, T, int);                \
  template PolarDecomposition<T> nearest_rotation_decompose<T>(const glm::mat<3, 3, T>&);             \
  template TrsDecomposition<T> decompose_trs<T>(const glm::mat<4, 4, T>&, T);

VKSKIN_INSTANTIATE_ROTATION(float)
VKSKIN_INSTANTIATE_ROTATION(double)

#undef VKSKIN_INSTANTIATE_ROTATION

}  // namespace vkskin
