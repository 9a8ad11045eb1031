// SPDX-License-Identifier: MIT
// The GPU frame planner (src/gpu/frame_plan.hpp) on packed assets, without a device: pass splits,
// placements, skinning chunks and runs, loop-budget dispatch blocks (docs/limits.md, "Loop bound") and the
// batch checks evaluate() reports.
#include "gpu/asset_packing.hpp"
#include "gpu/frame_plan.hpp"
#include "plan_fixtures.hpp"
#include "vkskin/model/w1.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <string>
#include <vector>

namespace vkskin::gpu {
namespace {

using testing_fixtures::keyed_clip;
using testing_fixtures::NoDevice;

Skeleton chain(uint32_t joints) {
  Skeleton s;
  for (uint32_t j = 0; j < joints; ++j) {
    s.names.push_back("j" + std::to_string(j));
    s.parents.push_back(int32_t(j) - 1);
    Transform t;
    t.translation = glm::vec3(0.0f, 0.125f, 0.0f);
    s.rest.push_back(t);
  }
  return s;
}

Skeleton fan(uint32_t joints) {
  Skeleton s = chain(joints);
  for (uint32_t j = 1; j < joints; ++j) s.parents[j] = 0;
  return s;
}

// Every vertex on skin joint 0, `influences` slots per vertex.
SkinnedMesh mesh(uint32_t vertices, uint32_t skin_joints, uint32_t influences = 4) {
  SkinnedMesh m;
  m.name = "mesh";
  m.positions.assign(vertices, glm::vec3(0.0f));
  m.influences_per_vertex = influences;
  for (uint32_t v = 0; v < vertices; ++v) {
    for (uint32_t i = 0; i < influences; ++i) {
      m.joint_indices.push_back(0);
      m.weights.push_back(i == 0 ? 1.0f : 0.0f);
    }
  }
  for (uint32_t k = 0; k < skin_joints; ++k) m.skin_joints.push_back(int32_t(k));
  m.inverse_bind.assign(skin_joints, glm::mat4(1.0f));
  return m;
}

PlanLimits lavapipe_like(ComposeScheme compose = ComposeScheme::InstancePerLane) {
  PlanLimits l;
  l.max_range = uint64_t(1) << 27;  // lavapipe's maxStorageBufferRange
  l.align = 16;
  l.max_texel_elements = uint64_t(1) << 27;
  l.heap_bytes = uint64_t(1) << 34;
  l.workgroup_size = 64;
  l.compose = compose;
  return l;
}

class FramePlanTest : public ::testing::Test {
 protected:
  NoDevice sink;
  PackedAssets assets;
  FramePlan plan;

