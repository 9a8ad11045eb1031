// SPDX-License-Identifier: MIT
// glTF import: counts from the files' own JSON, hand-checked poses, bind pose, special cases.
#include "test_util.hpp"

#include "vkskin/cpu/reference.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>

using namespace vkskin;
using namespace vkskin::io;
using namespace vkskin::io::test;

namespace {

std::vector<glm::dmat4> world_at(const Asset& a, const Clip* clip, double t) {
  return cpu::compose(a.skeleton, cpu::sample_clip(a.skeleton, clip, t, WrapMode::Clamp));
}

cpu::SkinnedVertices skin_at(const Asset& a, size_t mesh, const Clip* clip, double t) {
  const auto world = world_at(a, clip, t);
  return cpu::skin_linear_blend(a.meshes[mesh], cpu::skinning_matrices(a.meshes[mesh], world));
}

// Track count and key count over the clip, counted here from the tracks.
size_t keys(const Clip& c) {
  size_t k = 0;
  for (const auto& j : c.joints) k += j.translation.key_count() + j.rotation.key_count() + j.scale.key_count();
  return k;
}
size_t weight_keys(const Clip& c) {
  size_t k = 0;
  for (const auto& j : c.joints) k += j.weights.key_count();
  return k;
}
size_t tracks(const Clip& c) {
  size_t k = 0;
  for (const auto& j : c.joints) k += !j.translation.empty() + !j.rotation.empty() + !j.scale.empty();
  return k;
}

}  // namespace

TEST(Gltf, AllSampleModelsLoad) {
  size_t loaded = 0;
  for (const auto& entry : std::filesystem::directory_iterator(VKSKIN_MODELS_DIR)) {
    const auto ext = entry.path().extension();
    if (ext != ".glb" && ext != ".gltf" && ext != ".bvh") continue;
    SCOPED_TRACE(entry.path().filename().string());
    try {
      const Asset a = load_model(entry.path());
      EXPECT_EQ(a.file_name, entry.path().filename().string());
      EXPECT_LE(a.meshes.size(), a.primitives.size());
      for (const auto& p : a.primitives) EXPECT_LT(p.mesh_index, a.meshes.size());
      EXPECT_EQ(a.joint_of_node.size(), a.skeleton.joint_count());
      // Parent-first order.
      for (size_t j = 0; j < a.skeleton.joint_count(); ++j) EXPECT_LT(a.skeleton.parents[j], int32_t(j));
      // Rest-pose evaluation is finite everywhere.
      for (const auto& m : world_at(a, nullptr, 0.0))
        for (int c = 0; c < 4; ++c)
          for (int r = 0; r < 4; ++r) EXPECT_TRUE(std::isfinite(m[c][r]));
      ++loaded;
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what();
    }
  }
  EXPECT_EQ(loaded, 31u);  // data/models, CesiumManMorph.glb included
}

struct Counts {
  const char* file;
  size_t nodes;
  size_t primitives;
  size_t skin0_joints;
  size_t vertices0;
  uint32_t slots;
  bool normals;
  std::vector<size_t> channels;  // per clip (non-weights channels)
  std::vector<size_t> keys;      // per clip, sum of input counts over channels
};

