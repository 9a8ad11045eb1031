// SPDX-License-Identifier: MIT
// Rotation representations and conversions: 3x3 rotation matrix, unit quaternion, axis-angle and
// Euler / fixed angles in all 12 orders; rotation checks, Gram-Schmidt, polar decomposition and TRS
// decomposition of an affine 4x4.
//
// Conventions (SPEC section 1): column-major matrices acting on column vectors, m[col][row];
// quaternions per quat.hpp; angles in radians; right-hand rule.
//
// Euler orders name three axes in matrix-product order, left to right: order ZYX with angles
// (a, b, c) is R = Rz(a) * Ry(b) * Rx(c) (fixed/extrinsic x, then y, then z; or intrinsic z, y', x'').
// A BVH channel list "Zrotation Xrotation Yrotation" is EulerOrder::ZXY with the angles in file order.
//
// Ranges returned by matrix_to_euler / quat_to_euler (a, b, c):
//   Tait-Bryan orders (three distinct axes): a, c in (-pi, pi], b in [-pi/2, pi/2].
//   Proper Euler orders (first == third axis): a, c in (-pi, pi], b in [0, pi].
// Gimbal lock (Tait-Bryan |cos b| ~ 0, proper Euler sin b ~ 0; threshold euler_gimbal_threshold<T>()):
//   the third angle c is set to exactly 0 and the whole remaining rotation about the first axis goes
//   into a. The returned angles still reproduce the matrix.
//
// Every template is explicitly instantiated for float and double in rotation.cpp.
#pragma once

#include "vkskin/math/quat.hpp"

#include <array>
#include <limits>
#include <optional>
#include <string_view>

