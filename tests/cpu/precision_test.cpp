// SPDX-License-Identifier: MIT
// SPEC section 3: rotation keys are normalized in double and rounded once. A float q * (1 / len)
// rounds twice; a x100 scaled rig 13 levels deep turns that into 1e-3 errors in world matrices.
#include "vkskin/cpu/reference.hpp"
#include "vkskin/model/clip.hpp"
#include "vkskin/model/skeleton.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace vkskin::cpu {
namespace {

using LD = long double;

// A quaternion normalized in long double, then rounded to float once: the best float key.
glm::quat rounded_once(const glm::quat& q) {
  const LD x = q.x, y = q.y, z = q.z, w = q.w;
  const LD len = std::sqrt(x * x + y * y + z * z + w * w);
  return glm::quat(float(w / len), float(x / len), float(y / len), float(z / len));
}

// Column-major 4x4 in long double, independent of the library.
struct M4 {
  LD m[4][4] = {};
};

M4 mul(const M4& a, const M4& b) {
  M4 r;
  for (int c = 0; c < 4; ++c) {
    for (int row = 0; row < 4; ++row) {
      LD s = 0;
      for (int k = 0; k < 4; ++k) s += a.m[k][row] * b.m[c][k];
      r.m[c][row] = s;
    }
  }
  return r;
}

M4 trs(const glm::vec3& t, const glm::quat& q, const glm::vec3& s) {
  LD x = q.x, y = q.y, z = q.z, w = q.w;
  const LD len = std::sqrt(x * x + y * y + z * z + w * w);
  x /= len, y /= len, z /= len, w /= len;
  const LD r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w)},
                      {2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w)},
                      {2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)}};
  M4 out;
  for (int c = 0; c < 3; ++c) {
    for (int row = 0; row < 3; ++row) out.m[c][row] = r[c][row] * LD(s[c]);
  }
  out.m[3][0] = t.x, out.m[3][1] = t.y, out.m[3][2] = t.z, out.m[3][3] = 1;
  return out;
}

// 13 levels, scale 100 at the root (an FBX2glTF export), rotations off unit length by up to 2e-4.
Skeleton deep_scaled_rig(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Skeleton s;
  for (int j = 0; j < 13; ++j) {
    s.parents.push_back(j - 1);
    Transform t;
    t.translation = j == 0 ? glm::vec3(0) : glm::vec3(20 * u(rng), 30 + 10 * u(rng), 20 * u(rng));
    const glm::quat q = glm::normalize(glm::quat(1.0f + u(rng), u(rng), u(rng), u(rng)));
    const float f = 1.0f + 2e-4f * u(rng);
    t.rotation = glm::quat(q.w * f, q.x * f, q.y * f, q.z * f);
    t.scale = glm::vec3(j == 0 ? 100.0f : 1.0f);
    s.rest.push_back(t);
  }
  return s;
}

TEST(Precision, ValidateSkeletonRoundsRotationsOnce) {
  for (uint32_t seed = 0; seed < 200; ++seed) {
    Skeleton s = deep_scaled_rig(seed);
    const Skeleton file = s;
    validate_skeleton(s);
    for (size_t j = 0; j < s.joint_count(); ++j) {
      const glm::quat best = rounded_once(file.rest[j].rotation);
      for (int c = 0; c < 4; ++c) {
        EXPECT_EQ(s.rest[j].rotation[c], best[c]) << "seed " << seed << " joint " << j;
      }
    }
  }
}

TEST(Precision, ValidateClipRoundsRotationKeysOnce) {
  Skeleton s;
  s.parents = {-1};
  s.rest.resize(1);
  validate_skeleton(s);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Clip c;
  c.joints.resize(1);
  Track<glm::quat>& r = c.joints[0].rotation;
  for (int k = 0; k < 2000; ++k) {
    r.times.push_back(float(k));
    const glm::quat q = glm::normalize(glm::quat(u(rng), u(rng), u(rng), u(rng)));
    const float f = 1.0f + 2e-4f * u(rng);
    r.values.push_back(glm::quat(q.w * f, q.x * f, q.y * f, q.z * f));
  }
  const Track<glm::quat> file = r;
  validate_clip(c, s);
  int off = 0;
  for (size_t k = 0; k < r.values.size(); ++k) {
    const glm::quat best = rounded_once(file.values[k]);
    for (int i = 0; i < 4; ++i) off += r.values[k][i] != best[i];
  }
  EXPECT_EQ(off, 0);
}

TEST(Precision, DeepScaledRigWorldMatricesMatchLongDouble) {
  double worst = 0.0, largest = 0.0;
  for (uint32_t seed = 0; seed < 20; ++seed) {
    Skeleton s = deep_scaled_rig(seed);
    const Skeleton file = s;
    validate_skeleton(s);
    const std::vector<glm::dmat4> world = compose(s, rest_pose(s));
    // Truth: the file's rotations normalized exactly and rounded once (the stored keys SPEC 3
    // asks for), composed in long double.
    M4 w;
    for (size_t j = 0; j < s.joint_count(); ++j) {
      const M4 local = trs(file.rest[j].translation, rounded_once(file.rest[j].rotation), file.rest[j].scale);
      w = j == 0 ? local : mul(w, local);
      for (int c = 0; c < 4; ++c) {
        for (int row = 0; row < 4; ++row) {
          worst = std::max(worst, double(std::abs(w.m[c][row] - LD(world[j][c][row]))));
          largest = std::max(largest, double(std::abs(w.m[c][row])));
        }
      }
    }
  }
  // Translations reach ~5e4; double composition achieves 1.2e-11 here, float normalization 2.9e-3.
  EXPECT_GT(largest, 1e4);
  EXPECT_LT(worst, 1e-9);
}

TEST(Precision, SampledRotationsAreRenormalizedInDouble) {
  Track<glm::quat> t;
  t.interpolation = Interpolation::Step;
  t.times = {0.0f};
  t.values = {glm::quat(1.0002f, 0.0f, 0.0f, 0.0f)};  // not validated: the reference still normalizes
  const glm::dquat q = sample_track(t, 0.0);
  EXPECT_EQ(q.w, 1.0);
  // compose normalizes its input rotations in double too.
  Skeleton s;
  s.parents = {-1};
  s.rest.resize(1);
  LocalPose pose = rest_pose(s);
  pose.rotation[0] = glm::dquat(2.0, 0.0, 0.0, 0.0);
  EXPECT_EQ(compose(s, pose)[0], glm::dmat4(1.0));
}

}  // namespace
}  // namespace vkskin::cpu