TEST(Gltf, CountsMatchTheFiles) {
  // Expected values read from each file's JSON with a separate script (accessor counts).
  const std::vector<Counts> cases = {
      {"RiggedSimple.glb", 5, 1, 2, 160, 4, true, {3}, {150}},
      {"RiggedFigure.glb", 22, 1, 19, 370, 4, true, {57}, {114}},
      {"CesiumMan.glb", 22, 1, 19, 3273, 4, true, {57}, {2736}},
      {"Fox.glb", 26, 1, 24, 1728, 4, false, {21, 21, 21}, {1743, 378, 525}},
      {"SimpleSkin.gltf", 3, 1, 2, 10, 4, false, {1}, {12}},
      {"SimpleSkin.glb", 3, 1, 2, 10, 4, false, {1}, {12}},
      {"RecursiveSkeletons.glb", 924, 84, 10, 40, 4, false, {840}, {2520}},
      {"quad_skin.glb", 23, 1, 10, 4, 12, true, {}, {}},
      {"quad_skin_posed.glb", 23, 1, 10, 4, 12, true, {12}, {36}},
      {"Animation_Skin_06.glb", 4, 2, 2, 6, 4, false, {1}, {3}},
      {"Animation_Skin_07.glb", 6, 1, 5, 10, 4, false, {}, {}},
      {"Animation_Skin_08.glb", 6, 1, 4, 12, 4, false, {3}, {9}},
      {"Animation_Skin_09.glb", 5, 1, 4, 13, 4, false, {}, {}},
      // Morph-only (SPEC 14): one influence, the node itself; the weights channel is not a T/R/S track.
      {"AnimatedMorphCube.glb", 1, 1, 1, 24, 1, true, {0}, {0}},
      {"MorphPrimitivesTest.glb", 2, 2, 1, 21, 1, true, {}, {}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file);
    const Asset a = load_model(model_path(c.file));
    EXPECT_EQ(a.node_count(), c.nodes);
    ASSERT_EQ(a.meshes.size(), c.primitives);
    EXPECT_EQ(a.meshes[0].skin_joints.size(), c.skin0_joints);
    EXPECT_EQ(a.meshes[0].vertex_count(), c.vertices0);
    EXPECT_EQ(a.meshes[0].influences_per_vertex, c.slots);
    EXPECT_EQ(!a.meshes[0].normals.empty(), c.normals);
    ASSERT_EQ(a.clips.size(), c.channels.size());
    for (size_t k = 0; k < a.clips.size(); ++k) {
      EXPECT_EQ(tracks(a.clips[k]), c.channels[k]);
      EXPECT_EQ(keys(a.clips[k]), c.keys[k]);
      EXPECT_EQ(a.clips[k].key_count(), c.keys[k] + weight_keys(a.clips[k]));
      // AnimatedMorphCube's one weights channel: 127 keys.
      EXPECT_EQ(weight_keys(a.clips[k]), c.file == std::string("AnimatedMorphCube.glb") ? 127u : 0u);
    }
    EXPECT_TRUE(a.warnings.empty()) << (a.warnings.empty() ? "" : a.warnings[0]);
  }
}

TEST(Gltf, ClipNamesAndDurations) {
  const Asset fox = load_model(model_path("Fox.glb"));
  ASSERT_EQ(fox.clips.size(), 3u);
  EXPECT_EQ(fox.clips[0].name, "Survey");
  EXPECT_EQ(fox.clips[1].name, "Walk");
  EXPECT_EQ(fox.clips[2].name, "Run");
  EXPECT_NEAR(fox.clips[0].duration, 3.417, 1e-3);
  EXPECT_NEAR(fox.clips[1].duration, 0.708, 1e-3);
  EXPECT_NEAR(fox.clips[2].duration, 1.158, 1e-3);
  const Asset cm = load_model(model_path("CesiumMan.glb"));
  EXPECT_NEAR(cm.clips[0].duration, 2.0, 1e-3);
  const Asset rs = load_model(model_path("RiggedSimple.glb"));
  EXPECT_NEAR(rs.clips[0].duration, 2.083, 1e-3);
}

