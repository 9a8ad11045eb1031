// SPDX-License-Identifier: MIT
// The frame planner's side of layer stacks (SPEC 9), without a device: validation naming the
// instance and the layer, the loop budget of layered joints, the layer records the pose stage
// reads, masks remapped to the evaluator's joint order and reference poses sampled at upload.
#include "vkskin/cpu/reference.hpp"
#include "gpu/asset_packing.hpp"
#include "gpu/frame_plan.hpp"
#include "plan_fixtures.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/w1.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace vkskin::gpu {
namespace {

using testing_fixtures::keyed_clip;
using testing_fixtures::NoDevice;

PlanLimits limits() {
  PlanLimits l;
  l.max_range = uint64_t(1) << 27;
  l.align = 16;
  l.max_texel_elements = uint64_t(1) << 27;
  l.heap_bytes = uint64_t(1) << 34;
  return l;
}

class LayerPlan : public ::testing::Test {
 protected:
  void SetUp() override {
    w1 = make_w1_character();
    s = SkeletonId(assets.add_skeleton(w1.skeleton, sink));
    c = ClipId(assets.add_clip(s.value, w1.clip, sink));
    Skeleton other = w1.skeleton;
    other.names[0] = "other hips";
    s2 = SkeletonId(assets.add_skeleton(other, sink));
    c2 = ClipId(assets.add_clip(s2.value, w1.clip, sink));
    mask = MaskId(assets.add_mask(s.value, build_joint_mask(w1.skeleton, {{"clavicle_l", 0.5f}}), sink));
    mask2 = MaskId(assets.add_mask(s2.value, build_joint_mask(other, {{"clavicle_l", 1.0f}}), sink));
    ref = ReferenceId(assets.add_reference_pose(c.value, 0.5, sink));
    ref2 = ReferenceId(assets.add_reference_pose(c2.value, 0.5, sink));
  }
  PlanStatus run(const std::vector<Instance>& in, const std::vector<Layer>& layers) {
    return plan.plan(limits(), assets, in, layers, {}, 0);
  }
  Instance stack(uint32_t first, uint32_t count) {
    Instance i{s};
    i.layer_first = first;
    i.layer_count = count;
    return i;
  }
  void expect_error(const Layer& bad, StatusCode code) {
    const std::vector<Layer> layers = {Layer{c}, bad};
    const PlanStatus st = run({Instance{s}, stack(0, 2), stack(0, 1)}, layers);
    EXPECT_EQ(st.code, code);
    EXPECT_EQ(st.instance, 1u);
    EXPECT_EQ(st.layer, 1u);
  }

