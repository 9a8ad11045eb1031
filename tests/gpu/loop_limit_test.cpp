// SPDX-License-Identifier: MIT
// Inputs that need more shader loop iterations per GPU thread than lavapipe's silent bound of
// 65,535 (shared/LAVAPIPE.md; loop_budget_test.cpp): skeletons at 16,384 / 16,385 joints (the
// first joint lost without a clip), thousands of joints with 512 non-uniform keys per track,
// every compose scheme, and a 100k-joint BVH skinned. Each is held to the CPU reference (SPEC 6).
#include "test_util.hpp"

#include "vkskin/io/asset.hpp"

#include <sstream>

namespace vkskin::test {
namespace {

enum class Shape { Fan, Chain, Roots };

// Rest poses chosen so that float composition stays within SPEC 6 at any depth: the chain has
// identity rotations and translations that are exact in binary.
Skeleton shaped_skeleton(Random& rng, Shape shape, uint32_t joints) {
  Skeleton s;
  for (uint32_t j = 0; j < joints; ++j) {
    s.names.push_back("j" + std::to_string(j));
    Transform t;
    switch (shape) {
      case Shape::Fan:
        s.parents.push_back(j == 0 ? -1 : 0);
        t.translation = rng.vec3(-2, 2);
        t.rotation = rng.rotation();
        break;
      case Shape::Chain:
        s.parents.push_back(int32_t(j) - 1);
        t.translation = glm::vec3(1.0f / 1024.0f, float(j % 3) / 512.0f, 0.0f);
        break;
      case Shape::Roots:
        s.parents.push_back(-1);
        t.translation = rng.vec3(-2, 2);
        t.rotation = rng.rotation();
        t.scale = rng.vec3(0.9, 1.1);
        break;
    }
    s.rest.push_back(t);
  }
  return s;
}

// Two keys per track on the last joints (translation only on the chain, whose error would
// otherwise grow with its depth), so that the sampler runs too.
Clip small_clip(Random& rng, const Skeleton& s, bool rotations) {
  Clip c;
  c.name = "small";
  c.joints.resize(s.joint_count());
  for (size_t j = 0; j < s.joint_count(); ++j) {
    if (j % 3 != 0) continue;
    JointTracks& jt = c.joints[j];
    jt.translation.interpolation = Interpolation::Linear;
    jt.translation.times = {0.0f, 1.0f};
    const glm::vec3 t = s.rest[j].translation;
    jt.translation.values = {t, t + glm::vec3(1.0f / 256.0f, 0.0f, 0.0f)};
    if (rotations) {
      jt.rotation.interpolation = Interpolation::Linear;
      jt.rotation.times = {0.0f, 1.0f};
      jt.rotation.values = {rng.rotation(), rng.rotation()};
    }
  }
  return c;
}

// All joints skinned, in reverse order, each vertex on 4 joints spread over the skeleton with
// at least one beyond joint 16,384 where there is one.
SkinnedMesh spread_mesh(Random& rng, const Skeleton& s, uint32_t vertices) {
  SkinnedMesh m;
  m.name = "spread";
  const uint32_t n = uint32_t(s.joint_count());
  for (uint32_t k = 0; k < n; ++k) m.skin_joints.push_back(int32_t(n - 1 - k));
  m.influences_per_vertex = 4;
  for (uint32_t v = 0; v < vertices; ++v) {
    m.positions.push_back(rng.vec3(-1, 1));
    m.normals.push_back(rng.unit());
    const uint32_t picks[4] = {v % n, (n - 1 - v) % n, (v * 7919u) % n, rng.index(n)};
    const float w[4] = {0.4f, 0.3f, 0.2f, 0.1f};
    for (uint32_t i = 0; i < 4; ++i) {
      m.joint_indices.push_back(picks[i]);  // skin joint k is skeleton joint n - 1 - k
      m.weights.push_back(w[i]);
    }
  }
  return m;
}

std::vector<gpu::Instance> instances(SkeletonId skeleton, ClipId clip, MeshId mesh, uint32_t count, float time) {
  std::vector<gpu::Instance> out(count);
  for (uint32_t i = 0; i < count; ++i) {
    out[i].skeleton = skeleton;
    out[i].clip = i == 0 ? kNoClip : clip;
    out[i].mesh = mesh;
    out[i].time = time + 0.25f * float(i);  // exact lerp fractions: the chain stays exact
    out[i].world = glm::translate(glm::mat4(1.0f), glm::vec3(float(i), 0.0f, 0.0f));
  }
  return out;
}

class LoopLimit : public GpuTest {
 protected:
  void check(gpu::Evaluator& ev, std::span<const gpu::Instance> batch, gpu::SkinningMethod method, bool skin = true) {
    gpu::ConformanceOptions o;
    o.frame.skinning = method;
    o.frame.skin_vertices = skin;
    const gpu::ConformanceReport r = gpu::run_conformance(ev, batch, o);
    expect_pass(r);
    EXPECT_TRUE(r.status.ok()) << gpu::describe(r.status);
  }
};

TEST_F(LoopLimit, SkeletonsAt16384And16385Joints) {
  for (Shape shape : {Shape::Fan, Shape::Chain, Shape::Roots}) {
    for (uint32_t joints : {16384u, 16385u}) {
      SCOPED_TRACE("shape " + std::to_string(int(shape)) + ", " + std::to_string(joints) + " joints");
      Random rng(joints + uint32_t(shape));
      gpu::Evaluator& ev = make_evaluator();
      const Skeleton s = shaped_skeleton(rng, shape, joints);
      const SkeletonId sid = ev.add_skeleton(s);
      const ClipId cid = ev.add_clip(sid, small_clip(rng, s, shape != Shape::Chain));
      const MeshId mid = ev.add_mesh(sid, spread_mesh(rng, s, 300));
      const auto batch = instances(sid, cid, mid, 3, 0.25f);
      check(ev, batch, gpu::SkinningMethod::LinearBlend);
      check(ev, batch, gpu::SkinningMethod::DualQuaternion);
    }
  }
}

// 512 non-uniform keys on every track, each track with its own times: every joint does three
// binary searches (first wrong joint before the fix: 2,114).
Clip searching_clip(Random& rng, const Skeleton& s, uint32_t keys) {
  Clip c;
  c.name = "searching";
  c.joints.resize(s.joint_count());
  for (JointTracks& jt : c.joints) {
    jt.translation = random_track<glm::vec3>(rng, Interpolation::Linear, keys, false,
                                             [&](uint32_t, glm::vec3) { return rng.vec3(-0.3, 0.3); });
    jt.rotation = random_track<glm::quat>(rng, Interpolation::Linear, keys, false,
                                          [&](uint32_t, glm::quat) { return rng.rotation(); });
    jt.scale = random_track<glm::vec3>(rng, Interpolation::Step, keys, false,
                                       [&](uint32_t, glm::vec3) { return rng.vec3(0.97, 1.03); });
  }
  return c;
}

TEST_F(LoopLimit, ThousandsOfJointsWith512NonUniformKeysEveryScheme) {
  for (auto scheme : {gpu::ComposeScheme::InstancePerLane, gpu::ComposeScheme::InstancePerLaneTwoPass,
                      gpu::ComposeScheme::WorkgroupPerInstance}) {
    SCOPED_TRACE("scheme " + std::to_string(int(scheme)));
    Random rng(3000);
    gpu::EvaluatorOptions eo;
    eo.compose = scheme;
    gpu::Evaluator& ev = make_evaluator(eo);
    const Skeleton s = random_skeleton(rng, 3000, 8, 4);
    const SkeletonId sid = ev.add_skeleton(s);
    const ClipId cid = ev.add_clip(sid, searching_clip(rng, s, 512));
    const MeshId mid = ev.add_mesh(sid, spread_mesh(rng, s, 200));
    auto batch = instances(sid, cid, mid, 4, 7.0f);
    batch[0].clip = cid;
    check(ev, batch, gpu::SkinningMethod::LinearBlend);
  }
}

// Layer stacks multiply the loop work per joint: 8 layers of a clip with 512 non-uniform keys per
// track (own times: three binary searches per layer and joint) on 3,000 joints run in many
// dispatch blocks (docs/limits.md, "Loop bound"); every joint must still match the CPU reference, on
// every compose scheme. Without the layered cost in the plan the fused kernel's single block
// would need ~1.5 M iterations per lane and end early.
TEST_F(LoopLimit, EightLayersOfSearchingClipsOnThousandsOfJointsEveryScheme) {
  for (auto scheme : {gpu::ComposeScheme::InstancePerLane, gpu::ComposeScheme::InstancePerLaneTwoPass,
                      gpu::ComposeScheme::WorkgroupPerInstance}) {
    SCOPED_TRACE("scheme " + std::to_string(int(scheme)));
    Random rng(3008);
    gpu::EvaluatorOptions eo;
    eo.compose = scheme;
    gpu::Evaluator& ev = make_evaluator(eo);
    const Skeleton s = random_skeleton(rng, 3000, 8, 4);
    const SkeletonId sid = ev.add_skeleton(s);
    const ClipId c0 = ev.add_clip(sid, searching_clip(rng, s, 512));
    const ClipId c1 = ev.add_clip(sid, searching_clip(rng, s, 512));
    const MaskId mask = ev.add_mask(sid, build_joint_mask(s, {{s.names[0], 0.75f}, {s.names[5], 0.25f}}));
    std::vector<Layer> layers;
    for (uint32_t k = 0; k < 8; ++k) {
      Layer l{k % 2 == 0 ? c0 : c1};
      l.time = 0.3f + 0.41f * float(k);
      l.weight = 0.2f + 0.1f * float(k);
      l.mode = k >= 4 ? LayerMode::Additive : LayerMode::Normal;
      if (k % 3 == 1) l.mask = mask;
      layers.push_back(l);
    }
    std::vector<gpu::Instance> batch = instances(sid, c0, kNoMesh, 2, 1.0f);
    for (gpu::Instance& inst : batch) inst.layer_count = 8;
    gpu::ConformanceOptions o;
    o.frame.skin_vertices = false;
    const gpu::ConformanceReport r = gpu::run_conformance(ev, batch, layers, o);
    expect_pass(r);
    EXPECT_TRUE(r.status.ok()) << gpu::describe(r.status);
  }
}

TEST_F(LoopLimit, DeepAndWideSkeletonsEveryScheme) {
  for (auto scheme : {gpu::ComposeScheme::InstancePerLaneTwoPass, gpu::ComposeScheme::WorkgroupPerInstance}) {
    for (Shape shape : {Shape::Fan, Shape::Chain}) {
      SCOPED_TRACE("scheme " + std::to_string(int(scheme)) + ", shape " + std::to_string(int(shape)));
      Random rng(17);
      gpu::EvaluatorOptions eo;
      eo.compose = scheme;
      gpu::Evaluator& ev = make_evaluator(eo);
      const Skeleton s = shaped_skeleton(rng, shape, 20000);
      const SkeletonId sid = ev.add_skeleton(s);
      const ClipId cid = ev.add_clip(sid, small_clip(rng, s, shape != Shape::Chain));
      check(ev, instances(sid, cid, kNoMesh, 3, 0.25f), gpu::SkinningMethod::LinearBlend, false);
    }
  }
}

// A level wider than the workgroup scheme's loop budget cannot be split: rejected, not cut short.
TEST_F(LoopLimit, WorkgroupSchemeRejectsALevelTooWide) {
  Random rng(5);
  gpu::EvaluatorOptions eo;
  eo.compose = gpu::ComposeScheme::WorkgroupPerInstance;
  eo.workgroup_size = 1;
  gpu::Evaluator& ev = make_evaluator(eo);
  const SkeletonId sid = ev.add_skeleton(shaped_skeleton(rng, Shape::Roots, gpu::kLoopBudget + 10));
  gpu::Instance inst;
  inst.skeleton = sid;
  const gpu::Status st = ev.evaluate(std::span(&inst, 1), {});
  EXPECT_EQ(st.code, gpu::StatusCode::LoopLimit);
  EXPECT_EQ(st.instance, 0u);
  EXPECT_NE(std::string(st.message()).find("65535"), std::string::npos);
}

// A wide, shallow 100k-joint hierarchy (root, 316 children with 316 children each) read from
// BVH text by the importer, animated, skinned on all joints.
std::string wide_bvh(uint32_t fan, uint32_t frames, uint32_t& joints) {
  std::ostringstream h;
  h << "HIERARCHY\nROOT root\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n";
  joints = 1;
  for (uint32_t a = 0; a < fan; ++a) {
    h << " JOINT a" << a << "\n {\n  OFFSET " << (a % 17) * 0.25 << " 1 " << (a % 5) * 0.5 << "\n  CHANNELS 3 Zrotation Xrotation Yrotation\n";
    ++joints;
    for (uint32_t b = 0; b < fan; ++b) {
      h << "  JOINT b" << a << "_" << b << "\n  {\n   OFFSET " << (b % 3) * 0.125 << " 0.5 " << (b % 7) * 0.0625
        << "\n   CHANNELS 3 Zrotation Xrotation Yrotation\n  }\n";
      ++joints;
    }
    h << " }\n";
  }
  h << "}\nMOTION\nFrames: " << frames << "\nFrame Time: 0.5\n";
  Random rng(100000);
  for (uint32_t f = 0; f < frames; ++f) {
    h << "0 " << f * 0.1 << " 0";
    for (uint32_t j = 0; j < joints; ++j) {
      h << ' ' << int(rng.uniform(-40, 40)) << ' ' << int(rng.uniform(-40, 40)) << ' ' << int(rng.uniform(-40, 40));
    }
    h << "\n";
  }
  return h.str();
}

TEST_F(LoopLimit, HundredThousandJointBvhSkinned) {
  uint32_t joints = 0;
  const std::string text = wide_bvh(316, 3, joints);
  ASSERT_GE(joints, 100000u);
  const io::Asset asset = io::load_bvh_memory(text.data(), text.size(), "wide.bvh");
  ASSERT_EQ(asset.skeleton.joint_count(), joints);
  ASSERT_EQ(asset.clips.size(), 1u);
  Random rng(1);
  gpu::Evaluator& ev = make_evaluator();
  const SkeletonId sid = ev.add_skeleton(asset.skeleton);
  const ClipId cid = ev.add_clip(sid, asset.clips[0]);
  const MeshId mid = ev.add_mesh(sid, spread_mesh(rng, asset.skeleton, 2000));
  const auto batch = instances(sid, cid, mid, 2, 0.7f);
  check(ev, batch, gpu::SkinningMethod::LinearBlend);
  check(ev, batch, gpu::SkinningMethod::DualQuaternion);
  EXPECT_EQ(ev.timings().joints, 2u * joints);
}

}  // namespace
}  // namespace vkskin::test
