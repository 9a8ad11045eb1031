// SPDX-License-Identifier: MIT
// vkskin_shader_ab: a same-process A/B of two builds of the skinning kernel (shaders/skin.comp) on
// W1 (or W6 with --w6: W1 with 32 morph targets, 8 non-zero per character). Two evaluators on one device, one skinning with SPIR-V A and one with B, evaluate the same
// 1024-character frame alternately (A B, then B A, ...); per pair the ratio of their skin-stage
// GPU times. Neighbouring frames of one process see the same machine load, so on the shared
// 2-core machine the ratio's quartiles stay within a few percent where two processes alternated
// by bench/ab.sh spread by tens of percent (docs/measuring.md).
//
//   vkskin_shader_ab [--dqs | --lbs-vs-dqs] [--skin-matrices] [--w6] [--cull [X]] [--uncull-b] [--frames N] A.spv|- B.spv|-
//
// --cull runs culled frames (the CULLED pipelines, W5's case): the characters' grid places are
// shuffled over the instances (a fixed permutation), so that, as in W5's random crowd, the
// culled ones are spread over every chunk, and one plane x >= X m (default 13; the others far
// away) keeps 832 of the 1024 (the visible count is printed; X = -100 keeps all). --uncull-b
// runs B's evaluator unculled: the culled pipeline against the unculled one in one process.
//
// --lbs-vs-dqs skins A with linear blend and B with dual quaternions (issue 17's DQS / LBS ratio in
// one process). --skin-matrices swaps shaders/skin_matrices.comp instead of skin.comp (its time is
// in the frame's, not the skin stage's). Besides the skin stage's, per-pair ratios of the frame's
// GPU time, of the rest (pose stage, skinning matrices) and of the process's CPU time are printed.
//
// "-" is the built-in kernel. A variant is compiled by hand, e.g.
//   glslangValidator -V --target-env vulkan1.2 -Ishaders -o /tmp/b.spv /tmp/variant/skin.comp
// It must keep skin.comp's bindings, push constants and specialization constants.
#include "vkskin/gpu/evaluator.hpp"
#include "vkskin/model/w1.hpp"
#include "vkskin/vk/context.hpp"

#include "app/workload_w6.hpp"
#include "shaders/embedded.hpp"

#include "bench/spirv_swap.hpp"

#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace vkskin::bench {
namespace {
bool swap_skin_matrices = false;  // --skin-matrices
}
std::span<const uint32_t> swapped_kernel() { return swap_skin_matrices ? shaders::skin_matrices : shaders::skin; }
}  // namespace vkskin::bench

namespace {
// CPU time of the whole process (lavapipe's worker threads included): a frame's work, without the
// time its threads waited for a core on a loaded machine.
double process_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
}
}  // namespace

