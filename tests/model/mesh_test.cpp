// SPDX-License-Identifier: MIT
#include "vkskin/model/error.hpp"
#include "vkskin/model/mesh.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace vkskin {
namespace {

SkinnedMesh two_vertex_mesh() {
  SkinnedMesh m;
  m.name = "body";
  m.positions = {glm::vec3(0, 0, 0), glm::vec3(3, 4, 12)};
  m.normals = {glm::vec3(0, 1, 0), glm::vec3(1, 0, 0)};
  m.influences_per_vertex = 2;
  m.joint_indices = {0, 1, 1, 0};
  m.weights = {0.25f, 0.75f, 1.0f, 0.0f};
  m.skin_joints = {1, 0};
  return m;
}

std::string error_of(SkinnedMesh m, size_t joints = 2) {
  try {
    validate_mesh(m, joints);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Mesh, ValidMeshGetsIdentityInverseBinds) {
  SkinnedMesh m = two_vertex_mesh();
  const MeshValidation v = validate_mesh(m, 2);
  EXPECT_EQ(v.renormalized_vertices, 0u);
  ASSERT_EQ(m.inverse_bind.size(), 2u);
  EXPECT_EQ(m.inverse_bind[1], glm::mat4(1.0f));
  EXPECT_DOUBLE_EQ(bbox_diagonal(m), 13.0);
}

TEST(Mesh, RenormalizesEveryVertexAndCountsLargeOffsets) {
  SkinnedMesh m = two_vertex_mesh();
  // 4.0 is off by more than 1e-3 (counted for the warning); 0.9995 is within it, but SPEC 3
  // normalizes it too: a crowd 1 km out would move by (1 - 0.9995) x 1000 m otherwise.
  m.weights = {1.0f, 3.0f, 0.6f, 0.3995f};
  const MeshValidation v = validate_mesh(m, 2);
  EXPECT_EQ(v.renormalized_vertices, 1u);
  EXPECT_EQ(v.zero_weight_vertices, 0u);
  EXPECT_EQ(m.weights[0], 0.25f);
  EXPECT_EQ(m.weights[1], 0.75f);
  // Divided in double and rounded once.
  EXPECT_EQ(m.weights[2], float(double(0.6f) / (double(0.6f) + double(0.3995f))));
  EXPECT_EQ(m.weights[3], float(double(0.3995f) / (double(0.6f) + double(0.3995f))));
  EXPECT_NEAR(double(m.weights[2]) + double(m.weights[3]), 1.0, 1e-7);
}

TEST(Mesh, ZeroWeightSumGetsWeightOneOnItsFirstJoint) {
  SkinnedMesh m = two_vertex_mesh();
  m.weights[2] = 0.0f;
  m.weights[3] = 0.0f;
  const MeshValidation v = validate_mesh(m, 2);
  EXPECT_EQ(v.zero_weight_vertices, 1u);
  EXPECT_EQ(m.weights[2], 1.0f);
  EXPECT_EQ(m.weights[3], 0.0f);
}

TEST(Mesh, RejectsBadInfluences) {
  SkinnedMesh m = two_vertex_mesh();
  m.joint_indices[3] = 2;
  EXPECT_NE(error_of(m).find("mesh 'body': vertex 1: joint index 2 out of range [0, 2)"), std::string::npos);
  m = two_vertex_mesh();
  m.weights[1] = -0.5f;
  EXPECT_NE(error_of(m).find("vertex 0: weight 1 is -0.5"), std::string::npos);
  m = two_vertex_mesh();
  m.weights[0] = std::nanf("");
  EXPECT_NE(error_of(m).find("must be finite"), std::string::npos);
  m = two_vertex_mesh();
  m.weights.pop_back();
  EXPECT_NE(error_of(m).find("expected 4"), std::string::npos);
}

TEST(Mesh, RejectsBadSkin) {
  SkinnedMesh m = two_vertex_mesh();
  EXPECT_NE(error_of(m, 1).find("skin joint 0: skeleton joint 1 out of range"), std::string::npos);
  m = two_vertex_mesh();
  m.inverse_bind = {glm::mat4(1.0f)};
  EXPECT_NE(error_of(m).find("1 inverse bind matrices for 2 skin joints"), std::string::npos);
  m = two_vertex_mesh();
  m.inverse_bind = {glm::mat4(1.0f), glm::mat4(std::nanf(""))};
  EXPECT_NE(error_of(m).find("skin joint 1: inverse bind matrix is not finite"), std::string::npos);
  m = two_vertex_mesh();
  m.skin_joints.clear();
  EXPECT_NE(error_of(m).find("skin has no joints"), std::string::npos);
}

TEST(Mesh, RejectsBadVertexData) {
  SkinnedMesh m = two_vertex_mesh();
  m.normals.pop_back();
  EXPECT_NE(error_of(m).find("1 normals for 2 vertices"), std::string::npos);
  m = two_vertex_mesh();
  m.positions[1].z = INFINITY;
  EXPECT_NE(error_of(m).find("vertex 1: position is not finite"), std::string::npos);
}

TEST(Mesh, RemapFollowsJointReorder) {
  SkinnedMesh m = two_vertex_mesh();
  remap_mesh(m, {1, 0});
  EXPECT_EQ(m.skin_joints, (std::vector<int32_t>{0, 1}));
  m.skin_joints = {5};
  EXPECT_THROW(remap_mesh(m, {1, 0}), Error);
}

}  // namespace
}  // namespace vkskin