  Character w1;
  NoDevice sink;
  PackedAssets assets;
  FramePlan plan;
  SkeletonId s, s2;
  ClipId c, c2;
  MaskId mask, mask2;
  ReferenceId ref, ref2;
};

TEST_F(LayerPlan, ErrorsNameTheInstanceAndTheLayer) {
  Layer l{c};
  l.weight = 1.5f;
  expect_error(l, StatusCode::BadLayer);
  l.weight = -0.1f;
  expect_error(l, StatusCode::BadLayer);
  l.weight = std::numeric_limits<float>::quiet_NaN();
  expect_error(l, StatusCode::BadLayer);
  l.weight = std::numeric_limits<float>::infinity();
  expect_error(l, StatusCode::BadLayer);
  l = Layer{c};
  l.time = std::numeric_limits<float>::quiet_NaN();
  expect_error(l, StatusCode::NonFiniteTime);
  l = Layer{c};
  l.time = 3e38f;
  l.speed = 10.0f;
  expect_error(l, StatusCode::NonFiniteTime);
  expect_error(Layer{ClipId(99)}, StatusCode::UnknownClip);
  expect_error(Layer{c2}, StatusCode::AssetMismatch);
  l = Layer{c};
  l.mask = MaskId(7);
  expect_error(l, StatusCode::UnknownMask);
  l.mask = mask2;
  expect_error(l, StatusCode::AssetMismatch);
  l = Layer{c};
  l.mode = LayerMode::Additive;
  l.reference = ReferenceId(9);
  expect_error(l, StatusCode::UnknownReference);
  l.reference = ref2;
  expect_error(l, StatusCode::AssetMismatch);
  l.mode = LayerMode::Normal;
  l.reference = ref;
  expect_error(l, StatusCode::BadLayer);  // a reference on a normal layer
  l = Layer{c};
  l.mode = LayerMode(7);
  expect_error(l, StatusCode::BadLayer);
  l = Layer{c};
  l.wrap = WrapMode(3);
  expect_error(l, StatusCode::BadLayer);

  // More than 8 layers, and ranges outside the span.
  const std::vector<Layer> nine(9, Layer{c});
  PlanStatus st = run({stack(0, 8), stack(0, 9)}, nine);
  EXPECT_EQ(st.code, StatusCode::BadLayer);
  EXPECT_EQ(st.instance, 1u);
  st = run({stack(5, 5)}, nine);
  EXPECT_EQ(st.code, StatusCode::BadLayer);
  st = run({stack(0xffffffffu, 2)}, nine);
  EXPECT_EQ(st.code, StatusCode::BadLayer);
  EXPECT_EQ(run({stack(1, 8)}, nine).code, StatusCode::Ok);
  // The instance's own clip and time are not used by a stack (not checked either).
  Instance ignored = stack(0, 2);
  ignored.clip = ClipId(1234);
  ignored.time = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(run({ignored}, nine).code, StatusCode::Ok);
}

// Per layered joint: 8 + 2 per layer + each layer's clip cost (+ 9 for an additive slerp); before
// the joint loop 8 + 1 per layer + each clip cost; the fused kernel adds 8 per joint.
TEST_F(LayerPlan, LoopBudgetOfLayeredJoints) {
  ASSERT_EQ(assets.clip_recs[c.value].joint_cost, 41u);  // W1: 61 keys
  Layer a{c}, b{c}, add{c}, spine{c};
  a.weight = 0.3f;
  b.weight = 0.7f;
  add.mode = LayerMode::Additive;
  add.mask = mask;
  spine.weight = 0.25f;
  const std::vector<Layer> w4 = {a, b, add, spine};
  ASSERT_TRUE(run({stack(0, 4)}, w4).ok());
  ASSERT_EQ(plan.passes.size(), 1u);
  EXPECT_TRUE(plan.passes[0].layered);
  EXPECT_EQ(plan.passes[0].joint_cost, 8u + 8u + 4u * 41u + 9u);
  EXPECT_EQ(plan.passes[0].layer_setup, 8u + 4u + 4u * 41u);
  EXPECT_EQ(sample_block(ComposeScheme::InstancePerLane, plan.passes[0]), (kLoopBudget - 176u) / 197u);  // 248
  EXPECT_EQ(sample_block(ComposeScheme::InstancePerLaneTwoPass, plan.passes[0]), (kLoopBudget - 176u) / 189u);

  // 8 additive layers of 512 keys on a 100-joint chain: 96 joints per dispatch.
  Skeleton chain;
  for (int j = 0; j < 100; ++j) {
    chain.names.push_back("j" + std::to_string(j));
    chain.parents.push_back(j - 1);
    chain.rest.push_back(Transform{});
  }
  const SkeletonId cs{assets.add_skeleton(chain, sink)};
  const ClipId kc{assets.add_clip(cs.value, keyed_clip(assets.skeletons[cs.value], 512), sink)};
  ASSERT_EQ(assets.clip_recs[kc.value].joint_cost, 50u);
  Layer heavy{kc};
  heavy.mode = LayerMode::Additive;
  Instance i{cs};
  i.layer_count = 8;
  ASSERT_TRUE(run({i}, std::vector<Layer>(8, heavy)).ok());
  const uint32_t block = sample_block(ComposeScheme::InstancePerLane, plan.passes[0]);
  EXPECT_EQ(block, (kLoopBudget - 416u) / 504u);
  // What a lane runs in one dispatch stays within the budget.
  EXPECT_LE(uint64_t(plan.passes[0].layer_setup) + uint64_t(block) * (8u + plan.passes[0].joint_cost), kLoopBudget);

  // A stack of one normal, full, unmasked layer is the single clip: not a layered pass.
  ASSERT_TRUE(run({stack(0, 1)}, {Layer{c}}).ok());
  EXPECT_FALSE(plan.passes[0].layered);
  EXPECT_EQ(plan.passes[0].joint_cost, 41u);
}

TEST_F(LayerPlan, LayerRecordsAndTheSingleClipMapping) {
  Layer a{c};
  a.time = 2.5f;  // loops to 0.5
  a.wrap = WrapMode::Loop;
  a.weight = 0.75f;
  a.mask = mask;
  Layer d{c};
  d.mode = LayerMode::Additive;
  d.time = 0.25f;
  d.speed = 2.0f;
  Layer e = d;
  e.reference = ref;
  Layer single{c};
  single.time = 1.25f;
  const std::vector<Layer> layers = {a, d, e, single};
  Instance plain{s, c};
  plain.time = 1.25f;
  const std::vector<Instance> in = {stack(0, 3), stack(3, 1), plain};
  ASSERT_TRUE(run(in, layers).ok());
  std::vector<GpuInstance> records(3);
  std::vector<GpuChunk> chunks(3);
  std::vector<GpuLayer> recs(4);
  plan.write_tables(assets, in, layers, {}, records.data(), chunks.data(), recs.data());
  EXPECT_EQ(records[0].layer_base, 0u);
  EXPECT_EQ(records[0].layer_count, 3u);
  EXPECT_EQ(recs[0].track_base, assets.clip_recs[c.value].track_base);
  EXPECT_EQ(recs[0].flags, kLayerDenseClip);
  EXPECT_EQ(recs[0].time, 0.5f);
  EXPECT_EQ(recs[0].weight, 0.75f);
  EXPECT_EQ(recs[0].mask_base, assets.mask_recs[mask.value].base);
  EXPECT_EQ(recs[1].flags, kLayerDenseClip | kLayerAdditive);
  EXPECT_EQ(recs[1].time, 0.5f);
  EXPECT_EQ(recs[1].mask_base, kLayerNoMask);
  EXPECT_EQ(recs[1].ref_base, assets.clip_recs[c.value].ref_base);  // the first key
  EXPECT_EQ(recs[2].ref_base, assets.reference_recs[ref.value].base);
  EXPECT_NE(recs[1].ref_base, recs[2].ref_base);
  // The one-layer stack is written as the single clip, record for record.
  EXPECT_EQ(records[1].layer_count, 0u);
  EXPECT_EQ(records[1].track_base, records[2].track_base);
  EXPECT_EQ(records[1].time, records[2].time);
  EXPECT_EQ(records[1].flags, records[2].flags);
}

TEST_F(LayerPlan, MasksAreRemappedAndReferencesSampledAtUpload) {
  // A skeleton given children first: validate_skeleton reorders it.
  Skeleton rev;
  rev.names = {"c", "b", "a"};
  rev.parents = {1, 2, -1};
  rev.rest.assign(3, Transform{});
  const SkeletonId rs{assets.add_skeleton(rev, sink)};
  const std::vector<int32_t>& order = assets.skeleton_recs[rs.value].old_to_new;
  ASSERT_NE(order[0], 0);
  const MaskId m{assets.add_mask(rs.value, build_joint_mask(rev, {{"b", 0.25f}}), sink)};
  const std::vector<float>& stored = assets.masks[m.value].weights;
  EXPECT_EQ(stored[order[0]], 0.25f);  // c, below b
  EXPECT_EQ(stored[order[1]], 0.25f);
  EXPECT_EQ(stored[order[2]], 0.0f);
  for (uint32_t j = 0; j < 3; ++j) EXPECT_EQ(assets.arrays.masks[assets.mask_recs[m.value].base + j], stored[j]);
  // Wrong skeleton, size or weights are refused, and leave nothing behind.
  const size_t before = assets.arrays.masks.size();
  EXPECT_THROW(assets.add_mask(rs.value, build_joint_mask(w1.skeleton, {{"hips", 1.0f}}), sink), Error);
  JointMask bad = build_joint_mask(rev, {{"a", 1.0f}});
  bad.weights[1] = 2.0f;
  EXPECT_THROW(assets.add_mask(rs.value, bad, sink), Error);
  bad.weights[1] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(assets.add_mask(rs.value, bad, sink), Error);
  bad.weights.pop_back();
  EXPECT_THROW(assets.add_mask(rs.value, bad, sink), Error);
  EXPECT_EQ(assets.arrays.masks.size(), before);

  // The reference pose is the CPU reference's sample, rounded once.
  const cpu::LocalPose pose = cpu::sample_clip(assets.skeletons[s.value], &assets.clips[c.value], 0.5, WrapMode::Clamp);
  const uint32_t base = assets.reference_recs[ref.value].base;
  for (uint32_t j = 0; j < 64; ++j) {
    EXPECT_EQ(assets.arrays.reference_poses[base + 3 * j], glm::vec4(glm::vec3(pose.translation[j]), 0.0f));
    EXPECT_EQ(assets.arrays.reference_poses[base + 3 * j + 1].w, float(pose.rotation[j].w));
    EXPECT_EQ(assets.arrays.reference_poses[base + 3 * j + 2], glm::vec4(glm::vec3(pose.scale[j]), 0.0f));
  }
  EXPECT_THROW(assets.add_reference_pose(c.value, std::nan(""), sink), Error);
  EXPECT_THROW(assets.add_reference_pose(77, 0.0, sink), Error);
}

}  // namespace
}  // namespace vkskin::gpu