  MeshId add_mesh(SkeletonId skeleton, const SkinnedMesh& m) {
    const MeshId id{assets.add_mesh(assets.prepare_mesh(skeleton.value, m), sink)};
    plan.set_mesh_count(assets.meshes.size());
    return id;
  }
  PlanStatus run(const PlanLimits& limits, const std::vector<Instance>& in, FrameOptions fo = {}) {
    return plan.plan(limits, assets, in, fo, 0);
  }
};

TEST_F(FramePlanTest, LoopBudgetBlocksOfTheReadmeTable) {
  const SkeletonId s{assets.add_skeleton(chain(100), sink)};
  const Character w1 = make_w1_character();
  const SkeletonId ws{assets.add_skeleton(w1.skeleton, sink)};
  const ClipId wc{assets.add_clip(ws.value, w1.clip, sink)};
  ASSERT_EQ(w1.clip.joints.front().rotation.times.size(), 61u);
  const ClipId kc{assets.add_clip(s.value, keyed_clip(assets.skeletons[s.value], 512), sink)};

  // Rest pose: 3,072 joints per pose dispatch.
  ASSERT_TRUE(run(lavapipe_like(), {Instance{s}}).ok());
  ASSERT_EQ(plan.passes.size(), 1u);
  EXPECT_EQ(sample_block(ComposeScheme::InstancePerLane, plan.passes[0]), 3072u);

  // W1's 61 keys: 1,003.
  Instance w;
  w.skeleton = ws;
  w.clip = wc;
  ASSERT_TRUE(run(lavapipe_like(), {w}).ok());
  EXPECT_EQ(sample_block(ComposeScheme::InstancePerLane, plan.passes[0]), 1003u);
  // W1 needs one block for its joints.
  EXPECT_LE(plan.passes[0].max_joints, 1003u);

  // 512 non-uniform keys on every track: 847; a pass takes the costliest instance's block.
  Instance k;
  k.skeleton = s;
  k.clip = kc;
  ASSERT_TRUE(run(lavapipe_like(), {Instance{s}, k, w}).ok());
  EXPECT_EQ(sample_block(ComposeScheme::InstancePerLane, plan.passes[0]), 847u);
  // The separate sample kernel does not compose: no overhead for the composition loop.
  EXPECT_EQ(sample_block(ComposeScheme::InstancePerLaneTwoPass, plan.passes[0]), kLoopBudget / (8 + 42));

  EXPECT_EQ(compose_block(), 6144u);
  EXPECT_EQ(skin_matrix_block(SkinningMethod::LinearBlend), 6144u);
  EXPECT_EQ(skin_matrix_block(SkinningMethod::DualQuaternion), kLoopBudget / (8 + 21 + 12));  // 1198
}

TEST_F(FramePlanTest, LevelBlocksOfTheWorkgroupScheme) {
  const SkeletonId c{assets.add_skeleton(chain(300), sink)};  // 300 levels of one joint
  const SkeletonId f{assets.add_skeleton(fan(6401), sink)};   // 2 levels, 6,400 joints wide
  ASSERT_TRUE(run(lavapipe_like(ComposeScheme::WorkgroupPerInstance), {Instance{c}}).ok());
  EXPECT_EQ(plan.passes[0].max_levels, 300u);
  EXPECT_EQ(level_block(plan.passes[0]), kLoopBudget / (8 + 1));
  ASSERT_TRUE(run(lavapipe_like(ComposeScheme::WorkgroupPerInstance), {Instance{c}, Instance{f}}).ok());
  EXPECT_EQ(level_block(plan.passes[0]), kLoopBudget / (8 + 100));  // ceil(6400 / 64) per level
}

TEST_F(FramePlanTest, PassesSplitAtMaxBindingBytes) {
  const SkeletonId s{assets.add_skeleton(chain(10), sink)};  // 640 bytes of world matrices
  PlanLimits l = lavapipe_like();
  l.align = 256;                  // each instance's matrices take 768 bytes
  l.max_range = 3 * 768;          // three instances per binding
  std::vector<Instance> in(10, Instance{s});
  ASSERT_TRUE(run(l, in).ok());
  ASSERT_EQ(plan.passes.size(), 4u);
  const uint32_t firsts[4] = {0, 3, 6, 9}, counts[4] = {3, 3, 3, 1};
  for (uint32_t p = 0; p < 4; ++p) {
    EXPECT_EQ(plan.passes[p].first, firsts[p]);
    EXPECT_EQ(plan.passes[p].count, counts[p]);
    EXPECT_EQ(plan.passes[p].base[kWorld], 768ull * firsts[p]);
    EXPECT_EQ(plan.passes[p].end[kWorld], 768ull * (firsts[p] + counts[p]));
    EXPECT_LE(plan.passes[p].end[kWorld] - plan.passes[p].base[kWorld], l.max_range);
  }
  for (uint32_t i = 0; i < 10; ++i) {
    EXPECT_EQ(plan.placements[i].offset[kWorld], 768ull * i);
    EXPECT_EQ(plan.placements[i].size[kWorld], 768u);
    EXPECT_EQ(plan.placements[i].size[kLocals], 0u);  // the fused kernel keeps locals in registers
  }
  EXPECT_EQ(plan.totals[kWorld], 7680u);

  // The two-pass scheme also places local poses (48 bytes a joint, 512 aligned): still 3 a pass.
  ASSERT_TRUE(run(PlanLimits{l.max_range, l.align, l.max_texel_elements, l.heap_bytes, 64,
                             ComposeScheme::InstancePerLaneTwoPass},
                  in).ok());
  EXPECT_EQ(plan.passes.size(), 4u);
  EXPECT_EQ(plan.totals[kLocals], 5120u);

  // One binding for all: one pass.
  l.max_range = 7680;
  ASSERT_TRUE(run(l, in).ok());
  EXPECT_EQ(plan.passes.size(), 1u);
}

TEST_F(FramePlanTest, BatchTooLarge) {
  const SkeletonId s{assets.add_skeleton(chain(10), sink)};
  PlanLimits l = lavapipe_like();
  l.align = 256;
  l.max_range = 512;  // below one instance's 768 bytes
  PlanStatus st = run(l, {Instance{s}, Instance{s}});
  EXPECT_EQ(st.code, StatusCode::BatchTooLarge);
  EXPECT_EQ(st.instance, 0u);
  // One instance a pass: kMaxPasses passes fit (one descriptor set each), one more does not.
  l.max_range = 768;
  EXPECT_TRUE(run(l, std::vector<Instance>(kMaxPasses, Instance{s})).ok());
  EXPECT_EQ(plan.passes.size(), kMaxPasses);
  st = run(l, std::vector<Instance>(kMaxPasses + 1, Instance{s}));
  EXPECT_EQ(st.code, StatusCode::BatchTooLarge);
  EXPECT_EQ(st.instance, kMaxPasses);
  // Frame buffers read back as texels are bounded by maxTexelBufferElements.
  l = lavapipe_like();
  l.max_texel_elements = 100;  // 10 joints x 4 texels x 3 instances = 120
  EXPECT_EQ(run(l, std::vector<Instance>(3, Instance{s})).code, StatusCode::BatchTooLarge);
}

TEST_F(FramePlanTest, OutOfDeviceMemoryComesFirst) {
  const SkeletonId s{assets.add_skeleton(chain(10), sink)};
  PlanLimits l = lavapipe_like();
  l.heap_bytes = 10 * 640 - 1;
  l.max_texel_elements = 1;  // would be BatchTooLarge too
  const PlanStatus st = plan.plan(l, assets, std::vector<Instance>(10, Instance{s}), {}, 0);
  EXPECT_EQ(st.code, StatusCode::OutOfDeviceMemory);
  EXPECT_FALSE(st.out_of_host_memory);
  l.heap_bytes = 10 * 640 + 1000;
  EXPECT_EQ(plan.plan(l, assets, std::vector<Instance>(10, Instance{s}), {}, 1001).code, StatusCode::OutOfDeviceMemory);
}

TEST_F(FramePlanTest, BatchChecksNameTheInstance) {
  const SkeletonId a{assets.add_skeleton(chain(3), sink)};
  const SkeletonId b{assets.add_skeleton(chain(4), sink)};
  const ClipId clip_b{assets.add_clip(b.value, keyed_clip(assets.skeletons[b.value], 3), sink)};
  const MeshId mesh_b{add_mesh(b, mesh(3, 2))};
  auto check = [&](Instance bad, StatusCode code) {
    const PlanStatus st = run(lavapipe_like(), {Instance{a}, Instance{a}, bad});
    EXPECT_EQ(st.code, code);
    EXPECT_EQ(st.instance, 2u);
  };
  check(Instance{SkeletonId(7)}, StatusCode::UnknownSkeleton);
  check(Instance{a, ClipId(5)}, StatusCode::UnknownClip);
  check(Instance{a, clip_b}, StatusCode::AssetMismatch);
  check(Instance{b, kNoClip, MeshId(9)}, StatusCode::UnknownMesh);
  check(Instance{a, kNoClip, mesh_b}, StatusCode::AssetMismatch);
  Instance t{a};
  t.time = NAN;
  check(t, StatusCode::NonFiniteTime);
  t.time = 3e38f;
  t.speed = 10.0f;  // finite, but not their product
  check(t, StatusCode::NonFiniteTime);
  Instance w{a};
  w.world[3][0] = INFINITY;
  check(w, StatusCode::NonFiniteTransform);
  w.world = glm::mat4(1.0f);
  w.world[2][3] = 0.5f;
  check(w, StatusCode::NonAffineTransform);
}

TEST_F(FramePlanTest, ChunkInstancesBoundsEachChunk) {
  // PlanLimits::chunk_instances (EvaluatorOptions): 40 instances of one mesh in chunks of 6.
  const SkeletonId s{assets.add_skeleton(chain(4), sink)};
  const MeshId m0{add_mesh(s, mesh(100, 4, 4))};
  std::vector<Instance> in(40, Instance{s, kNoClip, m0});
  PlanLimits limits = lavapipe_like();
  limits.chunk_instances = 6;
  ASSERT_TRUE(run(limits, in).ok());
  std::vector<GpuInstance> records(in.size());
  std::vector<GpuChunk> chunks(in.size());
  plan.write_tables(assets, in, {}, records.data(), chunks.data());
  ASSERT_EQ(plan.runs.size(), 1u);
  ASSERT_EQ(plan.runs[0].chunk_count, 7u);  // 6 x 6 + 4
  for (uint32_t c = 0; c < 7; ++c) EXPECT_EQ(chunks[c].count, c < 6 ? 6u : 4u) << c;
  EXPECT_EQ(chunks[1].vertex_w, 600u);  // still one stride per instance: chunk 1 starts at instance 6
}

TEST_F(FramePlanTest, ChunksGroupAPassesSkinnedInstancesByMesh) {
  const SkeletonId s{assets.add_skeleton(chain(4), sink)};
  const MeshId m0{add_mesh(s, mesh(100, 4, 4))};   // 1 influence texel
  const MeshId m1{add_mesh(s, mesh(300, 2, 12))};  // 3 influence texels: another pipeline
  // 40 instances of m0 and 5 of m1, interleaved, one pose-only instance between them.
  std::vector<Instance> in;
  for (uint32_t i = 0; i < 45; ++i) in.push_back(Instance{s, kNoClip, i % 9 == 4 ? m1 : m0});
  in.push_back(Instance{s});
  ASSERT_TRUE(run(lavapipe_like(), in).ok());
  std::vector<GpuInstance> records(in.size());
  std::vector<GpuChunk> chunks(in.size());
  plan.write_tables(assets, in, {}, records.data(), chunks.data());
  ASSERT_EQ(plan.passes.size(), 1u);
  // m0: 16 + 16 + 8, then m1: 5 (the counting sort takes meshes in id order).
  ASSERT_EQ(plan.runs.size(), 2u);
  EXPECT_EQ(plan.passes[0].run_first, 0u);
  EXPECT_EQ(plan.passes[0].run_count, 2u);
  EXPECT_EQ(plan.runs[0].chunk_first, 0u);
  EXPECT_EQ(plan.runs[0].chunk_count, 3u);
  EXPECT_EQ(plan.runs[0].max_vertices, 100u);
  EXPECT_EQ(plan.runs[0].variant, skin_variant(1, 0));
  EXPECT_EQ(plan.runs[1].chunk_first, 3u);
  EXPECT_EQ(plan.runs[1].chunk_count, 1u);
  EXPECT_EQ(plan.runs[1].max_vertices, 300u);
  EXPECT_EQ(plan.runs[1].variant, skin_variant(3, 0));
  const uint32_t counts[4] = {16, 16, 8, 5};
  for (uint32_t c = 0; c < 4; ++c) EXPECT_EQ(chunks[c].count, counts[c]) << c;
  // A chunk's instances lie at a constant stride: 4 skin joints x 3 texels, 100 vertices x 1 texel.
  EXPECT_EQ(chunks[0].skinmat_step, 12u);
  EXPECT_EQ(chunks[0].vertex_step, 100u);
  EXPECT_EQ(chunks[1].vertex_w, 1600u);
  EXPECT_EQ(chunks[3].vertex_w, 4000u);
  EXPECT_EQ(chunks[3].vertex_step, 300u);
  EXPECT_EQ(chunks[3].influence_groups, 3u);
  EXPECT_EQ(plan.passes[0].max_skin, 4u);
  // Instance records point at the re-placed outputs; the pose-only one has no skin.
  for (uint32_t i = 0; i < 45; ++i) {
    EXPECT_EQ(records[i].skinmat_r, plan.placements[i].offset[kSkinmat] / 16);
    EXPECT_EQ(records[i].world_r, 16u * i);  // 4 joints x 4 texels
  }
  EXPECT_EQ(records[45].skin_count, 0u);
  EXPECT_FALSE(plan.placements[45].skinned);
  // Redo regions (skin.comp's second dispatch): 4 header words for each of the 2 runs and 2 cull
  // segments, then room for one entry (2 words) per vertex and row: run 0 has 3 rows of m0
  // (100 vertices), run 1 one of m1 (300); the segments (m0's 40 instances: 3 rows, m1's 5: 1)
  // share the space after the headers with the runs.
  ASSERT_EQ(plan.segments.size(), 2u);
  EXPECT_EQ(plan.runs[0].flag_header, 0u);
  EXPECT_EQ(plan.runs[1].flag_header, 4u);
  EXPECT_EQ(plan.segments[0].flag_header, 8u);
  EXPECT_EQ(plan.segments[1].flag_header, 12u);
  EXPECT_EQ(plan.runs[0].flag_base, 16u);
  EXPECT_EQ(plan.runs[1].flag_base, 16u + 2 * 3 * 100);
  EXPECT_EQ(plan.segments[0].flag_base, 16u);
  EXPECT_EQ(plan.segments[1].flag_base, 16u + 2 * 3 * 100);
  EXPECT_EQ(plan.passes[0].flag_header_bytes, 64u);
  EXPECT_EQ(plan.passes[0].flag_offset, 0u);
  EXPECT_EQ(plan.passes[0].flag_bytes, 4u * (16 + 2 * 3 * 100 + 2 * 300));
  EXPECT_EQ(plan.flag_bytes, plan.passes[0].flag_bytes);

  // Pose only: no chunks, no runs, no skinning outputs.
  ASSERT_TRUE(run(lavapipe_like(), in, FrameOptions{SkinningMethod::LinearBlend, false}).ok());
  plan.write_tables(assets, in, FrameOptions{SkinningMethod::LinearBlend, false}, records.data(), chunks.data());
  EXPECT_TRUE(plan.runs.empty());
  EXPECT_EQ(plan.totals[kVertexOut], 0u);
  // Dual quaternions take 4 texels a skin joint.
  ASSERT_TRUE(run(lavapipe_like(), in, FrameOptions{SkinningMethod::DualQuaternion, true}).ok());
  EXPECT_EQ(plan.placements[0].size[kSkinmat], 4u * 4 * 16);
}

// Cull segments (culled frames, cull.comp): list_base a multiple of kCullListAlign (the rank masks
// start at a word), at most kMaxCullSegment ranks each (cull.comp's FINISH loop), their list ranges
// disjoint inside cull_order, and the redo regions sized for ceil(ranks / 16) rows.
TEST_F(FramePlanTest, CullSegmentsAreAlignedAndCapped) {
  const SkeletonId s{assets.add_skeleton(chain(2), sink)};
  const MeshId m0{add_mesh(s, mesh(1, 1, 4))};
  const MeshId m1{add_mesh(s, mesh(3, 1, 4))};
  std::vector<Instance> in;
  for (uint32_t i = 0; i < 40001; ++i) in.push_back(Instance{s, kNoClip, m0});
  for (uint32_t i = 0; i < 5; ++i) in.push_back(Instance{s, kNoClip, m1});
  ASSERT_TRUE(run(lavapipe_like(), in).ok());
  std::vector<GpuInstance> records(in.size());
  std::vector<GpuChunk> chunks(in.size());
  plan.write_tables(assets, in, {}, records.data(), chunks.data());
  ASSERT_EQ(plan.passes.size(), 1u);
  ASSERT_EQ(plan.segments.size(), 3u);
  const uint32_t counts[3] = {kMaxCullSegment, 40001 - kMaxCullSegment, 5};
  const uint32_t bases[3] = {0, kMaxCullSegment, 40032};  // 40001 aligned up to 32
  for (uint32_t k = 0; k < 3; ++k) {
    EXPECT_EQ(plan.segments[k].count, counts[k]) << k;
    EXPECT_EQ(plan.segments[k].list_base, bases[k]) << k;
    EXPECT_EQ(plan.segments[k].list_base % kCullListAlign, 0u) << k;
  }
  EXPECT_EQ(plan.cull_list_size, bases[2] + 5);
  EXPECT_LE(plan.cull_list_size, plan.cull_order.size());
  EXPECT_EQ(plan.cull_order[bases[1]], kMaxCullSegment);  // rank 0 of the second segment
  EXPECT_EQ(plan.cull_order[bases[2] + 4], 40005u);
  // Rows: 2048 for the full segment, 453 for the rest of m0, 1 for m1's 5.
  EXPECT_EQ(cull_segment_rows(kMaxCullSegment), 2048u);
  EXPECT_EQ(cull_segment_rows(40001 - kMaxCullSegment), 453u);
  EXPECT_EQ(cull_segment_rows(5), 1u);
  EXPECT_EQ(cull_segment_rows(0), 0u);
}

// With fewer instances per chunk (EvaluatorOptions::chunk_instances, 3 here: 32,766 is the largest
// multiple under the cap) a segment still ends before kMaxCullSegment ranks: the culler refuses a
// longer one, which failed a culled frame of 32,769 or more instances of one mesh.
TEST_F(FramePlanTest, CullSegmentsStayCappedWithSmallChunks) {
  const SkeletonId s{assets.add_skeleton(chain(2), sink)};
  const MeshId m{add_mesh(s, mesh(1, 1, 4))};
  const std::vector<Instance> in(32770, Instance{s, kNoClip, m});
  PlanLimits limits = lavapipe_like();
  limits.chunk_instances = 3;
  ASSERT_TRUE(run(limits, in).ok());
  std::vector<GpuInstance> records(in.size());
  std::vector<GpuChunk> chunks(in.size());
  plan.write_tables(assets, in, {}, records.data(), chunks.data());
  ASSERT_EQ(plan.segments.size(), 2u);
  EXPECT_EQ(plan.segments[0].count, 32766u);
  EXPECT_EQ(plan.segments[1].count, 4u);
  EXPECT_EQ(plan.segments[1].list_base, 32768u);
}

TEST_F(FramePlanTest, InstanceRecordsCarryClipTimeAndWorld) {
  const SkeletonId s{assets.add_skeleton(chain(3), sink)};
  const ClipId c{assets.add_clip(s.value, keyed_clip(assets.skeletons[s.value], 4), sink)};
  Instance i{s, c};
  i.time = 0.5f;
  i.speed = 2.0f;
  i.wrap = WrapMode::Loop;
  i.world[3] = glm::vec4(1.0f, 2.0f, 3.0f, 1.0f);
  const std::vector<Instance> in = {Instance{s}, i};
  ASSERT_TRUE(run(lavapipe_like(), in).ok());
  std::vector<GpuInstance> records(2);
  std::vector<GpuChunk> chunks(2);
  plan.write_tables(assets, in, {}, records.data(), chunks.data());
  EXPECT_EQ(records[0].track_base, assets.skeleton_recs[s.value].rest_track_base);
  EXPECT_EQ(records[1].track_base, assets.clip_recs[c.value].track_base);
  EXPECT_EQ(records[1].time, clip_local_time(i, assets.clip_recs[c.value].duration));
  EXPECT_LT(records[1].time, assets.clip_recs[c.value].duration);
  EXPECT_EQ(records[1].world, i.world);
  EXPECT_EQ(records[1].joint_count, 3u);
}

// Morph targets (docs/morph.md): within a mesh with targets, instances whose weights are all 0
// come first in chunks without MORPH, the others in MORPH chunks whose weight windows are laid out
// rank after rank from the chunk's texel; the mesh's vertices are followed by the CSR headers and entries.
TEST_F(FramePlanTest, MorphChunksSplitZeroWeightsAndLayOutWeightsByRank) {
  const SkeletonId s{assets.add_skeleton(chain(2), sink)};
  SkinnedMesh m = mesh(4, 1);
  MorphTarget a, b;
  a.vertices = {0, 2};
  a.positions = {glm::vec3(1, 0, 0), glm::vec3(2, 0, 0)};
  b.vertices = {2};
  b.positions = {glm::vec3(0, 3, 0)};
  m.morph_targets = {a, b};
  m.morph_weights = {0.0f, 0.0f};
  const MeshId id{add_mesh(s, m)};
  const MeshRec& rec = assets.mesh_recs[id.value];
  EXPECT_EQ(rec.morph_targets, 2u);
  EXPECT_EQ(rec.morph_entries, 3u);
  // Headers (first, count): v0 (0, 1), v1 (1, 0), v2 (1, 2), v3 (3, 0); entries in target order.
  const glm::vec4* h = &assets.arrays.vertices[rec.vertex_base + 4 * rec.vertex_stride];
  EXPECT_EQ(h[0], glm::vec4(0, 1, 0, 0));
  EXPECT_EQ(h[1], glm::vec4(1, 0, 0, 0));
  EXPECT_EQ(h[2], glm::vec4(1, 2, 0, 0));
  EXPECT_EQ(h[3], glm::vec4(3, 0, 0, 0));
  EXPECT_EQ(h[4], glm::vec4(1, 0, 0, 0));  // v0: target 0
  EXPECT_EQ(h[5], glm::vec4(2, 0, 0, 0));  // v2: target 0, then target 1
  EXPECT_EQ(h[6], glm::vec4(0, 3, 0, 1));
  EXPECT_EQ(assets.arrays.vertices.size(), size_t(rec.vertex_base + 4 * rec.vertex_stride + 4 + 3));

  // Instances 0, 2: all zero; 1, 3: non-zero; 4: the mesh's defaults (zero).
  const std::vector<float> weights = {0, 0, 0.5f, 0, 0, 0, 0.25f, -1};
  std::vector<Instance> in(5);
  for (uint32_t i = 0; i < 5; ++i) {
    in[i].skeleton = s;
    in[i].mesh = id;
    in[i].morph_first = i < 4 ? 2 * i : kDefaultMorphWeights;
  }
  FrameOptions fo;
  fo.morph_weights = weights;
  ASSERT_TRUE(run(lavapipe_like(), in, fo).ok());
  EXPECT_EQ(plan.morph_texels, 4u);
  std::vector<GpuInstance> records(5);
  std::vector<GpuChunk> chunks(5);
  std::vector<glm::uvec4> texels(plan.morph_texels, glm::uvec4(7));
  plan.write_tables(assets, in, {}, fo, records.data(), chunks.data(), nullptr, texels.data(), 100);
  ASSERT_EQ(plan.runs.size(), 2u);
  EXPECT_EQ(plan.runs[0].variant, rec.variant);
  EXPECT_EQ(plan.runs[1].variant, rec.variant + kMorphVariant);
  EXPECT_EQ(chunks[0].count, 3u);
  EXPECT_EQ(chunks[0].morph_targets, 0u);
  EXPECT_EQ(chunks[1].count, 2u);
  EXPECT_EQ(chunks[1].morph_weights, 100u);
  EXPECT_EQ(chunks[1].morph_targets, 2u);
  // Ranks 0, 1 of the MORPH chunk are instances 1 and 3; texel r * 2 + t is target t's window of
  // rank r: its weights of ranks r..r+3, 0 past the last.
  const auto bits = [](float f) { return std::bit_cast<uint32_t>(f); };
  EXPECT_EQ(texels[0], glm::uvec4(bits(0.5f), bits(0.25f), 0, 0));
  EXPECT_EQ(texels[1], glm::uvec4(bits(0.0f), bits(-1.0f), 0, 0));
  EXPECT_EQ(texels[2], glm::uvec4(bits(0.25f), 0, 0, 0));
  EXPECT_EQ(texels[3], glm::uvec4(bits(-1.0f), 0, 0, 0));
  EXPECT_EQ(plan.placements[1].offset[kVertexOut] + plan.placements[1].size[kVertexOut], plan.placements[3].offset[kVertexOut]);
  // The cull segments split there too.
  ASSERT_EQ(plan.segments.size(), 2u);
  EXPECT_EQ(plan.segments[1].variant, rec.variant + kMorphVariant);

  // A weight range past the span and a NaN weight are refused.
  in[3].morph_first = 7;
  EXPECT_EQ(run(lavapipe_like(), in, fo).code, StatusCode::BadMorphWeights);
  const std::vector<float> nan = {std::nanf(""), 0};
  in[3].morph_first = 0;
  fo.morph_weights = nan;
  EXPECT_EQ(run(lavapipe_like(), in, fo).code, StatusCode::BadMorphWeights);
}

// The weight windows with chunks of 6: 10 morphed instances of a 3-target mesh in chunks of 6
// and 4 of one cull segment; texel r * 3 + t of the segment (rank r, target t) holds target t's
// weights of segment ranks r..r+3, across the chunk boundary (a culled row reads segment ranks),
// 0 past the last; a resident batch records per texel component its weight's index.
TEST_F(FramePlanTest, MorphWeightWindowsSpanTheCullSegment) {
  const SkeletonId s{assets.add_skeleton(chain(2), sink)};
  SkinnedMesh m = mesh(4, 1);
  m.morph_targets.resize(3);
  for (MorphTarget& t : m.morph_targets) {
    t.vertices = {1};
    t.positions = {glm::vec3(1, 0, 0)};
  }
  m.morph_weights = {0.0f, 0.0f, 0.0f};
  const MeshId id{add_mesh(s, m)};
  std::vector<float> weights(30);
  for (size_t k = 0; k < weights.size(); ++k) weights[k] = 1.0f + float(k);  // instance i, target t: 1 + 3 i + t
  std::vector<Instance> in(10);
  for (uint32_t i = 0; i < 10; ++i) {
    in[i].skeleton = s;
    in[i].mesh = id;
    in[i].morph_first = 3 * i;
  }
  FrameOptions fo;
  fo.morph_weights = weights;
  PlanLimits limits = lavapipe_like();
  limits.chunk_instances = 6;
  plan.morph_every_target = true;
  ASSERT_TRUE(run(limits, in, fo).ok());
  EXPECT_EQ(plan.morph_texels, 30u);
  std::vector<GpuInstance> records(10);
  std::vector<GpuChunk> chunks(10);
  std::vector<glm::uvec4> texels(plan.morph_texels, glm::uvec4(7));
  plan.write_tables(assets, in, {}, fo, records.data(), chunks.data(), nullptr, texels.data(), 0);
  ASSERT_EQ(plan.runs.size(), 1u);
  ASSERT_EQ(plan.runs[0].chunk_count, 2u);
  EXPECT_EQ(chunks[0].count, 6u);
  EXPECT_EQ(chunks[1].count, 4u);
  EXPECT_EQ(chunks[0].morph_weights, 0u);
  EXPECT_EQ(chunks[1].morph_weights, 18u);  // rank 6's windows
  ASSERT_EQ(plan.segments.size(), 1u);
  ASSERT_EQ(plan.morph_sources.size(), 4u * 30);
  for (uint32_t r = 0; r < 10; ++r) {
    for (uint32_t t = 0; t < 3; ++t) {
      for (uint32_t i = 0; i < 4; ++i) {
        const bool past = r + i >= 10;
        const uint32_t want = past ? 0u : std::bit_cast<uint32_t>(weights[3 * (r + i) + t]);
        EXPECT_EQ(texels[3 * r + t][i], want) << r << " " << t << " " << i;
        EXPECT_EQ(plan.morph_sources[4 * (3 * r + t) + i], past ? UINT32_MAX : 3 * (r + i) + t) << r << " " << t << " " << i;
      }
    }
  }
}

}  // namespace
}  // namespace vkskin::gpu
