// SPDX-License-Identifier: MIT
// The reference checks what it is given (sizes, indices, finiteness) and refuses outputs that
// float32 cannot hold (SPEC section 3): a vkskin::Error naming the item, never a wild read or a NaN.
#include "vkskin/cpu/joint_worlds.hpp"
#include "vkskin/cpu/reference.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/w1.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

namespace vkskin::cpu {
namespace {

// Runs f and returns the Error's message ("" if none was thrown).
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_ERROR(expr, fragment)                                \
  do {                                                              \
    const std::string message = error_of([&] { (void)(expr); });     \
    EXPECT_NE(message.find(fragment), std::string::npos) << message; \
  } while (0)

Skeleton two_joints() {
  Skeleton s;
  s.parents = {-1, 0};
  s.rest.resize(2);
  s.rest[1].translation = glm::vec3(1, 0, 0);
  return s;
}

SkinnedMesh one_vertex_mesh() {
  SkinnedMesh m;
  m.name = "m";
  m.positions = {glm::vec3(1, 2, 3)};
  m.normals = {glm::vec3(0, 1, 0)};
  m.influences_per_vertex = 2;
  m.joint_indices = {0, 1};
  m.weights = {0.5f, 0.5f};
  m.skin_joints = {0, 1};
  m.inverse_bind = {glm::mat4(1.0f), glm::mat4(1.0f)};
  return m;
}

TEST(Robustness, ComposeChecksPoseSizesAndParents) {
  Skeleton s = two_joints();
  LocalPose pose = rest_pose(s);
  pose.rotation.pop_back();
  EXPECT_ERROR(compose(s, pose), "1 rotations");
  pose = rest_pose(s);
  pose.translation.pop_back();
  EXPECT_ERROR(compose(s, pose), "translations");
  pose = rest_pose(s);
  pose.scale.clear();
  EXPECT_ERROR(compose(s, pose), "scales");
  pose = rest_pose(s);
  s.parents[1] = 2;
  EXPECT_ERROR(compose(s, pose), "joint 1: parent index 2");
  s.parents[1] = -2;
  EXPECT_ERROR(compose(s, pose), "joint 1: parent index -2");
  s.parents = {1, -1};  // a child before its parent: world[1] is not composed yet
  EXPECT_ERROR(compose(s, pose), "joint 0: parent index 1");
  s.parents = {-1, 0};
  pose.rotation[1] = glm::dquat(0, 0, 0, 0);
  EXPECT_ERROR(compose(s, pose), "joint 1: rotation is a zero quaternion");
  pose = rest_pose(s);
  pose.translation[0].y = NAN;
  EXPECT_ERROR(compose(s, pose), "joint 0: local pose is not finite");
  EXPECT_ERROR(compose(s, rest_pose(s), glm::dmat4(INFINITY)), "root matrix");
}

TEST(Robustness, RestPoseAndSampleClipCheckSizes) {
  Skeleton s = two_joints();
  s.rest.pop_back();
  EXPECT_ERROR(rest_pose(s), "1 rest transforms for 2 joints");
  s = two_joints();
  Clip c;
  c.name = "walk";
  c.joints.resize(1);  // fewer track sets than joints
  EXPECT_ERROR(sample_clip(s, &c, 0.0, WrapMode::Clamp), "clip 'walk': has tracks for 1 joints");
  c.joints.resize(2);
  c.joints[1].translation.times = {0.0f, 1.0f, 2.0f};
  c.joints[1].translation.values = {glm::vec3(0), glm::vec3(1)};  // fewer values than times
  c.duration = 2.0f;
  EXPECT_ERROR(sample_clip(s, &c, 1.5, WrapMode::Clamp), "clip 'walk': joint 1: track: 2 values for 3 keys");
}

TEST(Robustness, SampleTrackChecksKeysAndValues) {
  Track<glm::vec3> t;
  EXPECT_ERROR(sample_track(t, 0.0), "has no keys");
  t.times = {0.0f, 1.0f, 2.0f, 3.0f};
  t.values = {glm::vec3(0), glm::vec3(1), glm::vec3(2)};
  for (double at : {-1.0, 0.5, 2.5, 9.0}) EXPECT_ERROR(sample_track(t, at), "3 values for 4 keys");
  t.values.push_back(glm::vec3(3));
  t.interpolation = Interpolation::CubicSpline;
  EXPECT_ERROR(sample_track(t, 2.5), "4 values for 4 keys (CUBICSPLINE needs 3 per key)");
  Track<glm::quat> r;
  r.times = {0.0f, 1.0f};
  r.values = {glm::quat(1, 0, 0, 0)};
  EXPECT_ERROR(sample_track(r, 0.5), "1 values for 2 keys");
  r.values.push_back(glm::quat(1, 0, 0, 0));
  r.interpolation = Interpolation(7);
  EXPECT_ERROR(sample_track(r, 0.5), "unknown interpolation");
  // Keys out of order or NaN cannot make the search read outside the arrays (ASan checks this):
  // the result is finite or an Error.
  Track<glm::vec3> unordered;
  unordered.values = {glm::vec3(0), glm::vec3(1), glm::vec3(2), glm::vec3(3)};
  for (const std::vector<float>& times : {std::vector<float>{0.0f, 5.0f, 1.0f, 2.0f}, {3.0f, 2.0f, 1.0f, 4.0f},
                                          {0.0f, 1.0f, 1.0f, 2.0f}, {0.0f, 3.0f, 1.0f, 4.0f}}) {
    unordered.times = times;
    for (double at : {0.5, 1.0, 1.5, 2.5, 3.5}) {
      try {
        EXPECT_TRUE(std::isfinite(sample_track(unordered, at).x));
      } catch (const Error&) {
      }
    }
  }
  unordered.times = {0.0f, NAN, 2.0f, 3.0f};
  EXPECT_ERROR(sample_track(unordered, 1.5), "track");
}

TEST(Robustness, NonFiniteTimesAreErrors) {
  Track<glm::vec3> t;
  t.times = {0.0f, 1.0f};
  t.values = {glm::vec3(0), glm::vec3(1)};
  for (double bad : {double(NAN), double(INFINITY), -double(INFINITY)}) {
    EXPECT_ERROR(sample_track(t, bad), "not finite");
    EXPECT_ERROR(wrap_time(bad, 1.0, WrapMode::Loop), "not finite");
    EXPECT_ERROR(wrap_time(0.5, bad, WrapMode::Loop), "not finite");
    const Skeleton s = two_joints();
    EXPECT_ERROR(sample_clip(s, nullptr, bad, WrapMode::Clamp), "sample time");
  }
  // Loop wrap stays inside [0, duration).
  EXPECT_LT(wrap_time(-1e-17, 1.0, WrapMode::Loop), 1.0);
  EXPECT_GE(wrap_time(-1e-17, 1.0, WrapMode::Loop), 0.0);
}

TEST(Robustness, SkinningMatricesCheckIndicesAndSizes) {
  SkinnedMesh m = one_vertex_mesh();
  const std::vector<glm::dmat4> world(2, glm::dmat4(1.0));
  m.skin_joints = {0, 2};
  EXPECT_ERROR(skinning_matrices(m, world), "skin joint 1: skeleton joint 2 out of range [0, 2)");
  m.skin_joints = {-1, 0};
  EXPECT_ERROR(skinning_matrices(m, world), "skin joint 0: skeleton joint -1");
  m.skin_joints = {0, 1};
  EXPECT_ERROR(skinning_matrices(m, std::vector<glm::dmat4>(1, glm::dmat4(1.0))), "skin joint 1");
  m.inverse_bind.pop_back();
  EXPECT_ERROR(skinning_matrices(m, world), "1 inverse bind matrices for 2 skin joints");
  m.inverse_bind.clear();  // empty means identity
  EXPECT_EQ(skinning_matrices(m, world)[1], glm::dmat4(1.0));
}

TEST(Robustness, SkinningChecksMeshAgainstJointMatrices) {
  for (auto skin : {skin_linear_blend, skin_dual_quaternion}) {
    SkinnedMesh m = one_vertex_mesh();
    const std::vector<glm::dmat4> joints(2, glm::dmat4(1.0));
    EXPECT_ERROR(skin(m, std::vector<glm::dmat4>(1, glm::dmat4(1.0))), "vertex 0: joint index 1 out of range [0, 1)");
    m.joint_indices[0] = 9;
    EXPECT_ERROR(skin(m, joints), "joint index 9");
    m = one_vertex_mesh();
    m.weights.pop_back();
    EXPECT_ERROR(skin(m, joints), "influence arrays");
    m = one_vertex_mesh();
    m.joint_indices.push_back(0);
    EXPECT_ERROR(skin(m, joints), "influence arrays");
    m = one_vertex_mesh();
    m.normals.push_back(glm::vec3(1, 0, 0));
    EXPECT_ERROR(skin(m, joints), "2 normals for 1 vertices");
    m = one_vertex_mesh();
    m.tangents = {glm::vec4(1, 0, 0, 1), glm::vec4(1, 0, 0, 1)};
    EXPECT_ERROR(skin(m, joints), "2 tangents for 1 vertices");
    m = one_vertex_mesh();
    m.weights = {0.0f, 0.0f};
    EXPECT_ERROR(skin(m, joints), "all joint weights are zero");
    m.weights = {NAN, 1.0f};
    EXPECT_ERROR(skin(m, joints), "weight");
    m.weights = {-0.5f, 1.5f};
    EXPECT_ERROR(skin(m, joints), "weight");
    m = one_vertex_mesh();
    m.influences_per_vertex = 0;  // a vertex with no influences has no defined position
    m.joint_indices.clear();
    m.weights.clear();
    EXPECT_ERROR(skin(m, joints), "all joint weights are zero");
    m = one_vertex_mesh();
    std::vector<glm::dmat4> bad = joints;
    bad[1][3][0] = NAN;
    EXPECT_ERROR(skin(m, bad), "skin joint 1");
  }
}

// CheckedMesh: the same checks, the mesh's own ones once at construction and the frame's (joint
// matrices) per call.
TEST(Robustness, CheckedMeshChecksTheMeshOnceAndEachFrame) {
  const std::vector<glm::dmat4> joints(2, glm::dmat4(1.0));
  SkinnedMesh m = one_vertex_mesh();
  m.weights = {NAN, 1.0f};
  EXPECT_ERROR(CheckedMesh{m}, "vertex 0: weight");
  m = one_vertex_mesh();
  m.weights.pop_back();
  EXPECT_ERROR(CheckedMesh{m}, "influence arrays");
  m = one_vertex_mesh();
  m.positions[0].x = INFINITY;
  EXPECT_ERROR(CheckedMesh{m}, "attribute is not finite");
  m = one_vertex_mesh();
  m.weights = {0.0f, 0.0f};
  EXPECT_ERROR(CheckedMesh{m}, "all joint weights are zero");
  m = one_vertex_mesh();
  const CheckedMesh checked(m);
  for (int dqs = 0; dqs < 2; ++dqs) {
    const auto skin = [&](const std::vector<glm::dmat4>& j) { return dqs ? checked.dual_quaternion(j) : checked.linear_blend(j); };
    EXPECT_ERROR(skin(std::vector<glm::dmat4>(1, glm::dmat4(1.0))), "vertex 0: joint index 1 out of range [0, 1)");
    std::vector<glm::dmat4> bad = joints;
    bad[1][3][0] = NAN;
    EXPECT_ERROR(skin(bad), "skin joint 1");
    bad[1] = glm::dmat4(1e39);
    EXPECT_ERROR(skin(bad), "overflows float32");
    EXPECT_EQ(skin(joints).positions[0], glm::dvec3(1, 2, 3));
  }
}

// CheckedMesh's skinning is skin_linear_blend's / skin_dual_quaternion's bit for bit: the W1
// character over its clip, and vertices that take SPEC 3's fallbacks (a zero-scale joint, normals
// and tangents that cancel).
TEST(Robustness, CheckedMeshSkinningIsTheReferenceBitForBit) {
  const Character c = make_w1_character();
  const CheckedMesh checked(c.mesh);
  auto expect_same = [](const SkinnedVertices& a, const SkinnedVertices& b) {
    ASSERT_EQ(a.positions.size(), b.positions.size());
    ASSERT_EQ(a.normals.size(), b.normals.size());
    ASSERT_EQ(a.tangents.size(), b.tangents.size());
    for (size_t v = 0; v < a.positions.size(); ++v) ASSERT_EQ(a.positions[v], b.positions[v]) << v;
    for (size_t v = 0; v < a.normals.size(); ++v) ASSERT_EQ(a.normals[v], b.normals[v]) << v;
    for (size_t v = 0; v < a.tangents.size(); ++v) ASSERT_EQ(a.tangents[v], b.tangents[v]) << v;
  };
  for (const double t : {0.0, 0.37, 1.1}) {
    const std::vector<glm::dmat4> joints =
        skinning_matrices(c.mesh, compose(c.skeleton, sample_clip(c.skeleton, &c.clip, t, WrapMode::Loop)));
    expect_same(checked.linear_blend(joints), skin_linear_blend(c.mesh, joints));
    expect_same(checked.dual_quaternion(joints), skin_dual_quaternion(c.mesh, joints));
  }
  // Vertex 0 on a zero-scale joint alone (cofactor fallback, then bind direction), vertex 1 with
  // two mirrored joints whose normal terms cancel, both with tangents.
  SkinnedMesh m;
  m.name = "fallbacks";
  m.positions = {glm::vec3(1, 2, 3), glm::vec3(-1, 0.5f, 2)};
  m.normals = {glm::vec3(0, 1, 0), glm::vec3(0.6f, 0.8f, 0)};
  m.tangents = {glm::vec4(1, 0, 0, 1), glm::vec4(0, 0, 1, -1)};
  m.influences_per_vertex = 2;
  m.joint_indices = {0, 1, 1, 2};
  m.weights = {1.0f, 0.0f, 0.5f, 0.5f};
  m.skin_joints = {0, 1, 2};
  const std::vector<glm::dmat4> joints = {glm::scale(glm::dmat4(1.0), glm::dvec3(0.0, 1.0, 1.0)), glm::dmat4(1.0),
                                          glm::scale(glm::dmat4(1.0), glm::dvec3(-1.0, -1.0, -1.0))};
  const CheckedMesh fallbacks(m);
  expect_same(fallbacks.linear_blend(joints), skin_linear_blend(m, joints));
  expect_same(fallbacks.dual_quaternion(joints), skin_dual_quaternion(m, joints));
}

// JointWorlds (what eval reads node by node) holds only parents' and kept joints' world matrices
// and recomputes the rest: every matrix is compose()'s bit for bit, and every error is the one
// sample_clip() + compose() give, in their order.
TEST(Robustness, JointWorldsAreComposeBitForBit) {
  const Character w1 = make_w1_character();
  for (const double t : {-0.3, 0.0, 0.37, 0.9, 5.0}) {
    for (const WrapMode wrap : {WrapMode::Clamp, WrapMode::Loop}) {
      for (const Clip* clip : {&w1.clip, static_cast<const Clip*>(nullptr)}) {
        const std::vector<glm::dmat4> world = compose(w1.skeleton, sample_clip(w1.skeleton, clip, t, wrap));
        std::vector<bool> keep(w1.skeleton.joint_count(), false);
        keep[w1.skeleton.joint_count() - 1] = true;
        const JointWorlds worlds(w1.skeleton, clip, t, wrap, keep);
        ASSERT_EQ(worlds.size(), world.size());
        for (size_t j = 0; j < world.size(); ++j) EXPECT_TRUE(worlds.world(j) == world[j]) << "joint " << j;
        EXPECT_TRUE(skinning_matrices(w1.mesh, worlds) == skinning_matrices(w1.mesh, world));
      }
    }
  }
  const auto same_error = [](const Skeleton& s, const Clip* c, double t) {
    const std::string composed = error_of([&] { compose(s, sample_clip(s, c, t, WrapMode::Clamp)); });
    EXPECT_FALSE(composed.empty());
    EXPECT_EQ(error_of([&] { JointWorlds(s, c, t, WrapMode::Clamp); }), composed);
  };
  Skeleton s;
  s.parents = {-1, 0, 1, 2};
  s.rest.resize(4);
  s.rest[1].scale = glm::vec3(1e20f);
  s.rest[3].scale = glm::vec3(1e20f);
  same_error(s, nullptr, 0.0);  // joint 3 overflows
  Clip c;
  c.name = "walk";
  c.joints.resize(4);
  c.joints[3].translation.times = {0.0f, 1.0f, 2.0f};
  c.joints[3].translation.values = {glm::vec3(0), glm::vec3(1)};
  c.duration = 2.0f;
  same_error(s, &c, 1.5);  // a bad track of joint 3 comes before joint 3's overflow
  same_error(s, &c, double(NAN));
  s.rest[3].scale = glm::vec3(1.0f);
  s.parents[2] = 3;
  same_error(s, nullptr, 0.0);  // parent order
  EXPECT_ERROR(JointWorlds(two_joints(), nullptr, 0.0, WrapMode::Clamp).world(2), "joint 2: out of range");
}

constexpr float kBig = 3e38f;

TEST(Robustness, WorldMatrixOverflowingFloatIsAnError) {
  Skeleton s;
  s.parents = {-1, 0, 1, 2};
  s.rest.resize(4);
  s.rest[1].scale = glm::vec3(1e20f);
  s.rest[3].scale = glm::vec3(1e20f);  // 1e40 in double: finite, but no float32 holds it
  EXPECT_ERROR(compose(s, rest_pose(s)), "joint 3: world matrix overflows float32");
  s.rest[3].scale = glm::vec3(1.0f);
  s.rest[3].translation = glm::vec3(0, 0, kBig);
  EXPECT_ERROR(compose(s, rest_pose(s)), "joint 3: world matrix overflows float32");
  s.rest[3].translation = glm::vec3(0, 0, 1e18f);  // 1e38 fits
  EXPECT_NO_THROW(compose(s, rest_pose(s)));
}

TEST(Robustness, SkinningMatrixAndPositionOverflowsAreErrors) {
  SkinnedMesh m = one_vertex_mesh();
  m.inverse_bind[1] = glm::mat4(kBig);  // an inverse bind of 3e38 (finite, valid float)
  std::vector<glm::dmat4> world(2, glm::dmat4(1.0));
  world[1] = glm::scale(glm::dmat4(1.0), glm::dvec3(2.0));
  EXPECT_ERROR(skinning_matrices(m, world), "mesh 'm': skin joint 1: skinning matrix overflows float32");
  world[1] = glm::dmat4(1.0);
  const std::vector<glm::dmat4> joints = skinning_matrices(m, world);  // 3e38 fits
  m.positions[0] = glm::vec3(2, 2, 2);  // 3e38 * 2: the position overflows
  m.weights = {0.0f, 1.0f};
  EXPECT_ERROR(skin_linear_blend(m, joints), "mesh 'm': vertex 0: position overflows float32");
  EXPECT_ERROR(skin_dual_quaternion(m, joints), "mesh 'm': vertex 0: position overflows float32");
  m.positions[0] = glm::vec3(0.5f, 0, 0);  // 1.5e38: fine
  const SkinnedVertices out = skin_linear_blend(m, joints);
  EXPECT_TRUE(std::isfinite(out.positions[0].x));
  EXPECT_TRUE(std::isfinite(out.normals[0].x));
}

}  // namespace
}  // namespace vkskin::cpu