TEST(Gltf, InterpolationTestHasAllNineModes) {
  const Asset a = load_model(model_path("InterpolationTest.glb"));
  EXPECT_EQ(a.node_count(), 12u);
  EXPECT_TRUE(a.meshes.empty());
  ASSERT_EQ(a.clips.size(), 9u);
  const char* names[] = {"Step Scale", "Linear Scale", "CubicSpline Scale", "Step Rotation", "CubicSpline Rotation",
                         "Linear Rotation", "Step Translation", "CubicSpline Translation", "Linear Translation"};
  const Interpolation modes[] = {Interpolation::Step, Interpolation::Linear, Interpolation::CubicSpline,
                                 Interpolation::Step, Interpolation::CubicSpline, Interpolation::Linear,
                                 Interpolation::Step, Interpolation::CubicSpline, Interpolation::Linear};
  for (size_t k = 0; k < 9; ++k) {
    SCOPED_TRACE(names[k]);
    EXPECT_EQ(a.clips[k].name, names[k]);
    ASSERT_EQ(tracks(a.clips[k]), 1u);
    for (const auto& j : a.clips[k].joints) {
      if (!j.scale.empty()) {
        EXPECT_EQ(j.scale.interpolation, modes[k]);
      }
      if (!j.rotation.empty()) {
        EXPECT_EQ(j.rotation.interpolation, modes[k]);
      }
      if (!j.translation.empty()) {
        EXPECT_EQ(j.translation.interpolation, modes[k]);
      }
      // CUBICSPLINE keeps in-tangent, value, out-tangent per key.
      const size_t per_key = modes[k] == Interpolation::CubicSpline ? 3 : 1;
      if (!j.scale.empty()) {
        EXPECT_EQ(j.scale.values.size(), per_key * 5);
      }
      if (!j.rotation.empty()) {
        EXPECT_EQ(j.rotation.values.size(), per_key * 5);
      }
      if (!j.translation.empty()) {
        EXPECT_EQ(j.translation.values.size(), per_key * 5);
      }
    }
  }
}

// SimpleSkin: joint 1 (node 2) sits 1 up from joint 0 and turns about z; at t = 1 s the key is
// (0, 0, 0.707, 0.707) = 90 degrees. Skinned positions worked out by hand.
TEST(Gltf, SimpleSkinHandCheckedPose) {
  for (const char* file : {"SimpleSkin.gltf", "SimpleSkin.glb"}) {
    SCOPED_TRACE(file);
    const Asset a = load_model(model_path(file));
    ASSERT_EQ(a.clips.size(), 1u);
    // Rotation keys are normalized on import (the file's are off unit by 2.3e-4).
    const auto& rot = a.clips[0].joints[size_t(a.joint_of_node[2])].rotation;
    ASSERT_EQ(rot.key_count(), 12u);
    for (const auto& q : rot.values) EXPECT_NEAR(glm::length(q), 1.0f, 1e-6f);
    const auto v = skin_at(a, 0, &a.clips[0], 1.0);
    const double expected[][3] = {{-0.5, 0, 0}, {0.5, 0, 0}, {-1, 0.5, 0}, {-1, 1.5, 0}, {-0.25, 0.75, 0}};
    const size_t index[] = {0, 1, 8, 9, 4};
    for (size_t k = 0; k < 5; ++k) {
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(v.positions[index[k]][c], expected[k][c], 1e-6) << "vertex " << index[k];
    }
    // t = 0.25: halfway to the first key, a rotation of half of 2*atan2(0.383, 0.924) about z.
    const double angle = std::atan2(0.383, 0.924);
    const auto h = skin_at(a, 0, &a.clips[0], 0.25);
    EXPECT_NEAR(h.positions[8].x, -0.5 * std::cos(angle) - 1.0 * std::sin(angle), 1e-5);
    EXPECT_NEAR(h.positions[8].y, 1.0 - 0.5 * std::sin(angle) + 1.0 * std::cos(angle), 1e-5);
  }
}