namespace vkskin {

enum class EulerOrder {
  XYZ, XZY, YXZ, YZX, ZXY, ZYX,  ///< Tait-Bryan
  XYX, XZX, YXY, YZY, ZXZ, ZYZ,  ///< proper Euler
};

inline constexpr std::array<EulerOrder, 12> kAllEulerOrders = {
    EulerOrder::XYZ, EulerOrder::XZY, EulerOrder::YXZ, EulerOrder::YZX, EulerOrder::ZXY, EulerOrder::ZYX,
    EulerOrder::XYX, EulerOrder::XZX, EulerOrder::YXY, EulerOrder::YZY, EulerOrder::ZXZ, EulerOrder::ZYZ};

/// Name such as "ZXY".
std::string_view euler_order_name(EulerOrder order);
/// Parses "ZXY" (case-insensitive, exactly three letters); nullopt for anything else.
std::optional<EulerOrder> parse_euler_order(std::string_view name);
/// Axis indices (0 = x, 1 = y, 2 = z) in matrix-product order, e.g. ZXY -> {2, 0, 1}.
std::array<int, 3> euler_order_axes(EulerOrder order);
/// True for the six orders whose first and third axes coincide (XYX ...).
bool is_proper_euler(EulerOrder order);

/// Below this |cos b| (Tait-Bryan) or sin b (proper Euler) matrix_to_euler applies the gimbal rule.
template <class T>
constexpr T euler_gimbal_threshold() {
  return T(8) * std::numeric_limits<T>::epsilon();
}

template <class T>
struct AxisAngle {
  glm::vec<3, T> axis{T(1), T(0), T(0)};  ///< unit
  T angle{0};                             ///< radians
};

// --- elementary rotations and conversions -----------------------------------------------------

/// Rotation by angle about coordinate axis 0, 1 or 2 (Rx, Ry, Rz).
template <class T>
glm::mat<3, 3, T> axis_rotation_matrix(int axis, T angle);
template <class T>
glm::qua<T> axis_rotation_quat(int axis, T angle);

/// Unit quaternion -> rotation matrix (the input is normalized first).
template <class T>
glm::mat<3, 3, T> quat_to_matrix(const glm::qua<T>& q);
/// Rotation matrix -> unit quaternion with w >= 0, by Shepperd's largest-component branch.
template <class T>
glm::qua<T> matrix_to_quat(const glm::mat<3, 3, T>& m);

/// Rodrigues: R = I + sin(t) K + (1 - cos(t)) K^2; the axis is normalized first (zero axis -> I).
template <class T>
glm::mat<3, 3, T> axis_angle_to_matrix(const glm::vec<3, T>& axis, T angle);
template <class T>
glm::qua<T> axis_angle_to_quat(const glm::vec<3, T>& axis, T angle);
/// Angle in [0, pi]; at angle 0 the axis is (1, 0, 0).
template <class T>
AxisAngle<T> quat_to_axis_angle(const glm::qua<T>& q);
template <class T>
AxisAngle<T> matrix_to_axis_angle(const glm::mat<3, 3, T>& m);
/// Rotation vector (axis * angle) forms.
template <class T>
glm::qua<T> rotation_vector_to_quat(const glm::vec<3, T>& v);
template <class T>
glm::vec<3, T> quat_to_rotation_vector(const glm::qua<T>& q);

/// Euler / fixed angles (a, b, c) in radians, see the header comment for order, ranges and gimbal rule.
template <class T>
glm::mat<3, 3, T> euler_to_matrix(EulerOrder order, const glm::vec<3, T>& angles);
template <class T>
glm::qua<T> euler_to_quat(EulerOrder order, const glm::vec<3, T>& angles);
template <class T>
glm::vec<3, T> matrix_to_euler(EulerOrder order, const glm::mat<3, 3, T>& m);
template <class T>
glm::vec<3, T> quat_to_euler(EulerOrder order, const glm::qua<T>& q);

// --- checks and repair ------------------------------------------------------------------------

/// True when max |(M^T M - I)_ij| <= tol and |det M - 1| <= tol.
template <class T>
bool is_rotation(const glm::mat<3, 3, T>& m, T tol);
/// Largest element of |M^T M - I|, a measure of drift.
template <class T>
T orthonormality_error(const glm::mat<3, 3, T>& m);

/// Re-orthonormalizes a drifted rotation: column 0 normalized, column 1 made orthogonal to it (modified
/// Gram-Schmidt, two passes), column 2 = column 0 x column 1, so the result is always a proper
/// rotation (det +1) even if the input's third column pointed the other way.
template <class T>
glm::mat<3, 3, T> orthonormalize_gram_schmidt(const glm::mat<3, 3, T>& m);

template <class T>
struct PolarDecomposition {
  glm::mat<3, 3, T> rotation{T(1)};  ///< proper rotation, det +1
  glm::mat<3, 3, T> stretch{T(1)};   ///< symmetric; m = rotation * stretch
  bool reflection = false;           ///< det(m) < 0: stretch is then negative definite
  bool converged = false;            ///< Newton converged; false for a singular input or the SVD fallback
  bool svd = false;                  ///< the result came from the SVD fallback
  int iterations = 0;
};

/// Polar decomposition m = R * S by Higham's scaled Newton iteration X <- (g X + X^-T / g) / 2.
/// For det(m) > 0, S is symmetric positive definite (the stretch). For det(m) < 0 the orthogonal polar
/// factor Q has det -1; the documented choice is rotation = -Q, stretch = -S (so m = rotation * stretch
/// still holds and rotation is proper) with reflection = true.
/// Fallback (svd = true, converged = false): where Newton does not converge within max_iterations
/// (condition numbers from ~1e9 on) or m is singular (|det m| <= eps |m|_F^3, or not finite norm),
/// the factors come from a one-sided Jacobi SVD m = U diag(s) V^T, U = [u0, u1, u0 x u1]:
/// a regular m takes the polar factor with the sign rule above; a singular m takes the nearest
/// proper rotation U diag(1, 1, det V) V^T (a zero direction is completed orthogonally, a zero m
/// gives the identity). stretch = sym(rotation^T m) in every case, so rotation * stretch = m.
template <class T>
PolarDecomposition<T> polar_decompose(const glm::mat<3, 3, T>& m, T tol = std::numeric_limits<T>::epsilon() * T(16),
                                      int max_iterations = 100);

/// The SVD path of polar_decompose without its mirror rule: rotation = U diag(1, 1, det V) V^T,
/// the nearest proper rotation to m, for every m (a zero direction completed orthogonally, a zero m
/// gives the identity), stretch = sym(rotation^T m), svd = true. For a regular m with det > 0 this
/// is the polar factor; for det < 0 it is not -Q. The skinning of SPEC 3's singular joints uses it:
/// their determinant counts as zero, so its sign chooses nothing (shaders/quat.glsl ports it).
template <class T>
PolarDecomposition<T> nearest_rotation_decompose(const glm::mat<3, 3, T>& m);

template <class T>
struct TrsDecomposition {
  glm::vec<3, T> translation{T(0)};
  glm::qua<T> rotation{T(1), T(0), T(0), T(0)};
  glm::vec<3, T> scale{T(1)};
  bool has_shear = false;       ///< columns of the 3x3 part not orthogonal within the tolerance
  bool negative_determinant = false;
  bool projective = false;      ///< bottom row was not (0, 0, 0, 1) within the tolerance
  T shear = T(0);               ///< largest |cos| between two normalized columns
};

/// Decomposes an affine 4x4 into translation, rotation and scale with m ~ T * R * S (SPEC section 1).
/// Scale is the length of each column of the 3x3 part. Negative determinant: the documented choice is
/// to negate scale.x (as three.js does) so that rotation stays proper; negative_determinant = true.
/// With shear (has_shear = true) the rotation is the polar (nearest) rotation of the column-normalized
/// 3x3 part and T * R * S does not reproduce m. A zero-length column is rebuilt from the others.
template <class T>
TrsDecomposition<T> decompose_trs(const glm::mat<4, 4, T>& m, T tol = T(1e-5));

}  // namespace vkskin
