// SPDX-License-Identifier: MIT
// The full W1 and W2 workloads (SPEC 5) through the evaluator, held to the CPU reference on
// instances spread over the batch. W1's 164 MB of vertex output crosses one 128 MiB storage
// binding, so this is also the split-batch test at real size. Timings live in `vkskin bench`.
#include "test_util.hpp"

namespace vkskin::test {
namespace {

class Workloads : public GpuTest {};

TEST_F(Workloads, W1FullCrowdBothSkinningMethods) {
  // Bindings held to lavapipe's 128 MiB so that the split happens on every device.
  gpu::EvaluatorOptions opt;
  opt.max_binding_bytes = kBinding128MiB;
  gpu::Evaluator& ev = make_evaluator(opt);
  const Character w1 = make_w1_character();
  const SkeletonId s = ev.add_skeleton(w1.skeleton);
  const ClipId c = ev.add_clip(s, w1.clip);
  const MeshId m = ev.add_mesh(s, w1.mesh);
  for (auto method : {gpu::SkinningMethod::LinearBlend, gpu::SkinningMethod::DualQuaternion}) {
    gpu::ConformanceOptions o;
    o.frame.skinning = method;
    o.instance_stride = 61;  // includes instances in the second pass
    const auto report = gpu::run_conformance(ev, w1_crowd(s, c, m, 1024, 9, w1.clip.duration), o);
    expect_pass(report);
    // 5.12 M vertices x 32 bytes = 164 MB: more than one 128 MiB storage binding.
    EXPECT_GE(ev.timings().passes, 2u);
    EXPECT_EQ(ev.timings().vertices, 1024u * 5000u);
  }
}

TEST_F(Workloads, W2PoseOnlyEveryComposeScheme) {
  const Character w1 = make_w1_character();
  for (auto scheme : {gpu::ComposeScheme::InstancePerLane, gpu::ComposeScheme::InstancePerLaneTwoPass,
                      gpu::ComposeScheme::WorkgroupPerInstance}) {
    gpu::EvaluatorOptions eo;
    eo.compose = scheme;
    gpu::Evaluator& ev = make_evaluator(eo);
    const SkeletonId s = ev.add_skeleton(w1.skeleton);
    const ClipId c = ev.add_clip(s, w1.clip);
    gpu::ConformanceOptions o;
    o.frame.skin_vertices = false;
    o.instance_stride = 499;
    expect_pass(gpu::run_conformance(ev, w1_crowd(s, c, kNoMesh, 10000, 3, w1.clip.duration), o));
    EXPECT_EQ(ev.timings().joints, 10000u * 64u);
    EXPECT_EQ(ev.timings().vertices, 0u);
  }
}

}  // namespace
}  // namespace vkskin::test