// At the rest pose, skinning reproduces the mesh placed by its node, for the files whose inverse
// binds match the rest pose. (The Asset-Generator files, RiggedSimple and RecursiveSkeletons are
// deliberately not bound at their rest pose: world(joint) * inverse_bind != node world there, as a
// separate script confirmed from the raw JSON.)
TEST(Gltf, BindPoseReproducesTheMesh) {
  for (const char* file : {"RiggedFigure.glb", "CesiumMan.glb", "Fox.glb", "SimpleSkin.gltf", "SimpleSkin.glb",
                           "quad_skin.glb", "../../tests/io/corpus/good.glb"}) {
    SCOPED_TRACE(file);
    const Asset a = load_model(model_path(file));
    const auto world = world_at(a, nullptr, 0.0);
    for (size_t p = 0; p < a.primitives.size(); ++p) {
      const SkinnedMesh& mesh = a.meshes[a.primitives[p].mesh_index];
      const auto v = cpu::skin_linear_blend(mesh, cpu::skinning_matrices(mesh, world));
      const glm::dmat4 node_world = world[size_t(a.joint_of_node[size_t(a.primitives[p].node)])];
      const double tol = 1e-4 * bbox_diagonal(mesh);
      double worst_node = 0.0;
      for (size_t i = 0; i < mesh.vertex_count(); ++i) {
        const glm::dvec3 placed = glm::dvec3(node_world * glm::dvec4(glm::dvec3(mesh.positions[i]), 1.0));
        worst_node = std::max(worst_node, glm::length(placed - v.positions[i]));
      }
      EXPECT_LT(worst_node, tol) << "primitive " << p;
    }
  }
}

TEST(Gltf, WeightsDequantized) {
  // SkinType 00 (float), 01 (unorm8), 02 (unorm16) hold the same weights.
  const Asset f = load_model(model_path("Animation_SkinType_00.glb"));
  for (const char* file : {"Animation_SkinType_01.glb", "Animation_SkinType_02.glb", "Animation_SkinType_03.glb"}) {
    SCOPED_TRACE(file);
    const Asset q = load_model(model_path(file));
    ASSERT_EQ(q.meshes[0].weights.size(), f.meshes[0].weights.size());
    for (size_t i = 0; i < f.meshes[0].weights.size(); ++i) {
      EXPECT_NEAR(q.meshes[0].weights[i], f.meshes[0].weights[i], 1.0 / 255.0);
      EXPECT_EQ(q.meshes[0].joint_indices[i] * (f.meshes[0].weights[i] > 0),
                f.meshes[0].joint_indices[i] * (f.meshes[0].weights[i] > 0));
    }
    EXPECT_TRUE(q.warnings.empty());
  }
}

TEST(Gltf, JointsOutsideAnySceneAreImported) {
  // Animation_Skin_03: the scene lists only the mesh node; the joints are in no scene.
  const Asset a = load_model(model_path("Animation_Skin_03.glb"));
  EXPECT_EQ(a.node_count(), 3u);
  ASSERT_EQ(a.meshes.size(), 1u);
  EXPECT_EQ(a.meshes[0].skin_joints.size(), 2u);
  for (int32_t j : a.meshes[0].skin_joints) EXPECT_GE(j, 0);
}

TEST(Gltf, MissingInverseBindMatricesAreIdentity) {
  const Asset a = load_model(model_path("Animation_Skin_04.glb"));
  ASSERT_EQ(a.meshes.size(), 1u);
  for (const auto& m : a.meshes[0].inverse_bind) EXPECT_EQ(m, glm::mat4(1.0f));
}

TEST(Gltf, TwoSkinsInOneFile) {
  const Asset a = load_model(model_path("Animation_Skin_06.glb"));
  ASSERT_EQ(a.primitives.size(), 2u);
  EXPECT_EQ(a.primitives[0].node, 0);
  EXPECT_EQ(a.primitives[1].node, 3);
  EXPECT_NE(a.primitives[0].skin, a.primitives[1].skin);
  EXPECT_EQ(a.primitives[1].mesh_index, 1u);
}

