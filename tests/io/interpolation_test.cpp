// SPDX-License-Identifier: MIT
// InterpolationTest.glb: sampled values of its STEP / LINEAR / CUBICSPLINE animations at several
// times, against values computed here from the file's keys with the glTF 2.0 formulas (Appendix
// C): the keys are copied from the file (float32), the interpolation is written out by hand.
#include "test_util.hpp"

#include "vkskin/cpu/reference.hpp"

#include <cmath>

using namespace vkskin;
using namespace vkskin::io;
using namespace vkskin::io::test;

namespace {

using V4 = std::array<double, 4>;

// Key times, as float32 in the file.
const double kT5[] = {double(0.0416666679084301f), double(0.4166666567325592f), 0.875, 1.25, double(1.6666666269302368f)};
const double kR5[] = {0.0, double(0.4166666567325592f), 0.875, 1.25, double(1.7083333730697632f)};
const double kTr5[] = {0.0, double(0.4166666567325592f), double(0.8333333134651184f), 1.25, double(1.6666666269302368f)};
const double kStepTr5[] = {0.0, double(0.4583333432674408f), double(0.8333333134651184f), double(1.2916666269302368f),
                           double(1.7083333730697632f)};

const V4 kQuat[] = {{0, 0, 0, 1},
                    {0, 0, double(-0.3826834559440613f), double(0.9238795638084412f)},
                    {0, 0, double(-0.7071068286895752f), double(0.7071068286895752f)},
                    {0, 0, double(-0.9238795042037964f), double(0.38268348574638367f)},
                    {0, 0, -1.0, double(-4.371138828673793e-08f)}};

// Segment k and fraction u of t in times (clamped outside).
void segment(const double* times, double t, size_t& k, double& u) {
  k = 0;
  while (k + 2 < 5 && t >= times[k + 1]) ++k;
  u = (t - times[k]) / (times[k + 1] - times[k]);
}

double hermite(double v0, double b0, double a1, double v1, double u, double td) {
  const double u2 = u * u, u3 = u2 * u;
  return (2 * u3 - 3 * u2 + 1) * v0 + (u3 - 2 * u2 + u) * td * b0 + (-2 * u3 + 3 * u2) * v1 + (u3 - u2) * td * a1;
}

V4 slerp(V4 a, V4 b, double u) {
  double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  if (d < 0) {
    for (double& x : b) x = -x;
    d = -d;
  }
  const double om = std::acos(std::min(d, 1.0));
  const double wa = std::sin((1 - u) * om) / std::sin(om), wb = std::sin(u * om) / std::sin(om);
  return {wa * a[0] + wb * b[0], wa * a[1] + wb * b[1], wa * a[2] + wb * b[2], wa * a[3] + wb * b[3]};
}

struct Sampled {
  glm::dvec3 t, s;
  glm::dquat r;
};

Sampled sample(const Asset& a, size_t clip, int node, double t) {
  const cpu::LocalPose p = cpu::sample_clip(a.skeleton, &a.clips[clip], t, WrapMode::Clamp);
  const size_t j = size_t(a.joint_of_node[size_t(node)]);
  return {p.translation[j], p.scale[j], p.rotation[j]};
}

void expect_quat(const glm::dquat& q, V4 e, double tol) {
  const double n = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3]);
  const double sign = (q.x * e[0] + q.y * e[1] + q.z * e[2] + q.w * e[3]) < 0 ? -1.0 : 1.0;
  EXPECT_NEAR(q.x, sign * e[0] / n, tol);
  EXPECT_NEAR(q.y, sign * e[1] / n, tol);
  EXPECT_NEAR(q.z, sign * e[2] / n, tol);
  EXPECT_NEAR(q.w, sign * e[3] / n, tol);
}

const double kTimes[] = {-0.5, 0.0, 0.2, 0.41, 0.6, 0.9, 1.1, 1.3, 1.5, 1.7, 3.0};
constexpr double kTol = 1e-6;

}  // namespace

TEST(Interpolation, ScaleStepLinearCubic) {
  const Asset a = load_model(model_path("InterpolationTest.glb"));
  ASSERT_EQ(a.clips.size(), 9u);
  const double vals[] = {1.0, 0.5, 1.0, 0.5, 1.0};
  for (double t : kTimes) {
    SCOPED_TRACE(t);
    size_t k;
    double u;
    segment(kT5, t, k, u);
    // STEP: the key at or before t (clamped).
    const double step = t < kT5[0] ? vals[0] : vals[k + (u >= 1.0 ? 1 : 0)];
    EXPECT_NEAR(sample(a, 0, 0, t).s.x, step, kTol);
    // LINEAR: lerp, clamped.
    const double uc = std::clamp(u, 0.0, 1.0);
    EXPECT_NEAR(sample(a, 1, 3, t).s.y, vals[k] + uc * (vals[k + 1] - vals[k]), kTol);
    // CUBICSPLINE: all tangents of this file are 0.
    EXPECT_NEAR(sample(a, 2, 4, t).s.z, hermite(vals[k], 0, 0, vals[k + 1], uc, kT5[k + 1] - kT5[k]), kTol);
  }
  // Spot values worked out by hand: halfway through key 1..2 linear is 0.75; cubic with zero
  // tangents at u = 0.5 is also 0.75 (2u^3 - 3u^2 + 1 = 0.5); at u = 0.25 cubic is 0.5 + 0.5 * 0.15625.
  const double mid = 0.5 * (kT5[1] + kT5[2]);
  EXPECT_NEAR(sample(a, 1, 3, mid).s.x, 0.75, 1e-9);
  EXPECT_NEAR(sample(a, 2, 4, mid).s.x, 0.75, 1e-9);
  EXPECT_NEAR(sample(a, 2, 4, kT5[1] + 0.25 * (kT5[2] - kT5[1])).s.x, 0.5 + 0.5 * 0.15625, 1e-7);
  EXPECT_NEAR(sample(a, 0, 0, 1.0).s.x, 1.0, 0.0);
  EXPECT_NEAR(sample(a, 0, 0, 1.3).s.x, 0.5, 0.0);
}

