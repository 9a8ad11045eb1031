// SPDX-License-Identifier: MIT
// Conservative animated bounds and frustum culling (cpu/bounds.hpp) against the CPU reference's
// skinned vertices: random poses with shear and mirrors, closed-form frustum cases, and a camera
// sweep over a grid of posed characters with zero false culls.
#include "vkskin/cpu/bounds.hpp"
#include "vkskin/cpu/reference.hpp"
#include "vkskin/io/asset.hpp"
#include "vkskin/math/rotation.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/w1.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>

namespace vkskin::cpu {
namespace {

struct Model {
  std::string name;
  Skeleton skeleton;
  std::vector<Clip> clips;
  SkinnedMesh mesh;
};

std::vector<Model> test_models() {
  std::vector<Model> out;
  Character w1 = make_w1_character();
  out.push_back({"W1", w1.skeleton, {w1.clip}, w1.mesh});
  for (const char* file : {"Fox.glb", "CesiumMan.glb"}) {
    io::Asset a = io::load_model(std::filesystem::path(VKSKIN_MODELS_DIR) / file);
    out.push_back({file, a.skeleton, a.clips, a.meshes.at(0)});
  }
  return out;
}

double uniform(std::mt19937& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

glm::dquat random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> g;
  return glm::normalize(glm::dquat(g(rng), g(rng), g(rng), g(rng)));
}

// An affine matrix with rotation, a shear, non-uniform scale (each axis negative with
// probability 1/4) and a translation: the joint worlds a rig can reach, and more.
glm::dmat4 random_affine(std::mt19937& rng, double max_shear, double spread) {
  glm::dmat3 shear(1.0);
  shear[1][0] = uniform(rng, -max_shear, max_shear);
  shear[2][0] = uniform(rng, -max_shear, max_shear);
  shear[2][1] = uniform(rng, -max_shear, max_shear);
  glm::dmat3 scale(1.0);
  for (int a = 0; a < 3; ++a) scale[a][a] = uniform(rng, 0.3, 2.5) * (uniform(rng, 0, 1) < 0.25 ? -1.0 : 1.0);
  glm::dmat4 m(glm::mat3_cast(random_rotation(rng)) * shear * scale);
  m[3] = glm::dvec4(uniform(rng, -spread, spread), uniform(rng, -spread, spread), uniform(rng, -spread, spread), 1.0);
  return m;
}

// Largest distance of a point outside the box / sphere (0 inside), relative to the bound's size.
double outside(const InstanceBounds& b, const glm::dvec3& p) {
  const glm::dvec3 d = glm::max(glm::max(b.box.min - p, p - b.box.max), glm::dvec3(0.0));
  const double box = std::max({d.x, d.y, d.z});
  return std::max(box, glm::length(p - b.sphere.centre) - b.sphere.radius);
}

struct Coverage {
  double worst = -1.0;  // largest excess of a vertex beyond its bound (must stay <= 0)
  double tightness = 0.0;  // largest (distance to centre) / radius seen: how much of the bound is used
};

void check_inside(const InstanceBounds& b, const std::vector<glm::dvec3>& positions, Coverage& c) {
  ASSERT_FALSE(b.unbounded);
  for (const glm::dvec3& p : positions) {
    const double o = outside(b, p);
    ASSERT_FALSE(std::isnan(o));
    c.worst = std::max(c.worst, o);
    c.tightness = std::max(c.tightness, glm::length(p - b.sphere.centre) / b.sphere.radius);
  }
}

TEST(Bounds, SpectralNormBoundIsExactForScaledRotationsAndHoldsUnderShear) {
  std::mt19937 rng(11);
  for (int i = 0; i < 200; ++i) {
    const glm::dmat3 r = glm::mat3_cast(random_rotation(rng));
    const glm::dvec3 s(uniform(rng, -3, 3), uniform(rng, -3, 3), uniform(rng, -3, 3));
    const glm::dmat3 a = r * glm::dmat3(s.x, 0, 0, 0, s.y, 0, 0, 0, s.z);
    const double largest = std::max({std::abs(s.x), std::abs(s.y), std::abs(s.z)});
    EXPECT_NEAR(spectral_norm_bound(a), largest, 1e-12 * (1 + largest));
    // With shear: the bound is at least |a x| / |x| for every x (sampled), i.e. >= sigma_max.
    const glm::dmat3 sheared = glm::dmat3(random_affine(rng, 2.0, 0.0));
    const double bound = spectral_norm_bound(sheared);
    for (int k = 0; k < 50; ++k) {
      const glm::dvec3 x = glm::normalize(glm::dvec3(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1)));
      EXPECT_LE(glm::length(sheared * x), bound * (1 + 1e-12));
    }
  }
  // The largest column length is no such bound: [[1, 1], [0, 1]] stretches (1, phi) / |.| by the
  // golden ratio phi = 1.618 while its columns are 1 and 1.414 long.
  const glm::dmat3 shear(1, 0, 0, 1, 1, 0, 0, 0, 1);
  const double stretched = glm::length(shear * glm::normalize(glm::dvec3(1.0, 1.6180339887498949, 0.0)));
  EXPECT_NEAR(stretched, 1.6180339887498949, 1e-12);
  EXPECT_GT(stretched, glm::length(shear[1]) + 0.2);
  EXPECT_GE(spectral_norm_bound(shear), stretched);
}

// A vertex half on each of two joints: skinned, it leaves the union of the joint spheres (so a
// bound must be convex, not a union of spheres) and stays in their box.
TEST(Bounds, BlendedVertexLeavesTheUnionOfJointSpheresButNotTheirBox) {
  SkinnedMesh m;
  m.positions = {glm::vec3(0.0f)};
  m.influences_per_vertex = 2;
  m.joint_indices = {0, 1};
  m.weights = {0.5f, 0.5f};
  m.skin_joints = {0, 1, 2};
  m.inverse_bind = {glm::mat4(1.0f), glm::mat4(1.0f), glm::mat4(1.0f)};
  const MeshBounds mb = compute_mesh_bounds(m);
  EXPECT_EQ(mb.joints[0].radius, 0.0f);
  EXPECT_EQ(mb.joints[2].radius, -1.0f);  // influences nothing
  ASSERT_EQ(mb.pivot_pairs.size(), 1u);
  EXPECT_EQ(mb.pivot_pairs[0], std::make_pair(0u, 1u));
  const std::vector<glm::dmat4> world = {glm::translate(glm::dmat4(1.0), glm::dvec3(-1, 0, 0)),
                                         glm::translate(glm::dmat4(1.0), glm::dvec3(1, 2, 0)),
                                         glm::translate(glm::dmat4(1.0), glm::dvec3(50, 0, 0))};
  const glm::dvec3 v = skin_linear_blend(m, skinning_matrices(m, world)).positions[0];
  EXPECT_NEAR(glm::length(v - glm::dvec3(0, 1, 0)), 0.0, 1e-15);
  EXPECT_GT(glm::length(v - glm::dvec3(-1, 0, 0)), 1.0);  // outside both zero-radius spheres
  const InstanceBounds b = linear_blend_bounds(mb, world);
  EXPECT_LE(outside(b, v), 0.0);
  EXPECT_LT(b.box.max.x, 2.0);  // the unused joint 2 at x = 50 is left out
}

// Two joints twisted 170 degrees apart about x: LBS collapses the half-and-half vertex towards the
// axis (the candy wrapper), DQS keeps it at radius 1 and so leaves the LBS bound.
TEST(Bounds, DualQuaternionVertexLeavesTheLinearBlendBound) {
  SkinnedMesh m;
  m.positions = {glm::vec3(0.0f, 1.0f, 0.0f)};
  m.influences_per_vertex = 2;
  m.joint_indices = {0, 1};
  m.weights = {0.5f, 0.5f};
  m.skin_joints = {0, 1};
  m.inverse_bind = {glm::mat4(1.0f), glm::mat4(1.0f)};
  const MeshBounds mb = compute_mesh_bounds(m);
  const double angle = 170.0 * glm::pi<double>() / 180.0;
  const std::vector<glm::dmat4> world = {glm::dmat4(1.0), glm::rotate(glm::dmat4(1.0), angle, glm::dvec3(1, 0, 0))};
  const std::vector<glm::dmat4> j = skinning_matrices(m, world);
  const glm::dvec3 lbs = skin_linear_blend(m, j).positions[0];
  const glm::dvec3 dqs = skin_dual_quaternion(m, j).positions[0];
  EXPECT_NEAR(glm::length(dqs), 1.0, 1e-12);
  EXPECT_NEAR(glm::length(lbs), std::cos(angle / 2), 1e-12);
  EXPECT_GT(outside(linear_blend_bounds(mb, world), dqs), 0.5);
  EXPECT_LE(outside(dual_quaternion_bounds(mb, j), dqs), 0.0);
  EXPECT_LE(outside(dual_quaternion_bounds(mb, j), lbs), 0.0);
}

// A pivot of weight 0.02 at rest and two joints twisted +-170 degrees about x (translated apart):
// their quaternions are 85 degrees from the pivot's and 170 from each other, so the rotation
// blend's norm drops to about 0.1 and DQS flings the vertex ~4x farther than any joint's own
// transform takes it. The bound's 1 / N factor (from the pivot weight and alignment) covers it.
TEST(Bounds, DualQuaternionNormalizationAmplifiesAndIsBounded) {
  SkinnedMesh m;
  m.positions = {glm::vec3(0.0f, 0.0f, 0.0f)};
  m.influences_per_vertex = 3;
  m.joint_indices = {0, 1, 2};
  m.weights = {0.02f, 0.49f, 0.49f};
  m.skin_joints = {0, 1, 2};
  m.inverse_bind = {glm::mat4(1.0f), glm::mat4(1.0f), glm::mat4(1.0f)};
  const MeshBounds mb = compute_mesh_bounds(m);
  ASSERT_EQ(mb.pivot_weight[0], 0.02f);
  EXPECT_EQ(mb.pivot_weight[1], -1.0f);
  const double angle = 170.0 * glm::pi<double>() / 180.0;
  std::vector<glm::dmat4> j = {glm::dmat4(1.0), glm::rotate(glm::dmat4(1.0), angle, glm::dvec3(1, 0, 0)),
                               glm::rotate(glm::dmat4(1.0), -angle, glm::dvec3(1, 0, 0))};
  j[1][3] = glm::dvec4(0, 1, 0, 1);
  j[2][3] = glm::dvec4(0, -1, 0, 1);
  const glm::dvec3 v = skin_dual_quaternion(m, j).positions[0];
  // Every J_k p lies within 1 of the origin; the DQS vertex lies near 4.
  EXPECT_GT(glm::length(v), 3.5);
  const InstanceBounds b = dual_quaternion_bounds(mb, j);
  ASSERT_FALSE(b.unbounded);
  EXPECT_LE(outside(b, v), 0.0);
  EXPECT_LT(b.sphere.radius, 15.0);  // 1 / N ~ 10, not unbounded
  // With the pivot's weight at 0.005 and the twist at 179.9 degrees the lower bound on N is
  // 0.005 + 0.0009, under kMinBlendNorm: the bound gives up (always visible) instead.
  m.weights = {0.005f, 0.4975f, 0.4975f};
  const MeshBounds light = compute_mesh_bounds(m);
  j[1] = glm::rotate(glm::dmat4(1.0), 179.9 * glm::pi<double>() / 180.0, glm::dvec3(1, 0, 0));
  j[2] = glm::rotate(glm::dmat4(1.0), -179.9 * glm::pi<double>() / 180.0, glm::dvec3(1, 0, 0));
  EXPECT_FALSE(dual_quaternion_bounds(mb, j).unbounded);
  EXPECT_TRUE(dual_quaternion_bounds(light, j).unbounded);
}

// Joint spheres: centre at the middle of the joint-space points' box, radius to the farthest.
TEST(Bounds, JointSpheresAreInJointSpace) {
  SkinnedMesh m;
  m.positions = {glm::vec3(1, 0, 0), glm::vec3(3, 0, 0), glm::vec3(2, 1, 0), glm::vec3(9, 9, 9)};
  m.influences_per_vertex = 1;
  m.joint_indices = {0, 0, 0, 1};
  m.weights = {1.0f, 1.0f, 1.0f, 1.0f};
  m.skin_joints = {4, 2};
  m.inverse_bind = {glm::translate(glm::mat4(1.0f), glm::vec3(-2, 0, 0)), glm::scale(glm::mat4(1.0f), glm::vec3(2.0f))};
  const MeshBounds mb = compute_mesh_bounds(m);
  EXPECT_EQ(mb.joints[0].joint, 4);
  EXPECT_EQ(mb.joints[0].centre, glm::vec3(0.0f, 0.5f, 0.0f));
  EXPECT_FLOAT_EQ(mb.joints[0].radius, float(std::sqrt(1.25)));
  EXPECT_GE(double(mb.joints[0].radius), std::sqrt(1.25));
  EXPECT_EQ(mb.joints[1].centre, glm::vec3(18.0f));
  EXPECT_EQ(mb.joints[1].radius, 0.0f);
  EXPECT_FLOAT_EQ(mb.bind_radius, float(std::sqrt(243.0)));
  EXPECT_EQ(mb.weight_slack, 0.0f);
}

// Every skinned vertex of random poses lies inside the bounds: W1, Fox, CesiumMan; joint worlds
// fully random (shear, mirrors) for LBS, and random rotations within 70 degrees of a common one
// (plus the same shears, scales and spreads) for DQS, whose bound needs co-influencing joints
// short of opposite; sampled clip poses under random instance transforms for both.
TEST(Bounds, RandomPosesStayInsideTheirBounds) {
  std::mt19937 rng(2026);
  for (const Model& model : test_models()) {
    SCOPED_TRACE(model.name);
    const MeshBounds mb = compute_mesh_bounds(model.mesh);
    const size_t joints = model.skeleton.joint_count();
    const double size = std::max(1.0, double(mb.bind_radius));
    Coverage lbs, dqs;
    int dqs_checked = 0, dqs_unbounded = 0;
    for (int pose = 0; pose < 60; ++pose) {
      std::vector<glm::dmat4> world(joints);
      const int kind = pose % 3;  // 0: random worlds, 1: near-common rotation, 2: clip pose
      if (kind == 2) {
        const Clip& clip = model.clips.at(size_t(pose) % model.clips.size());
        const LocalPose local = sample_clip(model.skeleton, &clip, uniform(rng, 0.0, 2.0 * clip.duration), WrapMode::Loop);
        world = compose(model.skeleton, local, random_affine(rng, 0.3, 100.0));
      } else {
        const glm::dquat common = random_rotation(rng);
        for (glm::dmat4& w : world) {
          w = random_affine(rng, 0.5, 0.5 * size);
          if (kind == 1) {
            const glm::dmat3 stretch = glm::dmat3(glm::mat3_cast(glm::conjugate(matrix_to_quat(glm::dmat3(w)))) * glm::dmat3(w));
            const glm::dquat near = common * glm::angleAxis(uniform(rng, 0, 1.2), glm::normalize(glm::dvec3(random_rotation(rng).x, 1, 0)));
            const glm::dvec4 t = w[3];
            w = glm::dmat4(glm::mat3_cast(near) * stretch);
            w[3] = t;
          }
        }
      }
      const std::vector<glm::dmat4> j = skinning_matrices(model.mesh, world);
      check_inside(linear_blend_bounds(mb, world), skin_linear_blend(model.mesh, j).positions, lbs);
      const InstanceBounds d = dual_quaternion_bounds(mb, j);
      if (d.unbounded) {
        ++dqs_unbounded;
        continue;
      }
      check_inside(d, skin_dual_quaternion(model.mesh, j).positions, dqs);
      ++dqs_checked;
    }
    EXPECT_LE(lbs.worst, 0.0);
    EXPECT_LE(dqs.worst, 0.0);
    EXPECT_GE(dqs_checked, 30);  // most near-common and clip poses
    std::printf("%s: LBS %.3f, DQS %.3f of the radius reached; DQS bounded %d, unbounded %d\n", model.name.c_str(),
                lbs.tightness, dqs.tightness, dqs_checked, dqs_unbounded);
  }
}

// Weights summing to 1 + 1e-3 (kept as stored, SPEC 3) push vertices out by 1e-3 of their
// distance from the origin: the slack grows the bound by as much, far from the origin too.
TEST(Bounds, WeightSlackFarFromTheOrigin) {
  Character c = make_w1_character();
  for (float& w : c.mesh.weights) w *= 1.00099f;
  const MeshBounds mb = compute_mesh_bounds(c.mesh);
  EXPECT_NEAR(mb.weight_slack, 9.9e-4, 1e-5);
  const glm::dmat4 root = glm::translate(glm::dmat4(1.0), glm::dvec3(5000.0, 0.0, -3000.0));
  const std::vector<glm::dmat4> world = compose(c.skeleton, sample_clip(c.skeleton, &c.clip, 0.3, WrapMode::Loop), root);
  const std::vector<glm::dmat4> j = skinning_matrices(c.mesh, world);
  Coverage cover;
  check_inside(linear_blend_bounds(mb, world), skin_linear_blend(c.mesh, j).positions, cover);
  check_inside(dual_quaternion_bounds(mb, j), skin_dual_quaternion(c.mesh, j).positions, cover);
  EXPECT_LE(cover.worst, 0.0);
}

TEST(Bounds, NonFiniteWorldIsUnbounded) {
  Character c = make_w1_character();
  const MeshBounds mb = compute_mesh_bounds(c.mesh);
  std::vector<glm::dmat4> world(c.skeleton.joint_count(), glm::dmat4(1.0));
  world[size_t(mb.joints[3].joint)][3].x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(linear_blend_bounds(mb, world).unbounded);
  Frustum f = make_frustum(Camera{});
  EXPECT_TRUE(bounds_in_frustum(f, linear_blend_bounds(mb, world)));
}

// Pose-skip mode's bound holds for every time of each model's clips (also before and after
// them) under random instance transforms with shear and mirrors.
TEST(Bounds, PoseFreeBoundsHoldForEveryTimeOfTheClip) {
  std::mt19937 rng(99);
  for (const Model& model : test_models()) {
    SCOPED_TRACE(model.name);
    const MeshBounds mb = compute_mesh_bounds(model.mesh);
    double worst = -1.0, ratio = 0.0;
    int poses = 0;
    for (const Clip& clip : model.clips) {
      const PoseLimits limits = clip_pose_limits(model.skeleton, &clip);
      for (int i = 0; i < 8; ++i) {
        const glm::dmat4 root = random_affine(rng, 0.3, 50.0);
        const double t = uniform(rng, -0.5, clip.duration + 0.5);
        const std::vector<glm::dmat4> world = compose(model.skeleton, sample_clip(model.skeleton, &clip, t, WrapMode::Clamp), root);
        const InstanceBounds b = pose_free_bounds(model.skeleton, mb, limits, root);
        ASSERT_FALSE(b.unbounded);
        for (const glm::dvec3& p : skin_linear_blend(model.mesh, skinning_matrices(model.mesh, world)).positions)
          worst = std::max(worst, outside(b, p));
        ratio += b.sphere.radius / linear_blend_bounds(mb, world).sphere.radius;
        ++poses;
      }
    }
    EXPECT_LE(worst, 0.0);
    std::printf("%s: pose-free sphere %.2fx the posed LBS sphere (mean of %d poses)\n", model.name.c_str(), ratio / poses, poses);
  }
}

// A two-joint chain under a root scale of 3: the child's origin reaches 3 and its stretch is 3,
// so a vertex 1.414 from the child (joint space) reaches 3 + 3 * 1.414; any rotations of the two
// joints keep it inside, and the straight rest pose reaches 6.7 of that 7.24.
TEST(Bounds, PoseFreeBoundsFollowTheChainsScales) {
  Skeleton s;
  s.parents = {-1, 0};
  s.rest.resize(2);
  s.rest[0].scale = glm::vec3(3.0f);
  s.rest[1].translation = glm::vec3(1, 0, 0);
  SkinnedMesh m;
  m.positions = {glm::vec3(1, 1, 0)};
  m.influences_per_vertex = 1;
  m.joint_indices = {0};
  m.weights = {1.0f};
  m.skin_joints = {1};
  m.inverse_bind = {glm::mat4(1.0f)};
  const MeshBounds mb = compute_mesh_bounds(m);
  const PoseLimits limits = clip_pose_limits(s, nullptr);
  const InstanceBounds b = pose_free_bounds(s, mb, limits, glm::dmat4(1.0));
  EXPECT_NEAR(b.sphere.radius, (3.0 + 3.0 * std::sqrt(2.0)) * (1 + 1e-4), 1e-9);
  LocalPose pose = rest_pose(s);
  std::mt19937 rng(4);
  for (int i = 0; i < 200; ++i) {
    const glm::dvec3 p = skin_linear_blend(m, skinning_matrices(m, compose(s, pose))).positions[0];
    EXPECT_LE(outside(b, p), 0.0);
    if (i == 0) EXPECT_NEAR(glm::length(p), std::sqrt(45.0), 1e-12);
    pose.rotation = {random_rotation(rng), random_rotation(rng)};
  }
}

// A CUBICSPLINE translation with equal end values and opposite tangents overshoots between the
// keys (a dt / 4 at u = 1/2 for tangents +-a); the limit allows 8/27 a dt and holds.
TEST(Bounds, CubicSplineOvershootIsInThePoseLimits) {
  Skeleton s;
  s.parents = {-1};
  s.rest.resize(1);
  Clip c;
  c.joints.resize(1);
  Track<glm::vec3>& t = c.joints[0].translation;
  t.interpolation = Interpolation::CubicSpline;
  t.times = KeyArray<float>(std::vector<float>{0.0f, 2.0f});
  t.values = KeyArray<glm::vec3>(std::vector<glm::vec3>{{0, 0, 0}, {1, 0, 0}, {3, 0, 0}, {-3, 0, 0}, {1, 0, 0}, {0, 0, 0}});
  const PoseLimits limits = clip_pose_limits(s, &c);
  EXPECT_NEAR(limits.translation[0], 1.0 + 4.0 / 27.0 * 6.0 * 2.0, 1e-12);
  double most = 0.0;
  for (int i = 0; i <= 200; ++i) most = std::max(most, glm::length(sample_track(t, 0.01 * i)));
  EXPECT_NEAR(most, 1.0 + 3.0 * 2.0 / 4.0, 1e-9);
  EXPECT_LE(most, limits.translation[0]);
}

// Camera at the origin looking down -Z, fov_y 90, aspect 2: the side planes are x = +-2|z|,
// y = +-|z|; near 1, far 10.
TEST(Frustum, ClosedForm) {
  const Frustum f = make_frustum(Camera{{0, 0, 0}, {0, 0, -5}, 90.0, 2.0, 1.0, 10.0});
  for (const Plane& p : f.planes) EXPECT_NEAR(glm::length(p.normal), 1.0, 1e-15);
  const double s5 = std::sqrt(5.0), s2 = std::sqrt(2.0);
  // left: x + 2 (-z) >= 0 -> normal (1, 0, -2) / sqrt 5.
  EXPECT_NEAR(f.planes[0].normal.x, 1 / s5, 1e-15);
  EXPECT_NEAR(f.planes[0].normal.z, -2 / s5, 1e-15);
  EXPECT_NEAR(f.planes[3].normal.y, -1 / s2, 1e-15);
  EXPECT_NEAR(f.planes[4].distance({0, 0, -3}), 2.0, 1e-15);
  EXPECT_NEAR(f.planes[5].distance({0, 0, -3}), 7.0, 1e-15);
  // Points on the planes are there to rounding; a step inward is inside, a step outward is not.
  const glm::dvec3 on_planes[] = {{-8, 0, -4}, {8, 0, -4}, {0, -4, -4}, {0, 4, -4}, {0, 0, -1}, {0, 0, -10}};
  for (int p = 0; p < 6; ++p) {
    EXPECT_NEAR(f.planes[p].distance(on_planes[p]), 0.0, 1e-14) << p;
    EXPECT_TRUE(point_in_frustum(f, on_planes[p] + 1e-9 * f.planes[p].normal)) << p;
    EXPECT_FALSE(point_in_frustum(f, on_planes[p] - 1e-9 * f.planes[p].normal)) << p;
  }
  EXPECT_TRUE(point_in_frustum(f, {19.99, 9.99, -9.999}));  // just inside the far corner
  EXPECT_FALSE(point_in_frustum(f, {-8.01, 0, -4}));
  EXPECT_FALSE(point_in_frustum(f, {0, 4.01, -4}));
  EXPECT_FALSE(point_in_frustum(f, {0, 0, -0.99}));
  EXPECT_FALSE(point_in_frustum(f, {0, 0, -10.01}));
  EXPECT_FALSE(point_in_frustum(f, {0, 0, 5}));
  // A sphere straddling the left plane (centre 0.5 outside, radius 1) is kept; one wholly outside
  // by 0.01 is culled; the left plane's distance at (-10, 0, -4) is (-10 + 8) / sqrt 5.
  const glm::dvec3 c(-10, 0, -4);
  EXPECT_NEAR(f.planes[0].distance(c), -2 / s5, 1e-15);
  EXPECT_TRUE(sphere_in_frustum(f, {c, 2 / s5 + 1e-9}));
  EXPECT_FALSE(sphere_in_frustum(f, {c, 2 / s5 - 0.01}));
  EXPECT_TRUE(sphere_in_frustum(f, {{0, 0, 0}, 1.0}));   // touches the near plane
  EXPECT_FALSE(sphere_in_frustum(f, {{0, 0, 0}, 0.99}));
  EXPECT_TRUE(sphere_in_frustum(f, {{0, 0, -12}, 2.5}));  // straddles far
  // Boxes: one straddling the top plane at y = 4 (z = -4) is kept, one just above is culled.
  EXPECT_TRUE(aabb_in_frustum(f, {{-1, 3.9, -4.1}, {1, 5, -3.9}}));
  EXPECT_FALSE(aabb_in_frustum(f, {{-1, 4.2, -4.1}, {1, 5, -4.0}}));
  EXPECT_TRUE(aabb_in_frustum(f, {{-100, -100, -100}, {100, 100, 100}}));  // holds the frustum
}

TEST(Frustum, FollowsTheCameraAndRejectsBadOnes) {
  // Looking along +X from (0, 5, 0) with +Y up: right is -Z... cross(forward, up) = +Z x? no:
  // forward (1, 0, 0) x up (0, 1, 0) = (0, 0, 1), so +Z is right.
  const Frustum f = make_frustum(Camera{{0, 5, 0}, {10, 5, 0}, 60.0, 1.0, 0.5, 100.0});
  EXPECT_TRUE(point_in_frustum(f, {50, 5, 0}));
  EXPECT_FALSE(point_in_frustum(f, {-1, 5, 0}));
  const double t = std::tan(glm::pi<double>() / 6);
  EXPECT_TRUE(point_in_frustum(f, {10, 5, 10 * t - 1e-9}));
  EXPECT_FALSE(point_in_frustum(f, {10, 5, 10 * t + 1e-6}));
  EXPECT_TRUE(point_in_frustum(f, {10, 5 - 10 * t + 1e-9, 0}));
  EXPECT_FALSE(point_in_frustum(f, {10, 5 - 10 * t - 1e-6, 0}));
  EXPECT_GT(f.planes[0].normal.z, 0.0);  // left plane faces right
  const auto bad = [](Camera c) { EXPECT_THROW(make_frustum(c), Error); };
  bad(Camera{{0, 0, 0}, {0, 10, 0}});
  bad(Camera{{1, 1, 1}, {1, 1, 1}});
  bad(Camera{{0, 0, 0}, {0, 0, 1}, 180.0});
  bad(Camera{{0, 0, 0}, {0, 0, 1}, 40.0, 0.0});
  bad(Camera{{0, 0, 0}, {0, 0, 1}, 40.0, 1.0, 2.0, 1.0});
  bad(Camera{{0, std::nan(""), 0}, {0, 0, 1}});
}

// 50 cameras over an 8 x 8 grid of posed W1 characters: every instance a camera culls has every
// skinned vertex (LBS and DQS) outside the frustum; cameras cull some and keep some.
TEST(Frustum, CameraSweepHasNoFalseCulls) {
  Character c = make_w1_character();
  const MeshBounds mb = compute_mesh_bounds(c.mesh);
  constexpr size_t kInstances = 64;
  std::vector<InstanceBounds> lbs_bounds, dqs_bounds;
  std::vector<std::vector<glm::dvec3>> lbs_vertices, dqs_vertices;
  for (size_t i = 0; i < kInstances; ++i) {
    const glm::dmat4 root(w1_instance_world(i, kInstances));
    const LocalPose local = sample_clip(c.skeleton, &c.clip, w1_instance_time(i, 0, c.clip.duration), WrapMode::Loop);
    const std::vector<glm::dmat4> world = compose(c.skeleton, local, root);
    const std::vector<glm::dmat4> j = skinning_matrices(c.mesh, world);
    lbs_bounds.push_back(linear_blend_bounds(mb, world));
    dqs_bounds.push_back(dual_quaternion_bounds(mb, j));
    ASSERT_FALSE(dqs_bounds.back().unbounded);
    lbs_vertices.push_back(skin_linear_blend(c.mesh, j).positions);
    dqs_vertices.push_back(skin_dual_quaternion(c.mesh, j).positions);
  }
  std::mt19937 rng(5);
  size_t culled = 0, kept = 0, dqs_culled = 0;
  for (int cam = 0; cam < 50; ++cam) {
    Camera camera;
    camera.eye = {uniform(rng, -12, 26), uniform(rng, 0.5, 12), uniform(rng, -12, 26)};
    camera.target = {uniform(rng, 0, 14), uniform(rng, 0, 2), uniform(rng, 0, 14)};
    camera.fov_y_deg = uniform(rng, 20, 70);
    camera.aspect = uniform(rng, 0.8, 2.0);
    camera.near = uniform(rng, 0.1, 3);
    camera.far = uniform(rng, 8, 30);
    const Frustum f = make_frustum(camera);
    for (int method = 0; method < 2; ++method) {
      const auto& bounds = method == 0 ? lbs_bounds : dqs_bounds;
      const auto& vertices = method == 0 ? lbs_vertices : dqs_vertices;
      const std::vector<uint32_t> visible = visible_instances(f, bounds);
      std::vector<bool> keep(kInstances, false);
      for (const uint32_t i : visible) keep[i] = true;
      for (size_t i = 0; i < kInstances; ++i) {
        if (keep[i]) {
          if (method == 0) ++kept;
          continue;
        }
        (method == 0 ? culled : dqs_culled) += 1;
        for (const glm::dvec3& p : vertices[i]) ASSERT_FALSE(point_in_frustum(f, p)) << "camera " << cam << " instance " << i;
      }
    }
  }
  EXPECT_GT(culled, 50 * kInstances / 5);
  EXPECT_GT(kept, 50u);
  EXPECT_GT(dqs_culled, 50 * kInstances / 10);
  std::printf("camera sweep: LBS culled %zu kept %zu, DQS culled %zu of %zu\n", culled, kept, dqs_culled, 50 * kInstances);
}

}  // namespace
}  // namespace vkskin::cpu