TEST(Gltf, SkinnedNodeTransformIsIgnored) {
  // Animation_Skin_02: the skinned node (1) and its parent (0) have transforms; skinning ignores them,
  // so the skin at rest equals the same file without them (Animation_Skin_00).
  const Asset a = load_model(model_path("Animation_Skin_02.glb"));
  const Asset b = load_model(model_path("Animation_Skin_00.glb"));
  const auto va = skin_at(a, 0, nullptr, 0.0);
  const auto vb = skin_at(b, 0, nullptr, 0.0);
  ASSERT_EQ(va.positions.size(), vb.positions.size());
  for (size_t i = 0; i < va.positions.size(); ++i) EXPECT_LT(glm::length(va.positions[i] - vb.positions[i]), 1e-5);
  // The node is still in the hierarchy, with its own transform.
  const auto world = world_at(a, nullptr, 0.0);
  EXPECT_NE(world[size_t(a.joint_of_node[1])], glm::dmat4(1.0));
}

TEST(Gltf, QuadSkinPosedUsesAllTwelveSlots) {
  const Asset a = load_model(model_path("quad_skin_posed.glb"));
  ASSERT_EQ(a.meshes.size(), 1u);
  const auto& m = a.meshes[0];
  EXPECT_EQ(m.influences_per_vertex, 12u);
  size_t beyond_four = 0;
  for (size_t v = 0; v < m.vertex_count(); ++v)
    for (size_t k = 4; k < 12; ++k) beyond_four += m.weights[v * 12 + k] > 0.0f;
  EXPECT_GT(beyond_four, 0u);
  // The extra slots change the posed result: dropping slots 4..11 moves the vertices.
  SkinnedMesh four = m;
  four.influences_per_vertex = 4;
  four.joint_indices.clear();
  four.weights.clear();
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    float sum = 0;
    for (size_t k = 0; k < 4; ++k) sum += m.weights[v * 12 + k];
    for (size_t k = 0; k < 4; ++k) {
      four.joint_indices.push_back(m.joint_indices[v * 12 + k]);
      four.weights.push_back(sum > 0 ? m.weights[v * 12 + k] / sum : (k == 0 ? 1.0f : 0.0f));
    }
  }
  const auto world = world_at(a, &a.clips[0], 0.6);
  const auto full = cpu::skin_linear_blend(m, cpu::skinning_matrices(m, world));
  const auto part = cpu::skin_linear_blend(four, cpu::skinning_matrices(four, world));
  double diff = 0;
  for (size_t v = 0; v < m.vertex_count(); ++v) diff = std::max(diff, glm::length(full.positions[v] - part.positions[v]));
  EXPECT_GT(diff, 1e-3);
  // STEP, LINEAR and CUBICSPLINE tracks all present.
  bool step = false, linear = false, cubic = false;
  for (const auto& j : a.clips[0].joints) {
    for (Interpolation i : {j.translation.interpolation, j.rotation.interpolation, j.scale.interpolation}) (void)i;
    auto note = [&](Interpolation i, bool empty) {
      if (empty) return;
      step |= i == Interpolation::Step;
      linear |= i == Interpolation::Linear;
      cubic |= i == Interpolation::CubicSpline;
    };
    note(j.translation.interpolation, j.translation.empty());
    note(j.rotation.interpolation, j.rotation.empty());
    note(j.scale.interpolation, j.scale.empty());
  }
  EXPECT_TRUE(step && linear && cubic);
}

TEST(Gltf, ChildBeforeParentIsReordered) {
  // RiggedFigure lists a child before its parent; the skeleton comes out parent-first and
  // joint_of_node still finds every node.
  const Asset a = load_model(model_path("RiggedFigure.glb"));
  std::vector<bool> hit(a.skeleton.joint_count(), false);
  for (int32_t j : a.joint_of_node) {
    ASSERT_GE(j, 0);
    ASSERT_LT(size_t(j), hit.size());
    EXPECT_FALSE(hit[size_t(j)]);
    hit[size_t(j)] = true;
  }
}