TEST(Interpolation, RotationStepLinearCubic) {
  const Asset a = load_model(model_path("InterpolationTest.glb"));
  // CUBICSPLINE rotation keys: in-tangent, value, out-tangent (z, w; x = y = 0).
  const V4 cubic[15] = {{0, 0, 0, 1}, {0, 0, 0, 1}, {0, 0, 0, 1},
                        {0, 0, double(-0.04789090156555176f), double(0.9988526701927185f)}, kQuat[1],
                        {0, 0, double(-0.04789090156555176f), double(0.9988526701927185f)},
                        {0, 0, double(-0.035464316606521606f), double(0.9993709921836853f)}, kQuat[2],
                        {0, 0, double(-0.035464316606521606f), double(0.9993709921836853f)},
                        {0, 0, double(-0.050318874418735504f), double(0.9987332224845886f)}, kQuat[3],
                        {0, 0, double(-0.050318874418735504f), double(0.9987332224845886f)},
                        {0, 0, 0, 1}, kQuat[4], {0, 0, 0, 1}};
  for (double t : kTimes) {
    SCOPED_TRACE(t);
    size_t k;
    double u;
    segment(kR5, t, k, u);
    const double uc = std::clamp(u, 0.0, 1.0);
    expect_quat(sample(a, 3, 5, t).r, kQuat[t < kR5[0] ? 0 : k + (u >= 1.0 ? 1 : 0)], kTol);
    expect_quat(sample(a, 5, 7, t).r, slerp(kQuat[k], kQuat[k + 1], uc), kTol);
    const double td = kR5[k + 1] - kR5[k];
    V4 c;
    for (int i = 0; i < 4; ++i) {
      c[size_t(i)] = hermite(cubic[3 * k + 1][size_t(i)], cubic[3 * k + 2][size_t(i)], cubic[3 * k + 3][size_t(i)],
                             cubic[3 * k + 4][size_t(i)], uc, td);
    }
    expect_quat(sample(a, 4, 6, t).r, c, kTol);
  }
  // By hand: halfway between -45 and -90 degrees about z, slerp gives -67.5 degrees.
  const glm::dquat q = sample(a, 5, 7, 0.5 * (kR5[1] + kR5[2])).r;
  expect_quat(q, {0, 0, -std::sin(67.5 * M_PI / 360.0), std::cos(67.5 * M_PI / 360.0)}, 1e-6);
}

TEST(Interpolation, TranslationStepLinearCubic) {
  const Asset a = load_model(model_path("InterpolationTest.glb"));
  const double step_y[] = {double(6.665226459503174f), 10, 6, 10, 6};
  const double lin_y[] = {double(6.621014595031738f), 10, 6, 10, 6};
  const double cub_y[] = {double(6.640117168426514f), 10, 6, 10, 6};  // tangents all 0
  const double cub_x = double(3.3051798343658447f), lin_x = double(-3.2975807189941406f);
  for (double t : kTimes) {
    SCOPED_TRACE(t);
    size_t k;
    double u;
    segment(kStepTr5, t, k, u);
    EXPECT_NEAR(sample(a, 6, 8, t).t.y, step_y[t < kStepTr5[0] ? 0 : k + (u >= 1.0 ? 1 : 0)], kTol);
    segment(kTr5, t, k, u);
    const double uc = std::clamp(u, 0.0, 1.0);
    const Sampled lin = sample(a, 8, 10, t);
    EXPECT_NEAR(lin.t.y, lin_y[k] + uc * (lin_y[k + 1] - lin_y[k]), kTol);
    EXPECT_NEAR(lin.t.x, lin_x, kTol);
    const Sampled cub = sample(a, 7, 9, t);
    EXPECT_NEAR(cub.t.y, hermite(cub_y[k], 0, 0, cub_y[k + 1], uc, kTr5[k + 1] - kTr5[k]), kTol);
    EXPECT_NEAR(cub.t.x, cub_x, kTol);
  }
  EXPECT_NEAR(sample(a, 6, 8, 0.5).t.y, 10.0, 0.0);
  EXPECT_NEAR(sample(a, 8, 10, 0.5 * (kTr5[1] + kTr5[2])).t.y, 8.0, 1e-9);
}
