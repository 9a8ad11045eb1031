// SPDX-License-Identifier: MIT
// Morph targets on the GPU (SPEC 14, docs/morph.md): skin.comp's MORPH pipelines against the CPU
// reference (cpu::skin_morphed, double) within SPEC 6 tolerances, on hand-built meshes: one target
// at weight 0.5, two targets summing, a sparse target touching 3 vertices, instances whose weights
// are all 0 (the unmorphed pipelines, bit for bit the mesh without targets), 64 targets on few
// vertices with per-instance weights (two chunk rows, culled and redone frames), the streamed
// weight windows over three chunk rows, and the errors.
#include "vkskin/cpu/morph.hpp"
#include "vkskin/cpu/reference.hpp"
#include "gpu/records.hpp"
#include "vkskin/model/error.hpp"
#include "test_util.hpp"

#include <cmath>
#include <cstring>

namespace vkskin::test {
namespace {

using gpu::Instance;

// A dense target moving every vertex (position, normal and tangent deltas where the mesh has them).
MorphTarget dense_target(Random& rng, const SkinnedMesh& mesh, float size) {
  MorphTarget t;
  for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
    t.vertices.push_back(v);
    t.positions.push_back(rng.vec3(-size, size));
    if (!mesh.normals.empty()) t.normals.push_back(rng.vec3(-0.3, 0.3));
    if (!mesh.tangents.empty()) t.tangents.push_back(rng.vec3(-0.3, 0.3));
  }
  return t;
}

// A target moving the given vertices (ascending).
MorphTarget sparse_target(Random& rng, const SkinnedMesh& mesh, std::vector<uint32_t> vertices) {
  MorphTarget t;
  t.vertices = std::move(vertices);
  for (size_t e = 0; e < t.vertices.size(); ++e) {
    t.positions.push_back(rng.vec3(-0.5, 0.5));
    if (!mesh.normals.empty()) t.normals.push_back(rng.vec3(-0.3, 0.3));
    if (!mesh.tangents.empty()) t.tangents.push_back(rng.vec3(-0.3, 0.3));
  }
  return t;
}

class Morph : public GpuTest {
 protected:
  void SetUp() override {
    GpuTest::SetUp();
    rng = std::make_unique<Random>(1914);
    skeleton = random_skeleton(*rng, 12, 4, 1);
    clip = random_clip(*rng, skeleton);
  }

  // The batch's instances i (all of mesh `mesh`, caller order) against the CPU reference with
  // `weights[i]`, SPEC 6 tolerances; returns the largest position change the morph made.
  void expect_matches_cpu(const SkinnedMesh& mesh, std::span<const Instance> batch,
                          const std::vector<std::vector<double>>& weights, bool dual_quaternion = false) {
    const double diag = bbox_diagonal(mesh);
    for (uint32_t i = 0; i < batch.size(); ++i) {
      SCOPED_TRACE("instance " + std::to_string(i));
      const double t = gpu::clip_local_time(batch[i], clip.duration);
      const cpu::LocalPose pose = cpu::sample_clip(skeleton, &clip, t, WrapMode::Clamp);
      const std::vector<glm::dmat4> world = cpu::compose(skeleton, pose, glm::dmat4(batch[i].world));
      const cpu::SkinnedVertices want = cpu::skin_morphed(mesh, cpu::skinning_matrices(mesh, world), weights[i], dual_quaternion);
      const gpu::SkinnedOutput got = evaluator->skinned_vertices(i);
      ASSERT_EQ(got.positions.size(), mesh.vertex_count());
      for (size_t v = 0; v < mesh.vertex_count(); ++v) {
        const double limit = 2e-5 * diag + 4e-7 * glm::length(want.positions[v]);
        for (int a = 0; a < 3; ++a) {
          ASSERT_LE(std::abs(double(got.positions[v][a]) - want.positions[v][a]), limit) << "vertex " << v;
          if (!want.normals.empty()) {
            ASSERT_NEAR(got.normals[v][a], want.normals[v][a], 1e-4) << "normal " << v;
          }
          if (!want.tangents.empty()) {
            ASSERT_NEAR(got.tangents[v][a], want.tangents[v][a], 1e-4) << "tangent " << v;
          }
        }
        if (!want.tangents.empty()) {
          ASSERT_EQ(got.tangents[v].w, mesh.tangents[v].w);
        }
      }
    }
  }

