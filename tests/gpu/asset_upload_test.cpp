// SPDX-License-Identifier: MIT
// Asset loading cost (SPEC 8: a file with K clips costs O(total keys)): uploads are append-only
// with doubling capacity, and key arrays equal in content are stored once, evaluator-wide.
#include "test_util.hpp"

namespace vkskin::test {
namespace {

class AssetUpload : public GpuTest {};

// 300 clips of the W1 character, each with its own values: every clip's keys are uploaded a
// bounded number of times (doubling copies each byte at most ~2 times in all), never once per
// later clip; clips added early and late still sample right.
TEST_F(AssetUpload, ManyClipsUploadEachKeyABoundedNumberOfTimes) {
  gpu::EvaluatorOptions o;
  o.warm_pipelines = false;
  gpu::Evaluator& ev = make_evaluator(o);
  const Character w1 = make_w1_character();
  const SkeletonId s = ev.add_skeleton(w1.skeleton);
  const uint64_t after_skeleton = ev.asset_upload_bytes();
  Clip c = w1.clip;
  std::vector<ClipId> ids;
  for (int k = 0; k < 300; ++k) {
    for (JointTracks& jt : c.joints)
      for (size_t i = 0; i < jt.translation.values.size(); ++i) jt.translation.values[i].x += 1e-4f;
    ids.push_back(ev.add_clip(s, c));
  }
  uint64_t values = 0;
  for (const JointTracks& jt : c.joints) values += 16 * (jt.translation.values.size() + jt.rotation.values.size() + jt.scale.values.size());
  const uint64_t per_clip = values + 32 * 3 * c.joints.size();  // values + track descriptors; times shared
  const uint64_t uploaded = ev.asset_upload_bytes() - after_skeleton;
  std::printf("300 clips: %.1f MB uploaded for %.1f MB of clips\n", uploaded / 1e6, 300.0 * per_clip / 1e6);
  EXPECT_LT(uploaded, 4 * 300 * per_clip);
  const MeshId m = ev.add_mesh(s, w1.mesh);
  for (ClipId clip : {ids.front(), ids[150], ids.back()}) {
    expect_pass(gpu::run_conformance(ev, w1_crowd(s, clip, m, 8, 3, w1.clip.duration)));
  }
}

// A sampler shared by every channel (a 1,200-channel glTF animating all nodes alike): the keys
// are stored once, not once per channel; the clip still samples right.
TEST_F(AssetUpload, SharedKeysAreStoredOnce) {
  gpu::Evaluator& ev = make_evaluator();
  Random rng(12);
  const Skeleton sk = random_skeleton(rng, 400, 10, 2);
  const SkeletonId s = ev.add_skeleton(sk);
  const auto rot = random_track<glm::quat>(rng, Interpolation::Linear, 500, false, [&](uint32_t, glm::quat) { return rng.rotation(); });
  const auto tr = random_track<glm::vec3>(rng, Interpolation::Linear, 500, false, [&](uint32_t, glm::vec3) { return rng.vec3(-0.2, 0.2); });
  Clip c;
  c.name = "shared sampler";
  c.joints.resize(sk.joint_count());
  for (JointTracks& jt : c.joints) {
    jt.rotation = rot;
    jt.translation = tr;
    jt.translation.times = rot.times;  // one sampler: one input accessor
    jt.scale = tr;
    jt.scale.times = rot.times;
    for (size_t i = 0; i < jt.scale.values.size(); ++i) jt.scale.values[i] = glm::vec3(1.0f) + jt.scale.values[i] * 0.1f;
  }
  const uint64_t before = ev.asset_upload_bytes();
  const ClipId cid = ev.add_clip(s, c);
  const uint64_t uploaded = ev.asset_upload_bytes() - before;
  // 3 value arrays and one time array of 500 keys, plus 2 descriptor texels per track.
  const uint64_t expected = 3 * 500 * 16 + 500 * 4 + 1200 * 32;
  std::printf("shared sampler: %llu bytes uploaded (%llu expected, %llu without sharing)\n", (unsigned long long)uploaded,
              (unsigned long long)expected, (unsigned long long)(1200 * 500 * 20));
  EXPECT_LE(uploaded, 2 * expected + 4096);
  const MeshId mid = ev.add_mesh(s, random_mesh(rng, sk, 200, 4));
  std::vector<gpu::Instance> batch(5);
  for (uint32_t i = 0; i < batch.size(); ++i) {
    batch[i].skeleton = s;
    batch[i].clip = cid;
    batch[i].mesh = mid;
    batch[i].time = 0.37f * float(i * i);
  }
  expect_pass(gpu::run_conformance(ev, batch));
}

}  // namespace
}  // namespace vkskin::test
