// W1 / W2 frame timings on the current device (printed; run with --gtest_filter=Perf.* -s), the
// two composition schemes compared, and W1's 164 MB vertex output split over bindings.
#include "test_util.hpp"

#include <algorithm>

namespace vkskin::test {
namespace {

struct Median {
  std::vector<double> v;
  double get() {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
  }
};

std::vector<gpu::Instance> crowd(uint32_t s, uint32_t c, uint32_t m, size_t n, size_t frame, double duration) {
  std::vector<gpu::Instance> out(n);
  for (size_t i = 0; i < n; ++i) {
    out[i] = {s, c, m, float(w1_instance_time(i, frame, duration)), 1.0f, WrapMode::Loop, w1_instance_world(i, n)};
  }
  return out;
}

class Perf : public GpuTest {};

TEST_F(Perf, W1FullCrowd) {
  gpu::Evaluator& ev = make_evaluator();
  const Character w1 = make_w1_character();
  const uint32_t s = ev.add_skeleton(w1.skeleton);
  const uint32_t c = ev.add_clip(s, w1.clip);
  const uint32_t m = ev.add_mesh(s, w1.mesh);
  for (auto method : {gpu::SkinningMethod::LinearBlend, gpu::SkinningMethod::DualQuaternion}) {
    gpu::FrameOptions fo;
    fo.skinning = method;
    Median sample, compose, skin, wall;
    for (size_t frame = 0; frame < 6; ++frame) {
      const auto batch = crowd(s, c, m, 1024, frame, w1.clip.duration);
      ASSERT_TRUE(ev.evaluate(batch, fo).ok());
      if (frame == 0) continue;  // growth frame
      const auto& t = ev.timings();
      sample.v.push_back(t.sample_ms);
      compose.v.push_back(t.compose_ms);
      skin.v.push_back(t.skin_ms);
      wall.v.push_back(t.wall_ms);
    }
    const double skin_ms = skin.get();
    std::printf("W1 %s on %s: sample %.2f ms, compose %.2f ms, skin %.2f ms (%.1f M vertices/s), frame wall %.2f ms, "
                "%u passes, %.1f MB device memory\n",
                method == gpu::SkinningMethod::LinearBlend ? "LBS" : "DQS", ctx->device_name().c_str(), sample.get(),
                compose.get(), skin_ms, 5120000.0 / skin_ms / 1e3, wall.get(), ev.timings().passes,
                double(ev.device_memory_bytes()) / 1e6);
    // 5.12 M vertices x 32 bytes = 164 MB: more than one 128 MiB storage binding.
    EXPECT_GE(ev.timings().passes, 2u);
    gpu::ConformanceOptions o;
    o.frame = fo;
    o.instance_stride = 61;  // includes instances in the second pass
    expect_pass(gpu::run_conformance(ev, crowd(s, c, m, 1024, 9, w1.clip.duration), o));
  }
}

TEST_F(Perf, W2PoseOnlyAndComposeSchemes) {
  const Character w1 = make_w1_character();
  for (auto scheme : {gpu::ComposeScheme::InstancePerLane, gpu::ComposeScheme::InstancePerLaneTwoPass,
                      gpu::ComposeScheme::WorkgroupPerInstance}) {
    gpu::EvaluatorOptions eo;
    eo.compose = scheme;
    gpu::Evaluator& ev = make_evaluator(eo);
    const uint32_t s = ev.add_skeleton(w1.skeleton);
    const uint32_t c = ev.add_clip(s, w1.clip);
    gpu::FrameOptions fo;
    fo.skin_vertices = false;
    Median sample, compose, wall;
    for (size_t frame = 0; frame < 6; ++frame) {
      const auto batch = crowd(s, c, gpu::kNoMesh, 10000, frame, w1.clip.duration);
      ASSERT_TRUE(ev.evaluate(batch, fo).ok());
      if (frame == 0) continue;
      sample.v.push_back(ev.timings().sample_ms);
      compose.v.push_back(ev.timings().compose_ms);
      wall.v.push_back(ev.timings().wall_ms);
    }
    const double sm = sample.get(), cm = compose.get();
    std::printf("W2 %s: sample %.2f ms, compose %.2f ms, pose %.1f M joints/s, frame wall %.2f ms\n",
                scheme == gpu::ComposeScheme::InstancePerLane          ? "instance-per-lane fused"
                : scheme == gpu::ComposeScheme::InstancePerLaneTwoPass ? "instance-per-lane two-pass"
                                                                       : "workgroup-per-instance+barriers",
                sm, cm, 640000.0 / (sm + cm) / 1e3, wall.get());
    gpu::ConformanceOptions o;
    o.frame = fo;
    o.instance_stride = 499;
    expect_pass(gpu::run_conformance(ev, crowd(s, c, gpu::kNoMesh, 10000, 3, w1.clip.duration), o));
  }
}

}  // namespace
}  // namespace vkskin::test