int main(int argc, char** argv) {
  using namespace vkskin;
  try {
    bool dqs = false, lbs_vs_dqs = false, w6 = false, cull = false, uncull_b = false;
    double cull_x = 13.0;
    int frames = 30;
    std::vector<std::string> spv;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--dqs") {
        dqs = true;
      } else if (a == "--lbs-vs-dqs") {
        lbs_vs_dqs = true;
      } else if (a == "--skin-matrices") {
        bench::swap_skin_matrices = true;
      } else if (a == "--w6") {
        w6 = true;
      } else if (a == "--uncull-b") {
        uncull_b = true;
      } else if (a == "--cull") {
        cull = true;
        // An optional number follows (X may be negative: -100 keeps every instance).
        char* end = nullptr;
        const double x = i + 1 < argc ? std::strtod(argv[i + 1], &end) : 0.0;
        if (end != nullptr && end != argv[i + 1] && *end == '\0') {
          cull_x = x;
          ++i;
        }
      } else if (a == "--frames" && i + 1 < argc) {
        frames = std::stoi(argv[++i]);
      } else {
        spv.push_back(a);
      }
    }
    if (spv.size() != 2 || frames < 1) {
      std::fprintf(stderr, "usage: vkskin_shader_ab [--dqs | --lbs-vs-dqs] [--skin-matrices] [--w6] [--cull [X]] [--uncull-b] "
                   "[--frames N] A.spv|- B.spv|-\n");
      return 2;
    }
    vk::Context ctx;
    const Character w1 = make_w1_character();
    const SkinnedMesh mesh = w6 ? app::w6_mesh(w1.mesh) : w1.mesh;
    gpu::FrameOptions fo;
    if (dqs) fo.skinning = gpu::SkinningMethod::DualQuaternion;
    std::vector<float> morph_weights;
    if (w6) {
      app::w6_weights(1024, 0, w1.clip.duration, morph_weights);
      fo.morph_weights = morph_weights;
    }
    gpu::FrameOptions fo_b = fo;  // B's: unculled with --uncull-b, dual quaternion with --lbs-vs-dqs
    if (lbs_vs_dqs) fo_b.skinning = gpu::SkinningMethod::DualQuaternion;
    std::unique_ptr<gpu::Evaluator> ev[2];
    std::vector<gpu::Instance> batch(1024);
    std::vector<size_t> place(batch.size());
    std::iota(place.begin(), place.end(), size_t(0));
    if (cull) {
      std::mt19937 rng(5);
      std::shuffle(place.begin(), place.end(), rng);
      fo.cull = true;
      for (cpu::Plane& p : fo.frustum.planes) p = {{0.0, 1.0, 0.0}, 1e6};
      fo.frustum.planes[0] = {{1.0, 0.0, 0.0}, -cull_x};
      if (!uncull_b) {
        fo_b.cull = true;
        fo_b.frustum = fo.frustum;
      }
    }
    for (int k = 0; k < 2; ++k) {
      bench::set_replacement(spv[k] == "-" ? std::vector<uint32_t>{} : bench::read_spirv(spv[k]));
      ev[k] = std::make_unique<gpu::Evaluator>(ctx);
      const SkeletonId s = ev[k]->add_skeleton(w1.skeleton);
      const ClipId c = ev[k]->add_clip(s, w1.clip);
      const MeshId m = ev[k]->add_mesh(s, mesh);
      for (uint32_t i = 0; i < batch.size(); ++i) {
        batch[i] = {s, c, m, float(w1_instance_time(i, 0, w1.clip.duration)), 1.0f, WrapMode::Loop,
                    w1_instance_world(place[i], batch.size())};
        if (w6) batch[i].morph_first = i * app::kW6Targets;
      }
      // Creates the method's skinning pipelines (with this evaluator's code) and JIT-compiles them.
      for (int f = 0; f < 2; ++f) {
        const gpu::Status st = ev[k]->evaluate(batch, k == 1 ? fo_b : fo);
        if (!st.ok()) throw std::runtime_error(gpu::describe(st));
      }
    }
    bench::set_replacement({});
    std::vector<double> ms[2], total_ms[2], rest_ms[2], cpu_ms[2], ratio, total_ratio, rest_ratio, cpu_ratio;
    uint32_t redone[2] = {0, 0}, visible = 0;
    for (int f = 0; f < frames; ++f) {
      for (int j = 0; j < 2; ++j) {
        const int k = f % 2 == 0 ? j : 1 - j;
        const double cpu_before = process_cpu_ms();
        const gpu::Status st = ev[k]->evaluate(batch, k == 1 ? fo_b : fo);
        if (!st.ok()) throw std::runtime_error(gpu::describe(st));
        cpu_ms[k].push_back(process_cpu_ms() - cpu_before);
        ms[k].push_back(ev[k]->timings().skin_ms);
        total_ms[k].push_back(ev[k]->timings().gpu_total_ms);
        rest_ms[k].push_back(total_ms[k].back() - ms[k].back());
        redone[k] = ev[k]->timings().redone_rows;
        visible = ev[k]->timings().visible_instances;
      }
      ratio.push_back(ms[1].back() / ms[0].back());
      total_ratio.push_back(total_ms[1].back() / total_ms[0].back());
      rest_ratio.push_back(rest_ms[1].back() / rest_ms[0].back());
      cpu_ratio.push_back(cpu_ms[1].back() / cpu_ms[0].back());
    }
    const bench::Spread r = bench::spread(ratio), rt = bench::spread(total_ratio), rr = bench::spread(rest_ratio),
                        rc = bench::spread(cpu_ratio);
    std::printf("%s %s, %d frame pairs: skin stage A %.2f ms, B %.2f ms (medians); B/A median %.3f, quartiles %.3f-%.3f; "
                "redone rows A %u, B %u; visible %u of %zu\n",
                w6 ? "W6" : "W1", lbs_vs_dqs ? "A linear blend, B dual quaternion" : (dqs ? "dual quaternion" : "linear blend"),
                frames, bench::median(ms[0]), bench::median(ms[1]), r.median, r.low, r.high, redone[0], redone[1],
                cull ? visible : uint32_t(batch.size()), batch.size());
    std::printf("  frame GPU time A %.2f ms, B %.2f ms (medians); B/A median %.3f, quartiles %.3f-%.3f\n",
                bench::median(total_ms[0]), bench::median(total_ms[1]), rt.median, rt.low, rt.high);
    std::printf("  the rest (pose stage, skinning matrices) A %.2f ms, B %.2f ms (medians); B/A median %.3f, quartiles %.3f-%.3f\n",
                bench::median(rest_ms[0]), bench::median(rest_ms[1]), rr.median, rr.low, rr.high);
    std::printf("  process CPU time per frame A %.2f ms, B %.2f ms (medians); B/A median %.3f, quartiles %.3f-%.3f\n",
                bench::median(cpu_ms[0]), bench::median(cpu_ms[1]), rc.median, rc.low, rc.high);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: vkskin_shader_ab: %s\n", e.what());
    return 1;
  }
}