  std::vector<Instance> batch_of(SkeletonId sid, ClipId cid, MeshId mid, size_t count) const {
    std::vector<Instance> batch(count);
    for (uint32_t i = 0; i < count; ++i) {
      batch[i].skeleton = sid, batch[i].clip = cid, batch[i].mesh = mid;
      batch[i].time = 0.037f * float(i + 1);
      batch[i].world = glm::translate(glm::mat4(1.0f), glm::vec3(1.5f * float(i), 0.0f, -2.0f));
    }
    return batch;
  }

  std::unique_ptr<Random> rng;
  Skeleton skeleton;
  Clip clip;
};

double largest_change(const gpu::SkinnedOutput& a, const gpu::SkinnedOutput& b) {
  double d = 0.0;
  for (size_t v = 0; v < a.positions.size(); ++v) d = std::max(d, double(glm::length(a.positions[v] - b.positions[v])));
  return d;
}

// Every instance's skinned output of the evaluator's last frame equals `first`, bit for bit.
void expect_same_bits(const gpu::Evaluator& ev, const std::vector<gpu::SkinnedOutput>& first) {
  for (uint32_t i = 0; i < first.size(); ++i) {
    const gpu::SkinnedOutput again = ev.skinned_vertices(i);
    ASSERT_EQ(again.positions.size(), first[i].positions.size()) << "instance " << i;
    EXPECT_EQ(0, std::memcmp(again.positions.data(), first[i].positions.data(), 12 * again.positions.size())) << i;
    EXPECT_EQ(0, std::memcmp(again.normals.data(), first[i].normals.data(), 12 * again.normals.size())) << i;
  }
}

TEST_F(Morph, OneTargetAtHalfWeightAndTwoTargetsSumming) {
  gpu::Evaluator& ev = make_evaluator();
  SkinnedMesh mesh = random_mesh(*rng, skeleton, 200, 4, true, true);
  mesh.morph_targets = {dense_target(*rng, mesh, 0.4f), dense_target(*rng, mesh, 0.4f)};
  mesh.morph_weights = {0.0f, 0.0f};
  const SkeletonId sid = ev.add_skeleton(skeleton);
  const ClipId cid = ev.add_clip(sid, clip);
  const MeshId mid = ev.add_mesh(sid, mesh);
  const std::vector<Instance> rest = batch_of(sid, cid, mid, 1);
  ASSERT_TRUE(ev.evaluate(rest, {}).ok());
  const gpu::SkinnedOutput unmorphed = ev.skinned_vertices(0);

  for (const std::vector<float>& w : {std::vector<float>{0.5f, 0.0f}, std::vector<float>{0.3f, 0.7f}}) {
    SCOPED_TRACE("weights " + std::to_string(w[0]) + " " + std::to_string(w[1]));
    std::vector<Instance> batch = rest;
    batch[0].morph_first = 0;
    gpu::FrameOptions fo;
    fo.morph_weights = w;
    for (auto method : {gpu::SkinningMethod::LinearBlend, gpu::SkinningMethod::DualQuaternion}) {
      fo.skinning = method;
      const gpu::Status st = ev.evaluate(batch, fo);
      ASSERT_TRUE(st.ok()) << gpu::describe(st);
      expect_matches_cpu(mesh, batch, {{double(w[0]), double(w[1])}}, method == gpu::SkinningMethod::DualQuaternion);
    }
    fo.skinning = gpu::SkinningMethod::LinearBlend;
    ASSERT_TRUE(ev.evaluate(batch, fo).ok());
    EXPECT_GT(largest_change(ev.skinned_vertices(0), unmorphed), 0.05) << "the morph moved the vertices";
  }
}

// A resident batch (scenes) morphs every instance of a mesh with targets and takes new weights
// between frames (set_resident_morph_weights): zero weights at prepare time, then two frames of
// other weights (instance 1 zero again in the second), each against the CPU reference; the
// defaults' instance keeps the mesh's; a wrong size or a NaN is refused and changes nothing.
TEST_F(Morph, ResidentBatchTakesNewWeightsBetweenFrames) {
  gpu::Evaluator& ev = make_evaluator();
  SkinnedMesh mesh = random_mesh(*rng, skeleton, 150, 4, true, true);
  mesh.morph_targets = {dense_target(*rng, mesh, 0.4f), sparse_target(*rng, mesh, {1, 20, 77, 149})};
  mesh.morph_weights = {0.25f, 0.5f};
  const SkeletonId sid = ev.add_skeleton(skeleton);
  const ClipId cid = ev.add_clip(sid, clip);
  const MeshId mid = ev.add_mesh(sid, mesh);
  std::vector<Instance> batch = batch_of(sid, cid, mid, 3);
  batch[0].morph_first = 0;
  batch[1].morph_first = 2;  // batch[2] keeps kDefaultMorphWeights
  std::vector<float> weights(4, 0.0f);
  gpu::FrameOptions fo;
  fo.morph_weights = weights;
  ASSERT_TRUE(ev.prepare_resident(batch, {}, fo).ok());
  ASSERT_TRUE(ev.evaluate_resident().ok());
  expect_matches_cpu(mesh, batch, {{0.0, 0.0}, {0.0, 0.0}, {0.25, 0.5}});
  for (const std::vector<float>& w : {std::vector<float>{0.7f, -0.3f, 0.4f, 1.0f}, std::vector<float>{0.1f, 0.9f, 0.0f, 0.0f}}) {
    ASSERT_TRUE(ev.set_resident_morph_weights(w).ok());
    ASSERT_TRUE(ev.evaluate_resident().ok());
    expect_matches_cpu(mesh, batch, {{w[0], w[1]}, {w[2], w[3]}, {0.25, 0.5}});
  }
  const std::vector<float> last = {0.1f, 0.9f, 0.0f, 0.0f};
  const std::vector<float> short_list = {0.5f, 0.5f, 0.5f};
  std::vector<float> with_nan = {0.5f, 0.5f, 0.5f, 0.5f};
  with_nan[3] = std::nanf("");
  EXPECT_EQ(ev.set_resident_morph_weights(short_list).code, gpu::StatusCode::BadMorphWeights);
  EXPECT_EQ(ev.set_resident_morph_weights(with_nan).code, gpu::StatusCode::BadMorphWeights);
  ASSERT_TRUE(ev.evaluate_resident().ok());
  expect_matches_cpu(mesh, batch, {{last[0], last[1]}, {last[2], last[3]}, {0.25, 0.5}});
  // evaluate() ends the resident batch.
  ASSERT_TRUE(ev.evaluate(batch, fo).ok());
  EXPECT_EQ(ev.set_resident_morph_weights(weights).code, gpu::StatusCode::NoResidentBatch);
}

TEST_F(Morph, SparseTargetMovesOnlyItsThreeVertices) {
  gpu::Evaluator& ev = make_evaluator();
  SkinnedMesh mesh = random_mesh(*rng, skeleton, 300, 4, true, false);
  mesh.morph_targets = {sparse_target(*rng, mesh, {3, 150, 299})};
  mesh.morph_weights = {0.8f};  // the mesh's default, used without morph_first
  const SkeletonId sid = ev.add_skeleton(skeleton);
  const ClipId cid = ev.add_clip(sid, clip);
  const MeshId mid = ev.add_mesh(sid, mesh);
  SkinnedMesh plain = mesh;
  plain.morph_targets.clear();
  plain.morph_weights.clear();
  const MeshId plain_id = ev.add_mesh(sid, plain);
  std::vector<Instance> batch = batch_of(sid, cid, mid, 2);
  batch[1].mesh = plain_id;
  batch[1].time = batch[0].time;
  batch[1].world = batch[0].world;
  ASSERT_TRUE(ev.evaluate(batch, {}).ok());
  expect_matches_cpu(mesh, std::span(batch).first(1), {{double(0.8f)}});
  const gpu::SkinnedOutput morphed = ev.skinned_vertices(0), unmorphed = ev.skinned_vertices(1);
  for (uint32_t v = 0; v < mesh.vertex_count(); ++v) {
    const bool moved = v == 3 || v == 150 || v == 299;
    const bool same = std::memcmp(&morphed.positions[v], &unmorphed.positions[v], 12) == 0;
    EXPECT_EQ(same, !moved) << "vertex " << v;
  }
}

// Per-instance morph weights weight(i, k) of `targets` targets, called in instance then target
// order: sets each instance's morph_first; the flat list for FrameOptions::morph_weights and each
// instance's weights for the CPU reference.
struct InstanceWeights {
  std::vector<float> flat;
  std::vector<std::vector<double>> per_instance;
};
template <class Weight>
InstanceWeights set_instance_weights(std::vector<Instance>& batch, uint32_t targets, Weight&& weight) {
  InstanceWeights out;
  out.per_instance.resize(batch.size());
  for (uint32_t i = 0; i < batch.size(); ++i) {
    batch[i].morph_first = uint32_t(out.flat.size());
    for (uint32_t k = 0; k < targets; ++k) {
      const float w = weight(i, k);
      out.flat.push_back(w);
      out.per_instance[i].push_back(w);
    }
  }
  return out;
}

TEST_F(Morph, AllZeroWeightsSkinAsTheMeshWithoutTargets) {
  gpu::Evaluator& ev = make_evaluator();
  SkinnedMesh mesh = random_mesh(*rng, skeleton, 150, 8, true, true);
  mesh.morph_targets = {dense_target(*rng, mesh, 0.3f), sparse_target(*rng, mesh, {0, 1, 2})};
  mesh.morph_weights = {0.0f, 0.0f};
  SkinnedMesh plain = mesh;
  plain.morph_targets.clear();
  plain.morph_weights.clear();
  const SkeletonId sid = ev.add_skeleton(skeleton);
  const ClipId cid = ev.add_clip(sid, clip);
  const MeshId mid = ev.add_mesh(sid, mesh), plain_id = ev.add_mesh(sid, plain);
  // 20 instances alternating zero and non-zero weights, so that sorting splits them into chunks
  // with and without MORPH; then the plain mesh at the same poses.
  std::vector<Instance> batch = batch_of(sid, cid, mid, 20);
  const auto [weights, expected] = set_instance_weights(batch, 2, [](uint32_t i, uint32_t k) {
    return i % 2 == 0 ? 0.0f : (k == 0 ? 0.1f * float(i % 7) : -0.5f);
  });
  std::vector<Instance> plain_batch = batch;
  for (Instance& x : plain_batch) x.mesh = plain_id;
  batch.insert(batch.end(), plain_batch.begin(), plain_batch.end());
  gpu::FrameOptions fo;
  fo.morph_weights = weights;
  ASSERT_TRUE(ev.evaluate(batch, fo).ok());
  expect_matches_cpu(mesh, std::span(batch).first(20), expected);
  for (uint32_t i = 0; i < 20; i += 2) {
    const gpu::SkinnedOutput a = ev.skinned_vertices(i), b = ev.skinned_vertices(20 + i);
    EXPECT_EQ(0, std::memcmp(a.positions.data(), b.positions.data(), 12 * a.positions.size())) << "instance " << i;
    EXPECT_EQ(0, std::memcmp(a.normals.data(), b.normals.data(), 12 * a.normals.size())) << "instance " << i;
    EXPECT_EQ(0, std::memcmp(a.tangents.data(), b.tangents.data(), 16 * a.tangents.size())) << "instance " << i;
  }
}

// 64 targets, each moving a random third of 12 vertices, weights differing per instance over two
// chunk rows (16 + 5 instances); the culled and the redone frame give the same bits.
TEST_F(Morph, SixtyFourTargetsOnFewVerticesPerInstanceWeights) {
  gpu::Evaluator& ev = make_evaluator();
  SkinnedMesh mesh = random_mesh(*rng, skeleton, 12, 4, true, false);
  for (int k = 0; k < 64; ++k) {
    std::vector<uint32_t> vertices;
    for (uint32_t v = 0; v < 12; ++v) {
      if (rng->chance(0.33)) vertices.push_back(v);
    }
    mesh.morph_targets.push_back(sparse_target(*rng, mesh, vertices));
  }
  mesh.morph_weights.assign(64, 0.0f);
  const SkeletonId sid = ev.add_skeleton(skeleton);
  const ClipId cid = ev.add_clip(sid, clip);
  const MeshId mid = ev.add_mesh(sid, mesh);
  std::vector<Instance> batch = batch_of(sid, cid, mid, 21);
  const auto [weights, expected] = set_instance_weights(batch, 64, [&](uint32_t, uint32_t) {
    return rng->chance(0.25) ? float(rng->uniform(-1.0, 1.0)) : 0.0f;
  });
  gpu::FrameOptions fo;
  fo.morph_weights = weights;
  ASSERT_TRUE(ev.evaluate(batch, fo).ok());
  expect_matches_cpu(mesh, batch, expected);
  std::vector<gpu::SkinnedOutput> first;
  for (uint32_t i = 0; i < batch.size(); ++i) first.push_back(ev.skinned_vertices(i));
  // A frustum holding everything: the culled pipelines with their segments' weights.
  gpu::FrameOptions culled = fo;
  culled.cull = true;
  culled.frustum = cpu::make_frustum({{15, 5, 80}, {15, 0, -2}, 90.0, 1.0, 0.1, 1000.0});
  gpu::FrameOptions redo = fo;
  redo.redo_all_vertices = true;
  for (const gpu::FrameOptions* o : {&culled, &redo}) {
    ASSERT_TRUE(ev.evaluate(batch, *o).ok());
    EXPECT_EQ(ev.timings().visible_instances, batch.size());
    expect_same_bits(ev, first);
  }
  EXPECT_EQ(ev.timings().redone_rows, 2 * mesh.vertex_count());
}

// The streamed weight windows of an unculled first dispatch (docs/morph.md): vertex v < 39 is
// moved by v % 9 of 10 targets (0..8 entries, so every pair of cached slots takes its windows),
// vertex 39 by all 10 (beyond the 8 cached: its rows go to the second dispatch); 37 instances
// with weights differing per (instance, target) in 3 chunk rows (16, 16, 5: windows reaching past
// a chunk's end). Against the CPU reference; the culled frame (one gather per entry and rank)
// gives the same bits; only vertex 39's 3 rows are redone.
TEST_F(Morph, StreamedWeightWindowsOverThreeChunkRows) {
  gpu::Evaluator& ev = make_evaluator();
  SkinnedMesh mesh = random_mesh(*rng, skeleton, 40, 4, true, false);
  for (uint32_t k = 0; k < 10; ++k) {
    std::vector<uint32_t> vertices;
    for (uint32_t v = 0; v < 40; ++v) {
      if (v == 39 || (7 * v + k) % 10 < v % 9) vertices.push_back(v);
    }
    mesh.morph_targets.push_back(sparse_target(*rng, mesh, vertices));
  }
  mesh.morph_weights.assign(10, 0.0f);
  const SkeletonId sid = ev.add_skeleton(skeleton);
  const ClipId cid = ev.add_clip(sid, clip);
  const MeshId mid = ev.add_mesh(sid, mesh);
  std::vector<Instance> batch = batch_of(sid, cid, mid, 37);
  const auto [weights, expected] = set_instance_weights(batch, 10, [&](uint32_t, uint32_t) { return float(rng->uniform(-1.0, 1.0)); });
  gpu::FrameOptions fo;
  fo.morph_weights = weights;
  ASSERT_TRUE(ev.evaluate(batch, fo).ok());
  expect_matches_cpu(mesh, batch, expected);
  EXPECT_EQ(ev.timings().redone_rows, 3u);
  std::vector<gpu::SkinnedOutput> first;
  for (uint32_t i = 0; i < batch.size(); ++i) first.push_back(ev.skinned_vertices(i));
  gpu::FrameOptions culled = fo;
  culled.cull = true;
  culled.frustum = cpu::make_frustum({{27, 5, 80}, {27, 0, -2}, 90.0, 1.0, 0.1, 1000.0});
  ASSERT_TRUE(ev.evaluate(batch, culled).ok());
  EXPECT_EQ(ev.timings().visible_instances, batch.size());
  expect_same_bits(ev, first);
}

TEST_F(Morph, BadWeightsAndTooManyTargetsPerVertexAreErrors) {
  gpu::Evaluator& ev = make_evaluator();
  SkinnedMesh mesh = random_mesh(*rng, skeleton, 10, 4, true, false);
  mesh.morph_targets = {sparse_target(*rng, mesh, {1, 2}), sparse_target(*rng, mesh, {2})};
  mesh.morph_weights = {0.0f, 0.0f};
  const SkeletonId sid = ev.add_skeleton(skeleton);
  const ClipId cid = ev.add_clip(sid, clip);
  const MeshId mid = ev.add_mesh(sid, mesh);
  std::vector<Instance> batch = batch_of(sid, cid, mid, 1);
  const std::vector<float> weights = {0.5f, std::nanf("")};
  gpu::FrameOptions fo;
  fo.morph_weights = std::span(weights).first(1);
  batch[0].morph_first = 0;  // 2 targets, 1 weight given
  EXPECT_EQ(ev.evaluate(batch, fo).code, gpu::StatusCode::BadMorphWeights);
  fo.morph_weights = weights;
  EXPECT_EQ(ev.evaluate(batch, fo).code, gpu::StatusCode::BadMorphWeights);  // NaN
  batch[0].morph_first = 3;
  EXPECT_EQ(ev.evaluate(batch, fo).code, gpu::StatusCode::BadMorphWeights);

  // One vertex moved by more targets than the entry loop may run (gallivm's loop limit).
  SkinnedMesh crowded = random_mesh(*rng, skeleton, 4, 4, true, false);
  for (uint32_t k = 0; k <= gpu::kMaxMorphEntries; ++k) crowded.morph_targets.push_back(sparse_target(*rng, crowded, {2}));
  crowded.morph_weights.assign(crowded.morph_targets.size(), 0.0f);
  try {
    ev.add_mesh(sid, crowded);
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Limit);
    EXPECT_NE(std::string(e.what()).find("vertex 2"), std::string::npos) << e.what();
  }
  crowded.morph_targets.pop_back();
  crowded.morph_weights.pop_back();
  EXPECT_NO_THROW(ev.add_mesh(sid, crowded));  // exactly kMaxMorphEntries
}

}  // namespace
}  // namespace vkskin::test