TEST(Gltf, BrainStemFromSharedFolder) {
  const auto path = std::filesystem::path(VKSKIN_SHARED_DIR) / "models" / "BrainStem.glb";
  if (!std::filesystem::exists(path)) {
    GTEST_SKIP() << "BrainStem.glb (Poser EULA, not copied into the project) not found at " << path;
  }
  const Asset a = load_model(path);
  EXPECT_EQ(a.node_count(), 22u);
  EXPECT_EQ(a.meshes.size(), 59u);
  size_t verts = 0;
  for (const auto& m : a.meshes) verts += m.vertex_count();
  EXPECT_EQ(verts, 34159u);
  ASSERT_EQ(a.clips.size(), 1u);
  EXPECT_EQ(tracks(a.clips[0]), 57u);
  EXPECT_NEAR(a.clips[0].duration, 34.88, 0.01);
  EXPECT_EQ(a.meshes[0].skin_joints.size(), 18u);
}

TEST(Gltf, ExternalBinResolvesNextToTheGltf) {
  const Asset a = load_model(corpus_path("good.gltf"));
  ASSERT_EQ(a.meshes.size(), 1u);
  EXPECT_EQ(a.meshes[0].vertex_count(), 3u);
  // Works from any working directory: the URI is relative to the .gltf, not the cwd.
  const auto old = std::filesystem::current_path();
  std::filesystem::current_path("/");
  EXPECT_NO_THROW((void)load_model(corpus_path("good.gltf")));
  std::filesystem::current_path(old);
}

TEST(Gltf, DataUriAndGlbGiveTheSameAsset) {
  const Asset a = load_model(corpus_path("good.gltf"));
  const Asset b = load_model(corpus_path("data_uri.gltf"));
  const Asset c = load_model(corpus_path("good.glb"));
  for (const Asset* x : {&b, &c}) {
    ASSERT_EQ(x->meshes.size(), 1u);
    EXPECT_EQ(x->meshes[0].positions, a.meshes[0].positions);
    EXPECT_EQ(x->meshes[0].weights, a.meshes[0].weights);
    EXPECT_EQ(x->clips[0].joints[size_t(x->joint_of_node[2])].rotation.values,
              a.clips[0].joints[size_t(a.joint_of_node[2])].rotation.values);
  }
  // The hand-made pose: at t = 1 the tip turns 90 degrees about z; vertex 2 (0, 2, 0) has half
  // weight on each joint: 0.5 * (0, 2, 0) + 0.5 * (-1, 1, 0).
  const auto v = skin_at(a, 0, &a.clips[0], 1.0);
  EXPECT_NEAR(v.positions[2].x, -0.5, 1e-6);
  EXPECT_NEAR(v.positions[2].y, 1.5, 1e-6);
}

// A weights channel on a node without morph targets is dropped with a warning (SPEC 14 files:
// morph_import_test.cpp).
TEST(Gltf, MorphWeightsChannelWithoutTargetsWarns) {
  const Asset a = load_model(corpus_path("morph_weights.gltf"));
  ASSERT_EQ(a.warnings.size(), 1u);
  EXPECT_NE(a.warnings[0].find("morph_weights.gltf: animation 0 channel 1"), std::string::npos) << a.warnings[0];
  EXPECT_NE(a.warnings[0].find("which has no morph targets; ignored"), std::string::npos) << a.warnings[0];
  EXPECT_EQ(tracks(a.clips[0]), 1u);
}

TEST(Gltf, ImagesAreNotLoaded) {
  // The image file does not exist; textures are not needed, so the model still loads.
  const Asset a = load_model(corpus_path("with_image.gltf"));
  EXPECT_EQ(a.meshes.size(), 1u);
}

TEST(Gltf, InMemoryGlb) {
  const auto bytes = read_bytes(corpus_path("good.glb"));
  const Asset a = load_gltf_memory(bytes.data(), bytes.size(), "mem.glb", {}, true);
  EXPECT_EQ(a.file_name, "mem.glb");
  EXPECT_EQ(a.meshes.size(), 1u);
}

