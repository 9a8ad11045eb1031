// SPDX-License-Identifier: MIT
// vkskin_pose_ab: a same-process A/B of two builds of the pose kernel (shaders/pose.comp, the
// packed-store build that lavapipe runs) on W4 (SPEC 12: 10,000 W1 skeletons, 4 layers each, the
// LAYERED pipeline). Three evaluators on one device: W2 (built-in kernel, single clip) as the
// per-joint reference, W4 with SPIR-V A and W4 with B, run in turn each frame (W2 A B, then W2 B A,
// ...). It prints the pose-stage GPU time medians, the median and quartiles of the per-frame ratio
// B/A, and each side's W4 / W2 ratio (same joints: bench's `ratio_to_W2`), frame by frame.
//
//   vkskin_pose_ab [--frames N] A.spv|- B.spv|-
//
// "-" is the built-in kernel. A variant must be compiled as pose_packed is:
//   glslangValidator -V --target-env vulkan1.2 -DPACKED_WORLD_STORES -Ishaders -o B.spv EDITED/pose.comp
// keeping pose.comp's bindings, push constants and specialization constants.
#include "vkskin/gpu/evaluator.hpp"
#include "vkskin/model/w1.hpp"
#include "vkskin/vk/context.hpp"

#include "app/workload_w4.hpp"
#include "bench/spirv_swap.hpp"
#include "shaders/embedded.hpp"

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace vkskin::bench {
std::span<const uint32_t> swapped_kernel() { return shaders::pose_packed; }
}  // namespace vkskin::bench

int main(int argc, char** argv) {
  using namespace vkskin;
  try {
    int frames = 20;
    std::vector<std::string> spv;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--frames" && i + 1 < argc) {
        frames = std::stoi(argv[++i]);
      } else {
        spv.push_back(a);
      }
    }
    if (spv.size() != 2 || frames < 1) {
      std::fprintf(stderr, "usage: vkskin_pose_ab [--frames N] A.spv|- B.spv|-\n");
      return 2;
    }
    constexpr uint32_t kCharacters = 10000;
    vk::Context ctx;
    const Character w1 = make_w1_character();
    const double duration = w1.clip.duration;
    // ev[0], ev[1]: W4 with A and B; ev[2]: W2.
    std::unique_ptr<gpu::Evaluator> ev[3];
    std::vector<gpu::Instance> batch[3];
    std::vector<Layer> layers[3];
    MaskId masks[3][2] = {};
    ClipId clips[3] = {};
    const std::vector<JointMask> w4_masks = app::w4_masks(w1.skeleton);
    gpu::FrameOptions fo;
    fo.skin_vertices = false;
    auto run = [&](int k, uint32_t frame) {
      for (uint32_t c = 0; c < kCharacters; ++c) batch[k][c].time = float(w1_instance_time(c, frame, duration));
      if (k < 2) app::w4_records(clips[k], masks[k], kCharacters, frame, duration, layers[k]);
      const gpu::Status st = ev[k]->evaluate(batch[k], layers[k], fo);
      if (!st.ok()) throw std::runtime_error(gpu::describe(st));
      const gpu::FrameTimings& t = ev[k]->timings();
      return t.sample_ms + t.compose_ms;
    };
    for (int k = 0; k < 3; ++k) {
      bench::set_replacement(k == 2 || spv[k] == "-" ? std::vector<uint32_t>{} : bench::read_spirv(spv[k]));
      ev[k] = std::make_unique<gpu::Evaluator>(ctx);
      const SkeletonId s = ev[k]->add_skeleton(w1.skeleton);
      clips[k] = ev[k]->add_clip(s, w1.clip);
      batch[k].resize(kCharacters);
      for (uint32_t c = 0; c < kCharacters; ++c) {
        batch[k][c] = {s, clips[k], kNoMesh, float(w1_instance_time(c, 0, duration)), 1.0f, WrapMode::Loop,
                       w1_instance_world(c, kCharacters)};
      }
      if (k < 2) {
        for (int m = 0; m < 2; ++m) masks[k][m] = ev[k]->add_mask(s, w4_masks[m]);
        layers[k].resize(size_t(kCharacters) * app::kW4LayersPerCharacter);
        for (uint32_t c = 0; c < kCharacters; ++c) {
          batch[k][c].layer_first = c * app::kW4LayersPerCharacter;
          batch[k][c].layer_count = app::kW4LayersPerCharacter;
        }
      }
      // Creates the pipelines (the layered one at the first layered frame, with this evaluator's
      // code) and JIT-compiles them.
      for (uint32_t f = 0; f < 2; ++f) run(k, f);
    }
    bench::set_replacement({});
    std::vector<double> ms[3], ratio, to_w2[2];
    for (int f = 0; f < frames; ++f) {
      const uint32_t frame = 2 + uint32_t(f);
      ms[2].push_back(run(2, frame));
      for (int j = 0; j < 2; ++j) {
        const int k = f % 2 == 0 ? j : 1 - j;
        ms[k].push_back(run(k, frame));
      }
      ratio.push_back(ms[1].back() / ms[0].back());
      for (int k = 0; k < 2; ++k) to_w2[k].push_back(ms[k].back() / ms[2].back());
    }
    const bench::Spread r = bench::spread(ratio);
    std::printf("W4, %d frames: pose stage A %.2f ms, B %.2f ms, W2 %.2f ms (medians); B/A median %.3f, quartiles "
                "%.3f-%.3f; W4/W2 A %.2f, B %.2f\n",
                frames, bench::median(ms[0]), bench::median(ms[1]), bench::median(ms[2]), r.median, r.low, r.high,
                bench::median(to_w2[0]), bench::median(to_w2[1]));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: vkskin_pose_ab: %s\n", e.what());
    return 1;
  }
}
