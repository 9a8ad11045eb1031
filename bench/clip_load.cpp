// SPDX-License-Identifier: MIT
// Times loading many clips into one evaluator (SPEC 8: K clips must cost O(total keys)): the W1
// skeleton and K variants of the W1 clip (64 joints x 3 tracks x 61 keys, values perturbed per
// clip so that nothing is shared). Usage: vkskin_clip_load K [K...]; prints seconds per K.
// Built against the library of any revision with the same API, it compares before and after.
#include "vkskin/gpu/evaluator.hpp"
#include "vkskin/model/w1.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
  using namespace vkskin;
  vk::Context ctx;
  const Character w1 = make_w1_character();
  for (int a = 1; a < argc; ++a) {
    const int k_count = std::atoi(argv[a]);
    gpu::EvaluatorOptions o;
    o.warm_pipelines = false;
    gpu::Evaluator ev(ctx, o);
    const SkeletonId s = ev.add_skeleton(w1.skeleton);
    Clip c = w1.clip;
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < k_count; ++k) {
      for (JointTracks& jt : c.joints)
        for (size_t i = 0; i < jt.translation.values.size(); ++i) jt.translation.values[i].x += 1e-6f;
      ev.add_clip(s, c);
    }
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("%d clips: %.3f s (%.1f MB of assets on the device)\n", k_count, sec, ev.device_memory_bytes() / 1e6);
  }
  return 0;
}
