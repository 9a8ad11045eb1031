// SPDX-License-Identifier: MIT
// Morph targets on import (SPEC 14): dense float, sparse (no bufferView) and KHR_mesh_quantization
// deltas kept sparsely, default weights (node over mesh), a CUBICSPLINE weights channel, morph-only
// primitives placed by their node; then the CPU reference on the imported file, against values
// worked out by hand.
#include "test_util.hpp"

#include "vkskin/cpu/morph.hpp"
#include "vkskin/cpu/reference.hpp"

#include <cstring>

using namespace vkskin;
using namespace vkskin::io;
using namespace vkskin::io::test;

namespace {

// A buffer of accessors, each in its own bufferView (4-byte aligned).
struct Builder {
  std::vector<uint8_t> bin;
  std::vector<std::string> views, accessors;

  int view(const void* data, size_t bytes) {
    bin.resize((bin.size() + 3) / 4 * 4, 0);
    const size_t offset = bin.size();
    bin.insert(bin.end(), static_cast<const uint8_t*>(data), static_cast<const uint8_t*>(data) + bytes);
    views.push_back(R"({"buffer":0,"byteOffset":)" + std::to_string(offset) + R"(,"byteLength":)" + std::to_string(bytes) + "}");
    return int(views.size() - 1);
  }
  int accessor(const std::string& body) {
    accessors.push_back("{" + body + "}");
    return int(accessors.size() - 1);
  }
  int floats(const std::vector<float>& v, const char* type, size_t count) {
    const int bv = view(v.data(), v.size() * 4);
    return accessor(R"("bufferView":)" + std::to_string(bv) + R"(,"componentType":5126,"count":)" +
                    std::to_string(count) + R"(,"type":")" + type + "\"");
  }
  std::string json(const std::string& rest) const {
    std::string v, a;
    for (const std::string& s : views) v += (v.empty() ? "" : ",") + s;
    for (const std::string& s : accessors) a += (a.empty() ? "" : ",") + s;
    return R"({"asset":{"version":"2.0"},"extensionsUsed":["KHR_mesh_quantization"],"extensionsRequired":["KHR_mesh_quantization"],
      "buffers":[{"byteLength":)" + std::to_string(bin.size()) + R"(,"uri":"data:application/octet-stream;base64,)" +
           base64(bin) + R"("}],"bufferViews":[)" + v + R"(],"accessors":[)" + a + "]," + rest + "}";
  }
};

Asset load(const std::string& json) {
  return load_gltf_memory(reinterpret_cast<const uint8_t*>(json.data()), json.size(), "morph.gltf", {}, false);
}