namespace {

std::string base64(const std::string& bytes) {
  static const char* const k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const size_t n = std::min<size_t>(3, bytes.size() - i);
    uint32_t v = 0;
    for (size_t j = 0; j < 3; ++j) v = (v << 8) | (j < n ? uint8_t(bytes[i + j]) : 0u);
    for (size_t c = 0; c < 4; ++c) out += c <= n ? k[(v >> (18 - 6 * c)) & 63] : '=';
  }
  return out;
}

// SimpleSkin.gltf with its animation's key times replaced by `times` (12 keys, in a new buffer).
Asset simple_skin_with_times(const std::vector<float>& times) {
  nlohmann::json g = nlohmann::json::parse(std::ifstream(model_path("SimpleSkin.gltf")));
  const std::string bytes(reinterpret_cast<const char*>(times.data()), times.size() * 4);
  g["buffers"].push_back({{"uri", "data:application/gltf-buffer;base64," + base64(bytes)}, {"byteLength", bytes.size()}});
  g["bufferViews"].push_back({{"buffer", g["buffers"].size() - 1}, {"byteLength", bytes.size()}});
  const size_t input = g["animations"][0]["samplers"][0]["input"];
  g["accessors"][input] = {{"bufferView", g["bufferViews"].size() - 1}, {"componentType", 5126}, {"count", times.size()}, {"type", "SCALAR"}};
  const std::string text = g.dump();
  return load_gltf_memory(reinterpret_cast<const uint8_t*>(text.data()), text.size(), "keys.gltf", {}, false);
}

}  // namespace

// SPEC 2 (issue 20, class 9; three.js's LittlestTokyo has one): two equal consecutive key times
// are a step, the later key holding from that time on, with one warning; decreasing times stay an
// error.
TEST(Gltf, EqualConsecutiveKeyTimesAreAStep) {
  std::vector<float> times = {0.0f, 0.5f, 0.5f, 1.5f, 2.0f, 2.5f, 3.0f, 3.5f, 4.0f, 4.5f, 5.0f, 5.5f};
  const Asset a = simple_skin_with_times(times);
  ASSERT_EQ(a.warnings.size(), 1u);
  EXPECT_NE(a.warnings[0].find("animation 0 sampler 0"), std::string::npos) << a.warnings[0];
  EXPECT_NE(a.warnings[0].find("played as a step"), std::string::npos) << a.warnings[0];
  const size_t joint = size_t(a.joint_of_node[2]);
  const Track<glm::quat>& track = a.clips[0].joints[joint].rotation;
  ASSERT_EQ(track.key_count(), 12u);
  const auto key = [&](size_t k) { return glm::dquat(track.values[k]); };
  const auto rotation_at = [&](double t) { return cpu::sample_clip(a.skeleton, &a.clips[0], t, WrapMode::Clamp).rotation[joint]; };
  // Keys are float (normalized in double, rounded once): equal rotations within 1e-6.
  const auto near = [](const glm::dquat& x, const glm::dquat& y) {
    return std::abs(std::abs(glm::dot(glm::normalize(x), glm::normalize(y))) - 1.0) < 1e-6;
  };
  EXPECT_TRUE(near(rotation_at(0.5), key(2)));  // the later key holds at the repeated time
  EXPECT_TRUE(near(rotation_at(1.0), glm::slerp(key(2), key(3), 0.5)));
  EXPECT_TRUE(near(rotation_at(0.25), glm::slerp(key(0), key(1), 0.5)));
  EXPECT_FALSE(near(key(1), key(2)));  // a real step in this clip
  EXPECT_DOUBLE_EQ(a.clips[0].duration, 5.5);

  times[2] = 0.4f;
  try {
    (void)simple_skin_with_times(times);
    ADD_FAILURE() << "decreasing key times were accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("decreases"), std::string::npos) << e.what();
  }
}
