// SPDX-License-Identifier: MIT
// GPU vs CPU reference (SPEC 6) on W1, randomized assets, mixed batches and split batches.
#include "test_util.hpp"

namespace vkskin::test {
namespace {

using gpu::Instance;

class Conformance : public GpuTest {};

TEST_F(Conformance, W1ManyTimesLinearBlend) {
  gpu::Evaluator& ev = make_evaluator();
  const Character w1 = make_w1_character();
  const SkeletonId s = ev.add_skeleton(w1.skeleton);
  const ClipId c = ev.add_clip(s, w1.clip);
  const MeshId m = ev.add_mesh(s, w1.mesh);
  // 64 instances x 4 frames: 256 distinct times across the clip, on the W1 grid.
  for (size_t frame : {0, 17, 45, 119}) {
    const auto batch = w1_crowd(s, c, m, 64, frame, w1.clip.duration);
    expect_pass(gpu::run_conformance(ev, batch));
  }
}

TEST_F(Conformance, W1DualQuaternion) {
  gpu::Evaluator& ev = make_evaluator();
  const Character w1 = make_w1_character();
  const SkeletonId s = ev.add_skeleton(w1.skeleton);
  const ClipId c = ev.add_clip(s, w1.clip);
  const MeshId m = ev.add_mesh(s, w1.mesh);
  gpu::ConformanceOptions o;
  o.frame.skinning = gpu::SkinningMethod::DualQuaternion;
  expect_pass(gpu::run_conformance(ev, w1_crowd(s, c, m, 48, 7, w1.clip.duration), o));
}

// Dense clips that are not LINEAR must not take the kernel's dense LINEAR loop: W1's clip as
// STEP and as CUBICSPLINE (zero tangents: a Hermite ease, not a lerp, between the same keys).
TEST_F(Conformance, W1DenseStepAndCubicSingleClips) {
  gpu::Evaluator& ev = make_evaluator();
  const Character w1 = make_w1_character();
  Clip step = w1.clip, cubic = w1.clip;
  step.name = "w1 step";
  cubic.name = "w1 cubic";
  for (JointTracks& jt : step.joints) {
    jt.translation.interpolation = jt.rotation.interpolation = jt.scale.interpolation = Interpolation::Step;
  }
  auto to_cubic = [](auto& track) {
    using V = typename std::decay_t<decltype(track.values)>::value_type;
    std::vector<V> values;
    for (const V& v : track.values) values.insert(values.end(), {v * 0.0f, v, v * 0.0f});
    track.values = values;
    track.interpolation = Interpolation::CubicSpline;
  };
  for (JointTracks& jt : cubic.joints) {
    to_cubic(jt.translation);
    to_cubic(jt.rotation);
    to_cubic(jt.scale);
  }
  const SkeletonId s = ev.add_skeleton(w1.skeleton);
  const MeshId m = ev.add_mesh(s, w1.mesh);
  for (const Clip* clip : {&step, &cubic}) {
    const ClipId c = ev.add_clip(s, *clip);
    // Frame 17 of the W1 grid with per-instance offsets: times between keys.
    expect_pass(gpu::run_conformance(ev, w1_crowd(s, c, m, 32, 17, clip->duration)));
  }
}

}  // namespace
}  // namespace vkskin::test