// 4 vertices, normals +z; targets:
//   T0 dense float: POSITION v1 += (0, 2, 0), NORMAL v0 += (1, 0, -1);
//   T1 sparse POSITION without bufferView: v0 (1, 0, 0), v2 (0, 0, 2), v3 (0, 3, 0);
//   T2 normalized SHORT POSITION: v2 (32767, 0, -32767) = (1, 0, -1).
// Node 0 (translation 10, 0, 0) has weights [0.25, 0.5, 1]; node 1 none: the mesh's [1, 1, 1].
// Animation 0: CUBICSPLINE weights of node 1, keys at 0 and 2 s.
// stray_weights: the primitive also has a WEIGHTS_0 without JOINTS_0 (and no skin), which a
// morph-only primitive ignores (commit 7228f67).
std::string morph_file(bool stray_weights = false) {
  Builder b;
  const int pos = b.floats({0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1}, "VEC3", 4);
  const int nrm = b.floats({0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1}, "VEC3", 4);
  const int t0p = b.floats({0, 0, 0, 0, 2, 0, 0, 0, 0, 0, 0, 0}, "VEC3", 4);
  const int t0n = b.floats({1, 0, -1, 0, 0, 0, 0, 0, 0, 0, 0, 0}, "VEC3", 4);
  const uint8_t idx[4] = {0, 2, 3, 0};
  const float vals[9] = {1, 0, 0, 0, 0, 2, 0, 3, 0};
  const int iv = b.view(idx, 3), vv = b.view(vals, sizeof vals);
  const int t1p = b.accessor(R"("componentType":5126,"count":4,"type":"VEC3","sparse":{"count":3,"indices":{"bufferView":)" +
                             std::to_string(iv) + R"(,"componentType":5121},"values":{"bufferView":)" + std::to_string(vv) + "}}");
  const int16_t q[16] = {0, 0, 0, 0, 0, 0, 0, 0, 32767, 0, -32767, 0, 0, 0, 0, 0};  // stride 8
  const int qv = b.view(q, sizeof q);
  b.views[size_t(qv)].insert(b.views[size_t(qv)].size() - 1, R"(,"byteStride":8)");
  const int t2p = b.accessor(R"("bufferView":)" + std::to_string(qv) + R"(,"componentType":5122,"normalized":true,"count":4,"type":"VEC3")");
  const int times = b.floats({0, 2}, "SCALAR", 2);
  // Per key: 3 in-tangents, 3 values, 3 out-tangents.
  const int values = b.floats({0, 0, 0, 0, 0, 0, 0.5f, 0, 0,  -1, 0, 0, 1, 0.4f, 0.2f, 0, 0, 0}, "SCALAR", 18);
  const std::string stray =
      stray_weights ? R"(,"WEIGHTS_0":)" + std::to_string(b.floats({1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0}, "VEC4", 4))
                    : std::string();
  return b.json(R"("nodes":[{"mesh":0,"translation":[10,0,0],"weights":[0.25,0.5,1]},{"mesh":0}],
    "meshes":[{"weights":[1,1,1],"primitives":[{"attributes":{"POSITION":)" + std::to_string(pos) + R"(,"NORMAL":)" +
                std::to_string(nrm) + stray + R"(},"targets":[{"POSITION":)" + std::to_string(t0p) + R"(,"NORMAL":)" +
                std::to_string(t0n) + R"(},{"POSITION":)" + std::to_string(t1p) + R"(},{"POSITION":)" + std::to_string(t2p) +
                R"(}]}]}],
    "animations":[{"channels":[{"sampler":0,"target":{"node":1,"path":"weights"}}],
                   "samplers":[{"input":)" + std::to_string(times) + R"(,"output":)" + std::to_string(values) +
                R"(,"interpolation":"CUBICSPLINE"}]}])");
}

TEST(MorphImport, TargetsAreStoredSparselyWithTheirDefaults) {
  const Asset a = load(morph_file());
  for (const std::string& w : a.warnings) ADD_FAILURE() << w;
  ASSERT_EQ(a.primitives.size(), 2u);  // both morph-only, in node order
  EXPECT_EQ(a.primitives[0].node, 0);
  EXPECT_EQ(a.primitives[1].node, 1);
  EXPECT_EQ(a.primitives[0].skin, -1);
  ASSERT_EQ(a.meshes.size(), 2u);  // one per node: the weights are the node's
  const SkinnedMesh& m = a.meshes[a.primitives[0].mesh_index];
  EXPECT_EQ(m.morph_weights, (std::vector<float>{0.25f, 0.5f, 1.0f}));  // node over mesh
  EXPECT_EQ(a.meshes[a.primitives[1].mesh_index].morph_weights, (std::vector<float>{1, 1, 1}));
  ASSERT_EQ(m.morph_targets.size(), 3u);
  const MorphTarget& t0 = m.morph_targets[0];
  EXPECT_EQ(t0.vertices, (std::vector<uint32_t>{0, 1}));
  EXPECT_EQ(t0.positions[0], glm::vec3(0, 0, 0));
  EXPECT_EQ(t0.positions[1], glm::vec3(0, 2, 0));
  EXPECT_EQ(t0.normals[0], glm::vec3(1, 0, -1));
  EXPECT_EQ(t0.normals[1], glm::vec3(0, 0, 0));
  const MorphTarget& t1 = m.morph_targets[1];
  EXPECT_EQ(t1.vertices, (std::vector<uint32_t>{0, 2, 3}));
  EXPECT_TRUE(t1.normals.empty());
  EXPECT_EQ(t1.positions[2], glm::vec3(0, 3, 0));
  const MorphTarget& t2 = m.morph_targets[2];
  EXPECT_EQ(t2.vertices, (std::vector<uint32_t>{2}));
  EXPECT_EQ(t2.positions[0], glm::vec3(1, 0, -1));
  EXPECT_EQ(m.morph_joint, a.joint_of_node[0]);
  // The weights channel is node 1's.
  ASSERT_EQ(a.clips.size(), 1u);
  const JointTracks& jt = a.clips[0].joints[size_t(a.joint_of_node[1])];
  EXPECT_EQ(jt.weight_count, 3u);
  EXPECT_EQ(jt.weights.interpolation, Interpolation::CubicSpline);
  EXPECT_EQ(jt.weights.values.size(), 18u);
  EXPECT_FLOAT_EQ(a.clips[0].duration, 2.0f);
}

TEST(MorphImport, MorphOnlyPrimitiveIsMorphedThenPlacedByItsNode) {
  const Asset a = load(morph_file());
  const SkinnedMesh& m = a.meshes[a.primitives[0].mesh_index];
  const std::vector<glm::dmat4> world = cpu::compose(a.skeleton, cpu::rest_pose(a.skeleton));
  const std::vector<double> w = cpu::sample_morph_weights(m, nullptr, 0.0);
  const cpu::SkinnedVertices v = cpu::skin_morphed(m, cpu::skinning_matrices(m, world), w, false);
  // p + 0.25 T0 + 0.5 T1 + 1 T2, then + (10, 0, 0).
  const glm::dvec3 expected[4] = {{10.5, 0, 0}, {11, 0.5, 0}, {11, 1, 0}, {10, 1.5, 1}};
  for (size_t i = 0; i < 4; ++i) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(v.positions[i][c], expected[i][c], 1e-12) << "vertex " << i;
  }
  // normalize((0, 0, 1) + 0.25 (1, 0, -1)).
  const glm::dvec3 n = glm::normalize(glm::dvec3(0.25, 0, 0.75));
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(v.normals[0][c], n[c], 1e-12);
  EXPECT_NEAR(v.normals[1].z, 1.0, 1e-12);
}

TEST(MorphImport, MorphOnlyPrimitiveWithStrayWeightsWithoutJointsLoads) {
  const std::string f = morph_file(true);
  ASSERT_NE(f.find("WEIGHTS_0"), std::string::npos);
  const Asset a = load(f);
  const Asset plain = load(morph_file());
  ASSERT_EQ(a.primitives.size(), 2u);
  EXPECT_EQ(a.primitives[0].skin, -1);
  const SkinnedMesh& m = a.meshes[a.primitives[0].mesh_index];
  const SkinnedMesh& p = plain.meshes[plain.primitives[0].mesh_index];
  // Placed by its node alone (one influence), the stray weights unread.
  EXPECT_EQ(m.influences_per_vertex, p.influences_per_vertex);
  EXPECT_EQ(m.joint_indices, p.joint_indices);
  EXPECT_EQ(m.weights, p.weights);
  EXPECT_EQ(m.morph_targets.size(), 3u);
}

TEST(MorphImport, CubicSplineWeightsChannelMatchesItsClosedForm) {
  const Asset a = load(morph_file());
  const SkinnedMesh& m = a.meshes[a.primitives[1].mesh_index];
  // Key 0: value (0, 0, 0), out-tangents (0.5, 0, 0); key 1: in-tangents (-1, 0, 0), value (1, 0.4, 0.2).
  for (double t : {0.5, 1.3}) {
    const double u = t / 2.0, dt = 2.0;
    const double h01 = -2 * u * u * u + 3 * u * u, h10 = u * u * u - 2 * u * u + u, h11 = u * u * u - u * u;
    const std::vector<double> w = cpu::sample_morph_weights(m, &a.clips[0], t);
    ASSERT_EQ(w.size(), 3u);
    EXPECT_NEAR(w[0], h10 * 0.5 * dt + h01 * 1.0 + h11 * -1.0 * dt, 1e-7) << t;
    EXPECT_NEAR(w[1], h01 * 0.4, 1e-7) << t;
    EXPECT_NEAR(w[2], h01 * 0.2, 1e-7) << t;
  }
  // Clamped outside the keys; node 0's mesh has no channel: its defaults.
  EXPECT_NEAR(cpu::sample_morph_weights(m, &a.clips[0], 5.0)[1], 0.4, 1e-7);
  EXPECT_EQ(cpu::sample_morph_weights(a.meshes[a.primitives[0].mesh_index], &a.clips[0], 1.0),
            (std::vector<double>{0.25, 0.5, 1.0}));
}

std::string load_error_of(const std::string& json) {
  try {
    (void)load(json);
  } catch (const Error& e) {
    return e.what();
  }
  return "NO ERROR";
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? s : s.replace(at, from.size(), to);
}

// SPEC 8: counts are checked before anything is read, and the message names the item.
TEST(MorphImport, BadTargetsAreErrorsNamingThem) {
  const std::string f = morph_file();
  // The file with `from` replaced by `to` fails to load with an error containing `message`.
  const auto expect_error = [&f](const std::string& from, const std::string& to, const std::string& message) {
    const std::string error = load_error_of(replaced(f, from, to));
    EXPECT_NE(error.find(message), std::string::npos) << error;
  };
  expect_error(R"("weights":[1,1,1])", R"("weights":[1,1])", "morph.gltf: mesh 0: weights has 2 entries for 3 morph targets");
  expect_error(R"("weights":[0.25,0.5,1])", R"("weights":[0.25])", "node 0: weights has 1 entries for 3 morph targets");
  // A default weight or node number beyond float32 range names its field (it was "default weight
  // is not finite" on the primitive, or "rest transform is not finite").
  expect_error(R"("weights":[1,1,1])", R"("weights":[1,1e300,1])",
               "morph.gltf: mesh 0: weights contains 1e+300, beyond float32 range");
  expect_error(R"("translation":[10,0,0])", R"("translation":[10,-4e38,0])",
               "morph.gltf: node 0: translation contains -4e+38, beyond float32 range");
  // The sparse target's accessor with 5 elements for 4 vertices.
  expect_error(R"("componentType":5126,"count":4,"type":"VEC3","sparse")",
               R"("componentType":5126,"count":5,"type":"VEC3","sparse")",
               "morph.gltf: mesh 0 primitive 0 target 1: POSITION accessor 4 has 5 elements, POSITION has 4");
  // 15 weights output values for 2 CUBICSPLINE keys of 3 weights (18 needed).
  expect_error(R"("count":18)", R"("count":15)", "has 15 elements for 2 keys of 3 morph weights");
}

}  // namespace

namespace {

// World positions of primitive 0 at clip 0's time t, morphed (or not) then placed (CPU reference).
std::vector<glm::dvec3> morphed_world(const Asset& a, double t, bool morph) {
  const SkinnedMesh& m = a.meshes[a.primitives[0].mesh_index];
  const std::vector<glm::dmat4> world = cpu::compose(a.skeleton, cpu::sample_clip(a.skeleton, &a.clips[0], t, WrapMode::Clamp));
  std::vector<double> w = cpu::sample_morph_weights(m, &a.clips[0], t);
  if (!morph) w.assign(w.size(), 0.0);
  return cpu::skin_morphed(m, cpu::skinning_matrices(m, world), w, false).positions;
}

// EXT_meshopt_compression + KHR_mesh_quantization targets (gltfpack -c, tests/io/compressed): each
// decoded vertex lies near an original one. Bound: 14-bit positions and 8-bit weights over a
// 346-unit cube (scale 100) give a few 1e-3 (measured 1.5e-3 and 3.5e-3); 0.02 is used, and the
// morph moves vertices by far more than that at these times, so a dropped target fails.
TEST(MorphImport, MeshoptQuantizedTargetsDecodeAsTheOriginal) {
  const Asset original = load_model(model_path("AnimatedMorphCube.glb"));
  const Asset packed = load_model(std::filesystem::path(VKSKIN_COMPRESSED_DIR) / "AnimatedMorphCube_meshopt.glb");
  ASSERT_EQ(packed.meshes.size(), 1u);
  EXPECT_EQ(packed.meshes[0].morph_targets.size(), 2u);
  for (double t : {1.25, 2.5}) {
    SCOPED_TRACE(t);
    const std::vector<glm::dvec3> want = morphed_world(original, t, true), got = morphed_world(packed, t, true);
    const std::vector<glm::dvec3> unmorphed = morphed_world(original, t, false);
    ASSERT_EQ(got.size(), want.size());
    double worst = 0.0, morph_effect = 0.0;
    for (size_t v = 0; v < got.size(); ++v) {
      double nearest = 1e300;
      for (const glm::dvec3& p : want) nearest = std::min(nearest, glm::distance(got[v], p));
      worst = std::max(worst, nearest);
      morph_effect = std::max(morph_effect, glm::distance(want[v], unmorphed[v]));
    }
    EXPECT_LE(worst, 0.02);
    EXPECT_GT(morph_effect, 0.2);
  }
}

}  // namespace
