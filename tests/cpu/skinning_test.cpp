// SPDX-License-Identifier: MIT
#include "vkskin/cpu/reference.hpp"
#include "vkskin/model/w1.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace vkskin::cpu {
namespace {

constexpr double kPi = 3.14159265358979323846;

void expect_near(const glm::dvec3& a, const glm::dvec3& b, double tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

// A cylinder of radius 1 along +x from 0 to 2, bound to two joints at x = 0 and x = 1; rings at
// x = 0.5 .. 1.5 blend the two joints, the middle ring half-and-half.
struct Cylinder {
  Skeleton skeleton;
  SkinnedMesh mesh;
};

Cylinder twisted_cylinder_rig() {
  Cylinder c;
  c.skeleton.parents = {-1, 0};
  c.skeleton.rest.resize(2);
  c.skeleton.rest[1].translation = glm::vec3(1, 0, 0);
  SkinnedMesh& m = c.mesh;
  m.influences_per_vertex = 2;
  m.skin_joints = {0, 1};
  m.inverse_bind = {glm::mat4(1.0f), glm::translate(glm::mat4(1.0f), glm::vec3(-1, 0, 0))};
  for (int ring = 0; ring <= 8; ++ring) {
    const float x = 0.25f * ring;
    const float w1 = std::clamp((x - 0.5f) / 1.0f, 0.0f, 1.0f);
    for (int k = 0; k < 12; ++k) {
      const float a = float(2 * kPi * k / 12);
      m.positions.push_back(glm::vec3(x, std::cos(a), std::sin(a)));
      m.normals.push_back(glm::vec3(0, std::cos(a), std::sin(a)));
      m.joint_indices.insert(m.joint_indices.end(), {0, 1});
      m.weights.insert(m.weights.end(), {1.0f - w1, w1});
    }
  }
  return c;
}

TEST(Skinning, SingleInfluenceIsTheRigidTransform) {
  Character c = make_w1_character();
  for (size_t i = 0; i < c.mesh.weights.size(); ++i) c.mesh.weights[i] = (i % 4 == 0) ? 1.0f : 0.0f;
  const LocalPose pose = sample_clip(c.skeleton, &c.clip, 1.3, WrapMode::Clamp);
  const glm::dmat4 root = glm::translate(glm::dmat4(1.0), glm::dvec3(4, 0, -2));
  const std::vector<glm::dmat4> joints = skinning_matrices(c.mesh, compose(c.skeleton, pose, root));
  const SkinnedVertices lbs = skin_linear_blend(c.mesh, joints);
  const SkinnedVertices dqs = skin_dual_quaternion(c.mesh, joints);
  for (size_t v = 0; v < c.mesh.vertex_count(); v += 7) {
    const glm::dmat4& j = joints[c.mesh.joint_indices[4 * v]];
    const glm::dvec3 expected = glm::dvec3(j * glm::dvec4(glm::dvec3(c.mesh.positions[v]), 1.0));
    expect_near(lbs.positions[v], expected, 1e-12);
    expect_near(dqs.positions[v], expected, 1e-13);  // W1 joints carry uniform scale: DQS's stretch path
    const glm::dvec3 n = glm::normalize(glm::transpose(glm::inverse(glm::dmat3(j))) * glm::dvec3(c.mesh.normals[v]));
    expect_near(lbs.normals[v], n, 1e-12);
    expect_near(dqs.normals[v], n, 1e-13);
  }
}

TEST(Skinning, ArmVertexByHand) {
  // Bind: two joints along x at 0 and 1. Pose: joint 1 bends 90 degrees about z.
  Skeleton s;
  s.parents = {-1, 0};
  s.rest.resize(2);
  s.rest[1].translation = glm::vec3(1, 0, 0);
  SkinnedMesh m;
  m.positions = {glm::vec3(2, 0, 0)};
  m.normals = {glm::vec3(0, 1, 0)};
  m.influences_per_vertex = 2;
  m.joint_indices = {0, 1};
  m.weights = {0.25f, 0.75f};
  m.skin_joints = {0, 1};
  m.inverse_bind = {glm::mat4(1.0f), glm::translate(glm::mat4(1.0f), glm::vec3(-1, 0, 0))};
  LocalPose pose = rest_pose(s);
  pose.rotation[1] = glm::angleAxis(kPi / 2, glm::dvec3(0, 0, 1));
  const SkinnedVertices out = skin_linear_blend(m, skinning_matrices(m, compose(s, pose)));
  // Joint 0 leaves the vertex at (2,0,0); joint 1 takes it to (1,1,0); 0.25 and 0.75 of each.
  expect_near(out.positions[0], glm::dvec3(0.25 * 2 + 0.75 * 1, 0.75 * 1, 0), 1e-12);
  // Normal (0,1,0): joint 0 keeps it, joint 1 turns it to (-1,0,0).
  expect_near(out.normals[0], glm::normalize(glm::dvec3(-0.75, 0.25, 0)), 1e-12);
}

TEST(Skinning, NormalsUseTheInverseTransposeUnderNonUniformScale) {
  Skeleton s;
  s.parents = {-1};
  s.rest.resize(1);
  s.rest[0].scale = glm::vec3(2, 1, 1);
  SkinnedMesh m;
  m.positions = {glm::vec3(1, 1, 0)};
  m.normals = {glm::vec3(glm::normalize(glm::dvec3(1, 1, 0)))};  // the plane x + y = const
  m.influences_per_vertex = 1;
  m.joint_indices = {0};
  m.weights = {1.0f};
  m.skin_joints = {0};
  m.inverse_bind = {glm::mat4(1.0f)};
  const SkinnedVertices out = skin_linear_blend(m, skinning_matrices(m, compose(s, rest_pose(s))));
  expect_near(out.positions[0], glm::dvec3(2, 1, 0), 1e-12);
  // The stretched plane x/2 + y = const has normal (1/2, 1, 0).
  expect_near(out.normals[0], glm::normalize(glm::dvec3(0.5, 1, 0)), 1e-14);
}

TEST(Skinning, DualQuaternionKeepsVolumeWhereLinearBlendCollapses) {
  Cylinder c = twisted_cylinder_rig();
  LocalPose pose = rest_pose(c.skeleton);
  pose.rotation[1] = glm::angleAxis(kPi * 170.0 / 180.0, glm::dvec3(1, 0, 0));  // twist about the axis
  const std::vector<glm::dmat4> joints = skinning_matrices(c.mesh, compose(c.skeleton, pose));
  const SkinnedVertices lbs = skin_linear_blend(c.mesh, joints);
  const SkinnedVertices dqs = skin_dual_quaternion(c.mesh, joints);
  for (size_t v = 0; v < c.mesh.vertex_count(); ++v) {
    const double w1 = c.mesh.weights[2 * v + 1];
    const double lbs_radius = glm::length(glm::dvec2(lbs.positions[v].y, lbs.positions[v].z));
    const double dqs_radius = glm::length(glm::dvec2(dqs.positions[v].y, dqs.positions[v].z));
    // LBS averages two points on the circle: the chord midpoint, radius |cos(w1 * 0)...| closed form
    // for weights (1 - w1, w1) of angles 0 and phi: |(1 - w1) + w1 e^{i phi}|.
    const double phi = kPi * 170.0 / 180.0;
    const double expected_lbs = std::hypot((1 - w1) + w1 * std::cos(phi), w1 * std::sin(phi));
    EXPECT_NEAR(lbs_radius, expected_lbs, 1e-6);
    EXPECT_NEAR(dqs_radius, 1.0, 1e-6) << "vertex " << v;  // float-stored ring: radius 1 +- 3e-8
    EXPECT_NEAR(dqs.positions[v].x, c.mesh.positions[v].x, 1e-13);
    if (std::abs(w1 - 0.5) < 1e-6) {
      EXPECT_LT(lbs_radius, 0.1);  // the candy wrapper
    }
  }
}

TEST(Skinning, DualQuaternionEqualsLinearBlendForRigidSingleInfluence) {
  Cylinder c = twisted_cylinder_rig();
  for (size_t v = 0; v < c.mesh.vertex_count(); ++v) {
    const bool to_joint1 = c.mesh.weights[2 * v + 1] >= 0.5f;
    c.mesh.weights[2 * v] = to_joint1 ? 0.0f : 1.0f;
    c.mesh.weights[2 * v + 1] = to_joint1 ? 1.0f : 0.0f;
  }
  LocalPose pose = rest_pose(c.skeleton);
  pose.rotation[0] = glm::angleAxis(0.4, glm::normalize(glm::dvec3(1, 2, 3)));
  pose.rotation[1] = glm::angleAxis(2.5, glm::normalize(glm::dvec3(-1, 0, 1)));
  pose.translation[0] = glm::dvec3(3, -1, 2);
  const std::vector<glm::dmat4> joints = skinning_matrices(c.mesh, compose(c.skeleton, pose));
  const SkinnedVertices lbs = skin_linear_blend(c.mesh, joints);
  const SkinnedVertices dqs = skin_dual_quaternion(c.mesh, joints);
  for (size_t v = 0; v < c.mesh.vertex_count(); ++v) {
    expect_near(dqs.positions[v], lbs.positions[v], 1e-12);
    expect_near(dqs.normals[v], lbs.normals[v], 1e-12);
  }
}

}  // namespace
}  // namespace vkskin::cpu
