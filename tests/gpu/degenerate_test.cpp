// SPDX-License-Identifier: MIT
// Degenerate, mirrored and overflowing joints (SPEC 3): mirrored joints in dual quaternion
// skinning against the CPU reference; zero- and flat-scale joints never give NaN and match the
// CPU reference, which is the one definition of SPEC 3's rule (its hand-worked checks are in
// tests/cpu/singular_test.cpp); non-finite results are an error, never a result.
#include "test_util.hpp"

#include "vkskin/cpu/reference.hpp"

#include <glm/gtc/matrix_inverse.hpp>

#include <cmath>
#include <cstring>

namespace vkskin::test {
namespace {

using gpu::Instance;

Transform trs(glm::vec3 t, glm::quat r, glm::vec3 s) {
  Transform x;
  x.translation = t;
  x.rotation = r;
  x.scale = s;
  return x;
}

Skeleton skeleton_of(std::vector<int32_t> parents, std::vector<Transform> rest) {
  Skeleton s;
  for (size_t j = 0; j < parents.size(); ++j) s.names.push_back(std::string("j").append(std::to_string(j)));
  s.parents = std::move(parents);
  s.rest = std::move(rest);
  return s;
}

// A 2-unit cube-ish cloud with `slots` influences per vertex over all joints of the skeleton.
SkinnedMesh cloud(Random& rng, uint32_t joints, uint32_t vertices, uint32_t slots, bool tangents) {
  SkinnedMesh m;
  m.name = "cloud";
  for (uint32_t j = 0; j < joints; ++j) m.skin_joints.push_back(int32_t(j));
  m.influences_per_vertex = slots;
  for (uint32_t v = 0; v < vertices; ++v) {
    m.positions.push_back(rng.vec3(-1, 1));
    m.normals.push_back(rng.unit());
    if (tangents) m.tangents.push_back(glm::vec4(rng.unit(), 1.0f));
    float sum = 0.0f;
    std::vector<float> w(slots);
    for (float& x : w) sum += (x = float(rng.uniform(0.1, 1.0)));
    for (uint32_t s = 0; s < slots; ++s) {
      m.joint_indices.push_back(rng.index(joints));
      m.weights.push_back(w[s] / sum);
    }
  }
  return m;
}

// Mesh m with a vertex per entry of `vertices`: its (joint, weight) slots, a random place and
// normal (and tangent, w = -1) from Random(seed).
template <size_t N>
SkinnedMesh with_vertices(SkinnedMesh m, const std::vector<std::array<std::pair<uint32_t, float>, N>>& vertices,
                          uint32_t seed, bool tangents) {
  Random rng(seed);
  m.influences_per_vertex = N;
  for (const auto& slots : vertices) {
    m.positions.push_back(rng.vec3(-1, 1));
    m.normals.push_back(rng.unit());
    if (tangents) m.tangents.push_back(glm::vec4(rng.unit(), -1.0f));
    for (auto [joint, weight] : slots) {
      m.joint_indices.push_back(joint);
      m.weights.push_back(weight);
    }
  }
  return m;
}

class Degenerate : public GpuTest {};

// Joints 1 and 3 are mirrored along different axes (scale x -1, scale y -2) under the same
// rotation, so their (-Q) factors are exactly 180 degrees apart: a hemisphere tie (dot ~ 1e-9 in
// double, noise of either sign in float) that the documented tie rule (cpu::kHemisphereTie and
// canonical signs, reference.hpp) resolves the same way on both backends.
TEST_F(Degenerate, MirroredJointsDualQuaternionMatchTheCpu) {
  Random rng(2);
  gpu::Evaluator& ev = make_evaluator();
  const glm::quat q = glm::angleAxis(0.7f, glm::normalize(glm::vec3(1, 2, 3)));
  const Skeleton s = skeleton_of({-1, 0, 1, 0, 3},
                                 {trs({0, 0, 0}, glm::quat(1, 0, 0, 0), {1, 1, 1}), trs({0.5f, 0, 0}, q, {-1, 1, 1}),
                                  trs({0, 0.5f, 0}, glm::angleAxis(0.3f, glm::normalize(glm::vec3(0, 1, 1))), {1, 1.5f, 1}),
                                  trs({0, 0, 0.5f}, q, {1, -2, 1}), trs({0.2f, 0, 0}, q, {-1, -1, -1})});
  const SkeletonId sid = ev.add_skeleton(s);
  for (bool tangents : {false, true}) {
    const MeshId mid = ev.add_mesh(sid, cloud(rng, 5, 400, 3, tangents));
    std::vector<Instance> batch(2);
    for (Instance& i : batch) i.skeleton = sid, i.mesh = mid;
    batch[1].world = glm::rotate(glm::mat4(1.0f), 1.0f, glm::vec3(0, 1, 0));
    gpu::ConformanceOptions o;
    o.frame.skinning = gpu::SkinningMethod::DualQuaternion;
    expect_pass(gpu::run_conformance(ev, batch, o));
    o.frame.skinning = gpu::SkinningMethod::LinearBlend;
    expect_pass(gpu::run_conformance(ev, batch, o));
  }
}

// The hemisphere pivot is the first influence with weight (SPEC 3 via the CPU reference), on the
// GPU too: four rotations of 145 degrees whose quaternions have pairwise negative dot products
// (as coverage_test.cpp's AntipodalBlendPivotsOnTheFirstNonZeroInfluence, with A now opposite to
// B), so a pivot taken from a weightless slot, or a slot tested before its pivot, flips the wrong
// terms and moves the vertex by about its distance from the joints.
TEST_F(Degenerate, DualQuaternionPivotIsTheFirstWeightedInfluence) {
  gpu::Evaluator& ev = make_evaluator();
  const float w = 0.3f, s = std::sqrt(1.0f - w * w), c120 = -0.5f, s120 = std::sqrt(3.0f) / 2.0f;
  // glm::quat(w, x, y, z).
  const Skeleton sk = skeleton_of({-1, -1, -1, -1}, {trs({0, 0, 0.5f}, glm::quat(w, -s, 0, 0), {1, 1, 1}),
                                                      trs({1, 0, 0}, glm::quat(w, s, 0, 0), {1, 1, 1}),
                                                      trs({0, 2, 0}, glm::quat(w, s * c120, s * s120, 0), {1, 1, 1}),
                                                      trs({0, 0, 3}, glm::quat(w, s * c120, -s * s120, 0), {1, 1, 1})});
  const SkeletonId sid = ev.add_skeleton(sk);
  SkinnedMesh m;
  m.name = "pivots";
  m.skin_joints = {0, 1, 2, 3};
  // Weightless first slot(s), then the pivot; a weighted first slot; a pivot in the last slot.
  const std::vector<std::array<std::pair<uint32_t, float>, 4>> slots = {
      {{{0, 0.0f}, {1, 0.2f}, {2, 0.3f}, {3, 0.5f}}}, {{{0, 0.0f}, {0, 0.0f}, {1, 0.6f}, {2, 0.4f}}},
      {{{1, 0.2f}, {0, 0.3f}, {2, 0.25f}, {3, 0.25f}}}, {{{2, 0.0f}, {3, 0.0f}, {0, 0.0f}, {1, 1.0f}}}};
  const MeshId mid = ev.add_mesh(sid, with_vertices(m, slots, 5, false));
  Instance inst;
  inst.skeleton = sid;
  inst.mesh = mid;
  gpu::FrameOptions fo;
  fo.skinning = gpu::SkinningMethod::DualQuaternion;
  const gpu::Status st = ev.evaluate(std::span(&inst, 1), fo);
  ASSERT_TRUE(st.ok()) << gpu::describe(st);
  EXPECT_EQ(ev.timings().redone_rows, 0u);  // regular joints: the first dispatch's result
  const gpu::SkinnedOutput out = ev.skinned_vertices(0);
  const SkinnedMesh& gm = ev.mesh(mid);
  const auto world = cpu::compose(ev.skeleton(sid), cpu::rest_pose(ev.skeleton(sid)), glm::dmat4(1.0));
  const cpu::SkinnedVertices ref = cpu::skin_dual_quaternion(gm, cpu::skinning_matrices(gm, world));
  for (size_t v = 0; v < slots.size(); ++v) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(out.positions[v][c], ref.positions[v][c], 1e-5) << "vertex " << v;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(out.normals[v][c], ref.normals[v][c], gpu::kNormalTolerance) << "vertex " << v;
  }
}

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

TEST_F(Degenerate, ZeroAndFlatScaleJointsFollowSpec3) {
  using gpu::kNormalTolerance;
  gpu::Evaluator& ev = make_evaluator();
  const glm::quat q = glm::angleAxis(0.9f, glm::normalize(glm::vec3(3, 1, 2)));
  // 0 root, 1 zero scale, 2 flat scale (y = 0), 3 regular with non-uniform scale, 4 child of the
  // zero-scale joint (so also singular).
  const Skeleton s = skeleton_of({-1, 0, 0, 0, 1},
                                 {trs({0, 0, 0}, q, {1, 1, 1}), trs({0.5f, 0, 0}, q, {0, 0, 0}),
                                  trs({0, 0.5f, 0}, glm::angleAxis(0.4f, glm::normalize(glm::vec3(0, 1, 1))), {1, 0, 1}),
                                  trs({0, 0, 0.5f}, q, {1, 2, 0.5f}),
                                  trs({0.1f, 0, 0}, q, {1, 1, 1})});
  const SkeletonId sid = ev.add_skeleton(s);
  SkinnedMesh m;
  m.name = "hidden parts";
  m.skin_joints = {0, 1, 2, 3, 4};
  // (joint, weight) pairs per vertex: half on a hidden joint, a weight-0 slot naming one, only
  // hidden joints, only the flat one, two hidden ones, and ordinary vertices.
  const std::vector<std::array<std::pair<uint32_t, float>, 2>> slots = {
      {{{3, 0.5f}, {1, 0.5f}}}, {{{3, 1.0f}, {1, 0.0f}}}, {{{1, 1.0f}, {4, 0.0f}}}, {{{2, 1.0f}, {0, 0.0f}}},
      {{{1, 0.5f}, {2, 0.5f}}}, {{{4, 0.7f}, {1, 0.3f}}}, {{{0, 0.6f}, {3, 0.4f}}}, {{{2, 0.2f}, {3, 0.8f}}}};
  const MeshId mid = ev.add_mesh(sid, with_vertices(m, slots, 9, true));
  Instance inst;
  inst.skeleton = sid;
  inst.mesh = mid;
  inst.world = glm::translate(glm::mat4(1.0f), glm::vec3(1, 2, 3));
  const cpu::LocalPose pose = cpu::rest_pose(ev.skeleton(sid));
  const auto world = cpu::compose(ev.skeleton(sid), pose, glm::dmat4(inst.world));
  const SkinnedMesh& gm = ev.mesh(mid);
  const auto joints = cpu::skinning_matrices(gm, world);
  for (auto method : {gpu::SkinningMethod::LinearBlend, gpu::SkinningMethod::DualQuaternion}) {
    SCOPED_TRACE(method == gpu::SkinningMethod::LinearBlend ? "linear blend" : "dual quaternion");
    gpu::FrameOptions fo;
    fo.skinning = method;
    gpu::Status st = ev.evaluate(std::span(&inst, 1), fo);
    ASSERT_TRUE(st.ok()) << gpu::describe(st);
    // SPEC 3's fallback is the skin stage's second dispatch (shaders/skin.comp): linear blend
    // redoes the vertices without a regular influence (2 to 5), dual quaternion also those with
    // a weighted singular one (0 and 7).
    EXPECT_EQ(ev.timings().redone_rows, method == gpu::SkinningMethod::LinearBlend ? 4u : 6u);
    const gpu::SkinnedOutput out = ev.skinned_vertices(0);
    // Every vertex through the second dispatch: the same bytes.
    fo.redo_all_vertices = true;
    st = ev.evaluate(std::span(&inst, 1), fo);
    ASSERT_TRUE(st.ok()) << gpu::describe(st);
    EXPECT_EQ(ev.timings().redone_rows, slots.size());
    const gpu::SkinnedOutput all_redone = ev.skinned_vertices(0);
    EXPECT_EQ(0, std::memcmp(out.positions.data(), all_redone.positions.data(), 12 * slots.size()));
    EXPECT_EQ(0, std::memcmp(out.normals.data(), all_redone.normals.data(), 12 * slots.size()));
    EXPECT_EQ(0, std::memcmp(out.tangents.data(), all_redone.tangents.data(), 16 * slots.size()));
    const cpu::SkinnedVertices ref =
        method == gpu::SkinningMethod::LinearBlend ? cpu::skin_linear_blend(gm, joints) : cpu::skin_dual_quaternion(gm, joints);
    double max_p = 0.0, max_n = 0.0, max_t = 0.0;
    for (size_t v = 0; v < slots.size(); ++v) {
      SCOPED_TRACE("vertex " + std::to_string(v));
      max_p = std::max(max_p, gpu::vector_error(ref.positions[v], glm::dvec3(out.positions[v])));
      max_n = std::max(max_n, gpu::vector_error(ref.normals[v], glm::dvec3(out.normals[v])));
      max_t = std::max(max_t, gpu::vector_error(ref.tangents[v], glm::dvec3(glm::vec3(out.tangents[v]))));
      ASSERT_TRUE(finite(out.positions[v]) && finite(out.normals[v]) && finite(glm::vec3(out.tangents[v])));
      // Positions move as the formula says, on both backends.
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(out.positions[v][c], ref.positions[v][c], 1e-4);
      EXPECT_NEAR(glm::length(out.normals[v]), 1.0f, 1e-5);
      EXPECT_NEAR(glm::length(glm::vec3(out.tangents[v])), 1.0f, 1e-5);
      EXPECT_EQ(out.tangents[v].w, -1.0f);
      // Normals and tangents as the CPU reference (the one definition of SPEC 3's rule; worked by
      // hand in tests/cpu/singular_test.cpp), within SPEC 6's normal tolerance.
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(out.normals[v][c], ref.normals[v][c], kNormalTolerance);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(out.tangents[v][c], ref.tangents[v][c], kNormalTolerance);
    }
    std::printf("%s: max error vs the CPU reference: positions %.3g, normals %.3g, tangents %.3g\n",
                method == gpu::SkinningMethod::LinearBlend ? "linear blend" : "dual quaternion", max_p, max_n, max_t);
    // A weight-0 slot on a hidden joint changes nothing: vertex 1 is joint 3 alone.
    const glm::dvec3 alone = glm::normalize(glm::inverseTranspose(glm::dmat3(joints[3])) * glm::dvec3(gm.normals[1]));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(out.normals[1][c], alone[c], 1e-4);
  }
}

// Overflow is an error, not a result: an inverse bind of 3e38 under a scaled root, a root of
// 3e38, joint translations that overflow; the next good frame is fine again.
TEST_F(Degenerate, NonFiniteResultsAreAnError) {
  Random rng(4);
  gpu::Evaluator& ev = make_evaluator();
  const Skeleton s = skeleton_of({-1, 0}, {trs({0, 0, 0}, glm::quat(1, 0, 0, 0), {1, 1, 1}), trs({2, 0, 0}, glm::quat(1, 0, 0, 0), {1, 1, 1})});
  const SkeletonId sid = ev.add_skeleton(s);
  SkinnedMesh ok_mesh = cloud(rng, 2, 50, 2, true);
  SkinnedMesh big_ib = ok_mesh;
  big_ib.inverse_bind = {glm::mat4(1.0f), glm::scale(glm::mat4(1.0f), glm::vec3(3e38f))};
  const MeshId ok = ev.add_mesh(sid, ok_mesh);
  const MeshId big = ev.add_mesh(sid, big_ib);
  std::vector<Instance> batch(3);
  for (Instance& i : batch) i.skeleton = sid, i.mesh = ok;
  for (auto method : {gpu::SkinningMethod::LinearBlend, gpu::SkinningMethod::DualQuaternion}) {
    gpu::FrameOptions fo;
    fo.skinning = method;
    ASSERT_TRUE(ev.evaluate(batch, fo).ok());
    // Skinning matrix 3e38 * 2 overflows.
    batch[2].mesh = big;
    batch[2].world = glm::scale(glm::mat4(1.0f), glm::vec3(2.0f));
    gpu::Status st = ev.evaluate(batch, fo);
    EXPECT_EQ(st.code, gpu::StatusCode::NonFiniteResult) << gpu::describe(st);
    EXPECT_EQ(st.instance, 2u);
    EXPECT_NE(std::string(st.message()).find("not finite"), std::string::npos);
    // A root of 3e38: the joint at x = 2 lands at 6e38.
    batch[2].mesh = ok;
    batch[1].world = glm::scale(glm::mat4(1.0f), glm::vec3(3e38f));
    st = ev.evaluate(batch, fo);
    EXPECT_EQ(st.code, gpu::StatusCode::NonFiniteResult) << gpu::describe(st);
    EXPECT_EQ(st.instance, 1u);
    fo.skin_vertices = false;
    st = ev.evaluate(batch, fo);
    EXPECT_EQ(st.code, gpu::StatusCode::NonFiniteResult) << gpu::describe(st);
    EXPECT_EQ(st.instance, 1u);
    // Finite joints, overflowing vertices (3e38 * a position beyond 1.2 in x).
    fo.skin_vertices = true;
    batch[1].world = glm::mat4(1.0f);
    batch[1].world[0][0] = 3e38f;
    batch[1].world[3] = glm::vec4(-3e38f, 0, 0, 1);
    st = ev.evaluate(batch, fo);
    EXPECT_EQ(st.code, gpu::StatusCode::NonFiniteResult) << gpu::describe(st);
    batch[1].world = glm::mat4(1.0f);
    batch[2].world = glm::mat4(1.0f);
    st = ev.evaluate(batch, fo);
    EXPECT_TRUE(st.ok()) << gpu::describe(st);
  }
}

// Joints so large that float32 cofactors overflow (1e20 * a rotation) while positions stay
// finite: the frame is either right (normals R n, as the CPU) or an error, never the bind-pose
// normal passed off as a result.
TEST_F(Degenerate, HugeJointsAreRightOrAnError) {
  Random rng(21);
  gpu::Evaluator& ev = make_evaluator();
  const Skeleton s = skeleton_of({-1}, {trs({0, 0, 0}, glm::quat(1, 0, 0, 0), {1, 1, 1})});
  const SkeletonId sid = ev.add_skeleton(s);
  SkinnedMesh m = cloud(rng, 1, 20, 1, false);
  for (glm::vec3& p : m.positions) p *= 1e-20f;
  const glm::mat4 r = glm::mat4_cast(glm::angleAxis(1.1f, glm::normalize(glm::vec3(1, -2, 2))));
  m.inverse_bind = {glm::scale(glm::mat4(1.0f), glm::vec3(1e20f)) * r};
  const MeshId mid = ev.add_mesh(sid, m);
  Instance inst;
  inst.skeleton = sid;
  inst.mesh = mid;
  for (auto method : {gpu::SkinningMethod::LinearBlend, gpu::SkinningMethod::DualQuaternion}) {
    gpu::FrameOptions fo;
    fo.skinning = method;
    const gpu::Status st = ev.evaluate(std::span(&inst, 1), fo);
    if (!st.ok()) {
      EXPECT_EQ(st.code, gpu::StatusCode::NonFiniteResult) << gpu::describe(st);
      continue;
    }
    const gpu::SkinnedOutput out = ev.skinned_vertices(0);
    for (size_t v = 0; v < m.vertex_count(); ++v) {
      const glm::vec3 expected = glm::mat3(r) * m.normals[v];
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(out.normals[v][c], expected[c], 1e-4) << "vertex " << v;
    }
  }
}

}  // namespace
}  // namespace vkskin::test
