// SPDX-License-Identifier: MIT
// Helpers shared by the math tests; they deliberately avoid the library's own conversions.
#pragma once

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cmath>
#include <random>

namespace vkskin::test {

// Builds a matrix from elements written row by row, as on paper.
inline glm::dmat3 rows(double a00, double a01, double a02, double a10, double a11, double a12, double a20,
                       double a21, double a22) {
  glm::dmat3 m;
  m[0] = {a00, a10, a20};
  m[1] = {a01, a11, a21};
  m[2] = {a02, a12, a22};
  return m;
}

template <int N, class T>
T max_abs_diff(const glm::mat<N, N, T>& a, const glm::mat<N, N, T>& b) {
  T e = T(0);
  for (int c = 0; c < N; ++c) {
    for (int r = 0; r < N; ++r) {
      e = std::max(e, std::abs(a[c][r] - b[c][r]));
    }
  }
  return e;
}

template <class T>
T quat_diff_up_to_sign(const glm::qua<T>& a, const glm::qua<T>& b) {
  T dp = T(0), dm = T(0);
  for (int i = 0; i < 4; ++i) {
    dp = std::max(dp, std::abs(a[i] - b[i]));
    dm = std::max(dm, std::abs(a[i] + b[i]));
  }
  return std::min(dp, dm);
}

// Uniform random unit quaternion: a normalized 4D Gaussian sample.
inline glm::dquat random_quat(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (;;) {
    const double x = n(rng), y = n(rng), z = n(rng), w = n(rng);
    const double l = std::sqrt(x * x + y * y + z * z + w * w);
    if (l > 1e-3) {
      return glm::dquat(w / l, x / l, y / l, z / l);
    }
  }
}

inline glm::dvec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (;;) {
    const glm::dvec3 v(n(rng), n(rng), n(rng));
    const double l = glm::length(v);
    if (l > 1e-3) {
      return v / l;
    }
  }
}

// Rotation matrix of a unit quaternion, textbook formula (written independently of the library).
inline glm::dmat3 ref_quat_matrix(const glm::dquat& q) {
  const double x = q.x, y = q.y, z = q.z, w = q.w;
  return rows(1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),  //
              2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),  //
              2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y));
}

// Rodrigues' formula written element by element: R_ij = cos t d_ij + (1 - cos t) k_i k_j - sin t e_ijl k_l.
inline glm::dmat3 ref_rodrigues(const glm::dvec3& k, double t) {
  const double c = std::cos(t), s = std::sin(t), v = 1 - c;
  return rows(c + v * k.x * k.x, v * k.x * k.y - s * k.z, v * k.x * k.z + s * k.y,  //
              v * k.y * k.x + s * k.z, c + v * k.y * k.y, v * k.y * k.z - s * k.x,  //
              v * k.z * k.x - s * k.y, v * k.z * k.y + s * k.x, c + v * k.z * k.z);
}

inline glm::dmat3 ref_rx(double t) {
  return rows(1, 0, 0, 0, std::cos(t), -std::sin(t), 0, std::sin(t), std::cos(t));
}
inline glm::dmat3 ref_ry(double t) {
  return rows(std::cos(t), 0, std::sin(t), 0, 1, 0, -std::sin(t), 0, std::cos(t));
}
inline glm::dmat3 ref_rz(double t) {
  return rows(std::cos(t), -std::sin(t), 0, std::sin(t), std::cos(t), 0, 0, 0, 1);
}
inline glm::dmat3 ref_axis(char axis, double t) {
  return axis == 'X' ? ref_rx(t) : axis == 'Y' ? ref_ry(t) : ref_rz(t);
}

}  // namespace vkskin::test
