// SPDX-License-Identifier: MIT
// Layer stacks on the GPU (SPEC 9) against cpu::sample_layer_stack: bit-exact single-clip stacks,
// randomized stacks over mixed skeletons (W1, Fox.glb, shuffled random forests) with LBS and DQS
// under every compose scheme, and the loop budget of many layered joints.
#include "vkskin/io/asset.hpp"
#include "test_util.hpp"

#include <cstring>

namespace vkskin::test {
namespace {

using gpu::Instance;

class Layers : public GpuTest {};

bool same_bits(const std::vector<glm::mat4>& a, const std::vector<glm::mat4>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(glm::mat4)) == 0;
}

// A one-layer normal stack of weight 1 without mask is the single clip bit for bit; so is a stack
// whose other layers weigh 0 (the layered kernel takes a single term as sampled).
TEST_F(Layers, SingleTermStacksAreTheSingleClipBitForBit) {
  gpu::Evaluator& ev = make_evaluator();
  const Character w1 = make_w1_character();
  const SkeletonId s = ev.add_skeleton(w1.skeleton);
  const ClipId c = ev.add_clip(s, w1.clip);
  const MeshId m = ev.add_mesh(s, w1.mesh);
  std::vector<Instance> batch = w1_crowd(s, c, m, 3, 5, w1.clip.duration);
  std::vector<Layer> layers;
  for (uint32_t i = 1; i < 3; ++i) {
    batch[i].layer_first = uint32_t(layers.size());
    Layer l{c};
    l.time = batch[0].time;
    l.wrap = WrapMode::Loop;
    layers.push_back(l);
    if (i == 2) {
      Layer zero = l;
      zero.time += 0.7f;
      zero.weight = 0.0f;
      layers.push_back(zero);
      Layer additive = zero;
      additive.mode = LayerMode::Additive;
      layers.push_back(additive);
    }
    batch[i].layer_count = uint32_t(layers.size()) - batch[i].layer_first;
    batch[i].world = batch[0].world;
  }
  ASSERT_TRUE(ev.evaluate(batch, layers, {}).ok());
  const auto single = ev.joint_world(0);
  EXPECT_TRUE(same_bits(single, ev.joint_world(1)));
  EXPECT_TRUE(same_bits(single, ev.joint_world(2)));
  const auto v0 = ev.skinned_vertices(0), v2 = ev.skinned_vertices(2);
  EXPECT_EQ(std::memcmp(v0.positions.data(), v2.positions.data(), v0.positions.size() * sizeof(glm::vec3)), 0);
}

// A single-clip instance gives the same bits in a batch with stacks (layered pipeline) as alone
// (the single-clip pipeline).
TEST_F(Layers, SingleClipInstancesAreUnchangedInALayeredBatch) {
  gpu::Evaluator& ev = make_evaluator();
  const Character w1 = make_w1_character();
  const SkeletonId s = ev.add_skeleton(w1.skeleton);
  const ClipId c = ev.add_clip(s, w1.clip);
  std::vector<Instance> batch = w1_crowd(s, c, kNoMesh, 2, 9, w1.clip.duration);
  ASSERT_TRUE(ev.evaluate(std::span(batch.data(), 1), {}).ok());
  const auto alone = ev.joint_world(0);
  Layer half{c};
  half.weight = 0.5f;
  batch[1].layer_count = 1;
  ASSERT_TRUE(ev.evaluate(batch, std::span(&half, 1), {}).ok());
  EXPECT_TRUE(same_bits(alone, ev.joint_world(0)));
}

// A mask weight of 0 leaves the joint at its rest pose, exactly; the mask is given in the
// caller's joint order of a shuffled skeleton (the evaluator stores it reordered).
TEST_F(Layers, MaskedOffJointsKeepTheirRestAndMasksFollowTheCallersOrder) {
  gpu::Evaluator& ev = make_evaluator();
  Random rng(11);
  const Skeleton sk = random_skeleton(rng, 40, 6, 2, true);
  const SkeletonId s = ev.add_skeleton(sk);
  const ClipId c = ev.add_clip(s, random_clip(rng, sk));
  JointMask mask = build_joint_mask(sk, {{sk.names[7], 1.0f}});
  const MaskId mk = ev.add_mask(s, mask);
  Instance inst{s};
  inst.layer_count = 1;
  Layer l{c};
  l.mask = mk;
  l.time = 0.3f;
  ASSERT_TRUE(ev.evaluate(std::span(&inst, 1), std::span(&l, 1), {}).ok());
  const cpu::LocalPose ref = gpu::reference_local_pose(ev, inst, std::span(&l, 1));
  const std::vector<glm::dmat4> world = cpu::compose(ev.skeleton(s), ref, glm::dmat4(1.0));
  const auto gpu_world = ev.joint_world(0);
  const auto& order = ev.joint_order(s);
  for (size_t j = 0; j < sk.joint_count(); ++j) {
    EXPECT_LE(gpu::matrix_error(world[order[j]], glm::dmat4(gpu_world[j])), 1e-5) << "joint " << j;
  }
  // The mask really cuts: the masked stack differs from the unmasked clip somewhere.
  const cpu::LocalPose full = cpu::sample_clip(ev.skeleton(s), &ev.clip(c), 0.3, WrapMode::Clamp);
  double moved = 0.0;
  for (size_t j = 0; j < sk.joint_count(); ++j) moved = std::max(moved, glm::length(full.translation[j] - ref.translation[j]));
  EXPECT_GT(moved, 1e-3);
}

struct Pool {
  SkeletonId skeleton;
  MeshId mesh;
  std::vector<ClipId> clips;
  std::vector<MaskId> masks;
  std::vector<ReferenceId> references;
  std::vector<float> durations;
};

// Random stacks of 1-8 layers: weights 0, 1 or between, masks with fractional weights or none,
// additive layers with the default or an explicit reference, clamp or loop, speeds of both signs.
void random_stacks(Random& rng, const std::vector<Pool>& pools, uint32_t count, std::vector<Instance>& batch,
                   std::vector<Layer>& layers) {
  for (uint32_t i = 0; i < count; ++i) {
    const Pool& p = pools[i % pools.size()];
    Instance inst{p.skeleton};
    inst.mesh = p.mesh;
    inst.world = glm::translate(glm::mat4(1.0f), glm::vec3(float(i), 0.0f, 0.5f * float(i % 3)));
    inst.layer_first = uint32_t(layers.size());
    inst.layer_count = 1 + rng.index(8);
    for (uint32_t k = 0; k < inst.layer_count; ++k) {
      Layer l;
      const uint32_t ci = rng.index(uint32_t(p.clips.size()));
      l.clip = p.clips[ci];
      const double u = rng.uniform();
      l.weight = u < 0.2 ? 0.0f : u < 0.4 ? 1.0f : float(rng.uniform(0.05, 1.0));
      if (rng.chance(0.5)) l.mask = p.masks[rng.index(uint32_t(p.masks.size()))];
      if (rng.chance(0.35)) {
        l.mode = LayerMode::Additive;
        if (rng.chance(0.5)) l.reference = p.references[rng.index(uint32_t(p.references.size()))];
      }
      l.wrap = rng.chance(0.5) ? WrapMode::Loop : WrapMode::Clamp;
      l.time = float(rng.uniform(-0.3, 1.3) * p.durations[ci]);
      l.speed = rng.chance(0.7) ? 1.0f : float(rng.uniform(-1.5, 1.5));
      layers.push_back(l);
    }
    batch.push_back(inst);
  }
}

JointMask random_mask(Random& rng, const Skeleton& s) {
  std::vector<MaskEntry> entries;
  const uint32_t n = 1 + rng.index(4);
  std::vector<uint32_t> used;
  for (uint32_t e = 0; e < n; ++e) {
    const uint32_t j = rng.index(uint32_t(s.joint_count()));
    if (std::find(used.begin(), used.end(), j) != used.end()) continue;
    used.push_back(j);
    entries.push_back({s.names[j], e == 0 ? 1.0f : float(rng.uniform(0.0, 1.0))});
  }
  return build_joint_mask(s, entries);
}

Pool add_pool(gpu::Evaluator& ev, Random& rng, const Skeleton& s, const std::vector<Clip>& clips, const SkinnedMesh& mesh) {
  Pool p;
  p.skeleton = ev.add_skeleton(s);
  p.mesh = ev.add_mesh(p.skeleton, mesh);
  for (const Clip& c : clips) {
    p.clips.push_back(ev.add_clip(p.skeleton, c));
    p.durations.push_back(std::max(c.duration, 0.1f));
  }
  for (int k = 0; k < 3; ++k) p.masks.push_back(ev.add_mask(p.skeleton, random_mask(rng, s)));
  for (size_t k = 0; k < clips.size(); ++k) {
    p.references.push_back(ev.add_reference_pose(p.clips[k], rng.uniform(0.0, clips[k].duration)));
  }
  return p;
}

void mixed_batch_case(gpu::Evaluator& ev, gpu::SkinningMethod method, uint32_t seed) {
  Random rng(seed);
  std::vector<Pool> pools;
  const Character w1 = make_w1_character();
  // A second dense clip on W1, STEP: stacks of W1's LINEAR clip alone run the dense LINEAR loop,
  // stacks with the STEP one the dense loop, the random forest's clips the generic one.
  Clip w1_step = w1.clip;
  w1_step.name = "w1 step";
  for (JointTracks& jt : w1_step.joints) {
    jt.translation.interpolation = jt.rotation.interpolation = jt.scale.interpolation = Interpolation::Step;
  }
  pools.push_back(add_pool(ev, rng, w1.skeleton, {w1.clip, w1.clip, w1.clip, w1_step}, w1.mesh));
  const io::Asset fox = io::load_gltf(std::string(VKSKIN_MODELS_DIR) + "/Fox.glb");
  pools.push_back(add_pool(ev, rng, fox.skeleton, fox.clips, fox.meshes[0]));
  const Skeleton forest = random_skeleton(rng, 30, 7, 3, true);
  std::vector<Clip> forest_clips;
  for (int k = 0; k < 3; ++k) forest_clips.push_back(random_clip(rng, forest));
  pools.push_back(add_pool(ev, rng, forest, forest_clips, random_mesh(rng, forest, 50, 5)));
  std::vector<Instance> batch;
  std::vector<Layer> layers;
  random_stacks(rng, pools, 48, batch, layers);
  // Plain single-clip instances in the same layered batch.
  for (uint32_t i = 0; i < 4; ++i) {
    Instance plain{pools[i % 3].skeleton, pools[i % 3].clips[0], pools[i % 3].mesh, 0.37f * float(i)};
    batch.push_back(plain);
  }
  gpu::ConformanceOptions o;
  o.frame.skinning = method;
  const gpu::ConformanceReport r = gpu::run_conformance(ev, batch, layers, o);
  expect_pass(r);
  EXPECT_EQ(r.instances_checked, batch.size());
}

TEST_F(Layers, RandomStacksMixedSkeletonsLinearBlend) {
  gpu::Evaluator& ev = make_evaluator();
  for (uint32_t seed : {1u, 2u, 3u}) mixed_batch_case(ev, gpu::SkinningMethod::LinearBlend, seed);
}

TEST_F(Layers, RandomStacksMixedSkeletonsDualQuaternion) {
  gpu::Evaluator& ev = make_evaluator();
  mixed_batch_case(ev, gpu::SkinningMethod::DualQuaternion, 4);
}

TEST_F(Layers, RandomStacksEveryComposeScheme) {
  for (auto scheme : {gpu::ComposeScheme::InstancePerLaneTwoPass, gpu::ComposeScheme::WorkgroupPerInstance}) {
    SCOPED_TRACE("scheme " + std::to_string(int(scheme)));
    gpu::EvaluatorOptions eo;
    eo.compose = scheme;
    gpu::Evaluator& ev = make_evaluator(eo);
    mixed_batch_case(ev, gpu::SkinningMethod::LinearBlend, 5);
  }
}

// Opposite-hemisphere keys: a layer whose quaternions are stored negated blends as the same
// rotation (sign alignment against the first term).
TEST_F(Layers, NegatedQuaternionsBlendAsTheSameRotation) {
  gpu::Evaluator& ev = make_evaluator();
  const Character w1 = make_w1_character();
  Clip negated = w1.clip;
  for (JointTracks& jt : negated.joints) {
    std::vector<glm::quat> v(jt.rotation.values.begin(), jt.rotation.values.end());
    for (glm::quat& q : v) q = -q;
    jt.rotation.values = v;
  }
  const SkeletonId s = ev.add_skeleton(w1.skeleton);
  const ClipId c = ev.add_clip(s, w1.clip);
  const ClipId n = ev.add_clip(s, negated);
  Instance inst{s};
  inst.layer_count = 2;
  Layer a{c}, b{n};
  a.time = b.time = 0.4f;
  a.weight = 0.5f;
  b.weight = 0.5f;
  const Layer stack[2] = {a, b};
  const gpu::ConformanceReport r = gpu::run_conformance(ev, std::span(&inst, 1), stack, {});
  expect_pass(r);
}

}  // namespace
}  // namespace vkskin::test