namespace vkskin::test {
namespace {

struct RandomCase {
  uint32_t joints, depth, roots, influences, vertices;
  bool shuffle, tangents;
  bool normals = true;
};

// Key times of a clip's tracks, for instances placed exactly on keys.
std::vector<float> some_key_times(const Clip& c) {
  std::vector<float> out;
  for (const JointTracks& jt : c.joints) {
    if (!jt.rotation.empty()) out.push_back(jt.rotation.times[jt.rotation.times.size() / 2]);
    if (!jt.translation.empty()) out.push_back(jt.translation.times.back());
    if (!jt.scale.empty()) out.push_back(jt.scale.times.front());
  }
  return out;
}

// Times before the first key, exactly on keys, inside, after the last key, and looping
// (forwards, backwards, several periods), at several speeds.
std::vector<gpu::Instance> varied_instances(Random& rng, SkeletonId skeleton, ClipId clip, MeshId mesh, const Clip& c,
                                            uint32_t count) {
  const std::vector<float> keys = some_key_times(c);
  std::vector<gpu::Instance> out;
  for (uint32_t i = 0; i < count; ++i) {
    gpu::Instance inst;
    inst.skeleton = skeleton;
    inst.clip = clip;
    inst.mesh = mesh;
    inst.world = glm::translate(glm::mat4(1.0f), rng.vec3(-20, 20)) * glm::mat4_cast(rng.rotation());
    switch (i % 6) {
      case 0: inst.time = -0.7f; break;
      case 1: inst.time = keys.empty() ? 0.0f : keys[rng.index(uint32_t(keys.size()))]; break;
      case 2: inst.time = float(rng.uniform(0.0, c.duration)); break;
      case 3: inst.time = c.duration + 1.5f; break;
      case 4:
        inst.time = float(rng.uniform(-3.0 * c.duration, 5.0 * c.duration));
        inst.wrap = WrapMode::Loop;
        break;
      case 5:
        inst.time = float(rng.uniform(0.0, 4.0));
        inst.speed = rng.chance(0.5) ? -1.3f : 0.5f;
        inst.wrap = rng.chance(0.5) ? WrapMode::Loop : WrapMode::Clamp;
        break;
    }
    out.push_back(inst);
  }
  return out;
}

class RandomizedConformance : public GpuTest {
 protected:
  // Adds every case's skeleton, clip and mesh to one evaluator and returns one mixed batch
  // (interleaved skeletons, rest-pose and pose-only instances included).
  std::vector<gpu::Instance> build(gpu::Evaluator& ev, const std::vector<RandomCase>& cases, uint32_t seed,
                                   const ClipShape& shape = {}) {
    Random rng(seed);
    std::vector<std::vector<gpu::Instance>> per_case;
    for (const RandomCase& rc : cases) {
      const Skeleton s = random_skeleton(rng, rc.joints, rc.depth, rc.roots, rc.shuffle);
      const Clip c = random_clip(rng, s, shape);
      const SkinnedMesh m = random_mesh(rng, s, rc.vertices, rc.influences, rc.normals, rc.tangents);
      const SkeletonId sid = ev.add_skeleton(s);
      const ClipId cid = ev.add_clip(sid, c);
      const MeshId mid = ev.add_mesh(sid, m);
      auto batch = varied_instances(rng, sid, cid, mid, ev.clip(cid), 12);
      batch[0].clip = kNoClip;  // rest pose
      batch[1].mesh = kNoMesh;  // pose only
      per_case.push_back(std::move(batch));
    }
    std::vector<gpu::Instance> mixed;
    for (size_t k = 0; k < 12; ++k)
      for (auto& b : per_case) mixed.push_back(b[k]);
    return mixed;
  }
};

const std::vector<RandomCase> kCases = {
    {1, 1, 1, 1, 50, false, false},     {7, 4, 2, 3, 200, true, true},       {64, 12, 3, 4, 500, false, false},
    {130, 64, 5, 8, 300, true, false},  {1024, 64, 4, 16, 400, false, true}, {300, 30, 1, 12, 100, true, false},
};

TEST_F(RandomizedConformance, MixedBatchLinearBlend) {
  gpu::Evaluator& ev = make_evaluator();
  const auto batch = build(ev, kCases, 1234);
  expect_pass(gpu::run_conformance(ev, batch));
}

TEST_F(RandomizedConformance, MixedBatchDualQuaternion) {
  gpu::Evaluator& ev = make_evaluator();
  const auto batch = build(ev, kCases, 99);
  gpu::ConformanceOptions o;
  o.frame.skinning = gpu::SkinningMethod::DualQuaternion;
  expect_pass(gpu::run_conformance(ev, batch, o));
}

TEST_F(RandomizedConformance, UniformKeysUseRateLookup) {
  gpu::Evaluator& ev = make_evaluator();
  ClipShape shape;
  shape.uniform_keys = true;
  shape.max_keys = 40;
  const auto batch = build(ev, {{64, 10, 2, 4, 200, false, false}, {200, 40, 3, 6, 100, true, false}}, 7, shape);
  expect_pass(gpu::run_conformance(ev, batch));
}

TEST_F(RandomizedConformance, ManySeeds) {
  for (uint32_t seed = 1; seed <= 4; ++seed) {
    gpu::Evaluator& ev = make_evaluator();
    Random rng(seed * 17);
    std::vector<RandomCase> cases;
    for (int k = 0; k < 4; ++k) {
      const uint32_t joints = 1 + rng.index(1024);
      cases.push_back({joints, 1 + rng.index(64), 1 + rng.index(5), 1 + rng.index(16), 1 + rng.index(300),
                       rng.chance(0.5), rng.chance(0.3)});
    }
    const auto batch = build(ev, cases, seed);
    gpu::ConformanceOptions o;
    o.frame.skinning = seed % 2 ? gpu::SkinningMethod::LinearBlend : gpu::SkinningMethod::DualQuaternion;
    expect_pass(gpu::run_conformance(ev, batch, o));
  }
}

TEST_F(RandomizedConformance, OtherComposeSchemesAgree) {
  for (auto scheme : {gpu::ComposeScheme::InstancePerLaneTwoPass, gpu::ComposeScheme::WorkgroupPerInstance}) {
    gpu::EvaluatorOptions opt;
    opt.compose = scheme;
    gpu::Evaluator& ev = make_evaluator(opt);
    const auto batch = build(ev, kCases, 555);
    expect_pass(gpu::run_conformance(ev, batch));
  }
}

TEST_F(RandomizedConformance, SmallBindingsSplitIntoPasses) {
  gpu::EvaluatorOptions opt;
  opt.max_binding_bytes = 96 * 1024;  // forces many passes; the 1024-joint skeleton still fits one
  gpu::Evaluator& ev = make_evaluator(opt);
  const auto batch = build(ev, kCases, 4321);
  const auto report = gpu::run_conformance(ev, batch);
  expect_pass(report);
  EXPECT_GT(ev.timings().passes, 5u);
}

TEST_F(RandomizedConformance, PoseOnlyBeyond128MiB) {
  // Bindings held to lavapipe's 128 MiB so that the split is exercised on every device (a GPU
  // may allow 4 GiB bindings).
  gpu::EvaluatorOptions opt;
  opt.max_binding_bytes = kBinding128MiB;
  gpu::Evaluator& ev = make_evaluator(opt);
  Random rng(77);
  const Skeleton s = random_skeleton(rng, 1024, 64, 3);
  const Clip c = random_clip(rng, s);
  const SkeletonId sid = ev.add_skeleton(s);
  const ClipId cid = ev.add_clip(sid, c);
  // 2200 instances x 1024 joints x 64 bytes = 137 MiB of joint matrices (> maxStorageBufferRange).
  std::vector<gpu::Instance> batch(2200);
  for (uint32_t i = 0; i < batch.size(); ++i) {
    batch[i].skeleton = sid;
    batch[i].clip = cid;
    batch[i].time = float(i) * 0.01f;
    batch[i].wrap = WrapMode::Loop;
    batch[i].world = glm::translate(glm::mat4(1.0f), glm::vec3(float(i % 40), 0.0f, float(i / 40)));
  }
  gpu::ConformanceOptions o;
  o.frame.skin_vertices = false;
  o.instance_stride = 97;
  const auto report = gpu::run_conformance(ev, batch, o);
  expect_pass(report);
  EXPECT_GE(ev.timings().passes, 2u);
  EXPECT_GT(ev.timings().joints * 64, kBinding128MiB);
  // Instances 2134 and 2231 - 97 lie beyond the first binding's 128 MiB and are among those checked.
  EXPECT_EQ(report.instances_checked, (batch.size() + 96) / 97);
}

TEST_F(RandomizedConformance, TangentsAndManyInfluences) {
  gpu::Evaluator& ev = make_evaluator();
  const auto batch = build(ev, {{40, 8, 1, 16, 500, false, true}, {40, 8, 2, 13, 300, true, true}}, 31337);
  const auto report = gpu::run_conformance(ev, batch);
  expect_pass(report);
  EXPECT_GT(report.tangents.count, 0u);
}

// Every skinning pipeline variant: 1-4 influence texels unrolled, more read at run time, with and
// without normals and tangents, both methods, in one mixed batch.
TEST_F(RandomizedConformance, EverySkinningVariant) {
  for (auto method : {gpu::SkinningMethod::LinearBlend, gpu::SkinningMethod::DualQuaternion}) {
    gpu::Evaluator& ev = make_evaluator();
    const auto batch = build(ev,
                             {{24, 6, 1, 2, 90, false, false, false},
                              {30, 6, 2, 7, 80, true, true},
                              {30, 6, 2, 6, 80, true, true, false},
                              {40, 9, 1, 11, 70, false, false},
                              {48, 9, 1, 15, 60, true, true},
                              {64, 12, 2, 20, 50, false, false},
                              {80, 12, 3, 37, 40, true, true}},
                             4242 + uint32_t(method));
    gpu::ConformanceOptions o;
    o.frame.skinning = method;
    expect_pass(gpu::run_conformance(ev, batch, o));
  }
}

}  // namespace
}  // namespace vkskin::test
