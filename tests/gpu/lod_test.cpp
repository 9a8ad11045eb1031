// SPDX-License-Identifier: MIT
// Animation LOD by distance (FrameOptions::lod; docs/gpu.md, "Culling and LOD"): which instances update
// in which frame, their joints and vertices bit for bit those of their last update, and the error
// against the exact frame on the W1 clip held to docs/gpu.md's bound (Culling and LOD): the largest vertex speed of
// the clip (CPU reference) times the lag.
#include "vkskin/cpu/reference.hpp"
#include "test_util.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace vkskin {
namespace {

constexpr double kFps = 30.0;

// The largest vertex speed of the W1 mesh over its clip (world = identity; speeds are the same
// under the grid's translations): central differences at 1/480 s over the whole clip.
double max_vertex_speed(const Character& w1) {
  const double h = 1.0 / 480.0;
  double best = 0.0;
  std::vector<glm::dvec3> last;
  for (double t = 0.0; t <= w1.clip.duration + 1e-9; t += h) {
    const cpu::LocalPose pose = cpu::sample_clip(w1.skeleton, &w1.clip, t, WrapMode::Loop);
    const std::vector<glm::dvec3> now =
        cpu::skin_linear_blend(w1.mesh, cpu::skinning_matrices(w1.mesh, cpu::compose(w1.skeleton, pose))).positions;
    for (size_t v = 0; v < last.size(); ++v) best = std::max(best, glm::length(now[v] - last[v]) / h);
    last = now;
  }
  return best;
}

class Lod : public test::GpuTest {};

// 49 W1 characters on a 7 x 7 grid (2 m apart), the eye at a corner: periods 1, 2 and 4 by
// distance. 12 frames at 30 fps, the clip advancing 1/30 s per frame; a second evaluator runs
// the exact frames.
TEST_F(Lod, UpdatesStaggeredAndErrorWithinTheBound) {
  const Character w1 = make_w1_character();
  gpu::Evaluator& lod_ev = make_evaluator();
  gpu::Evaluator exact_ev(*ctx);
  struct Ids {
    SkeletonId skeleton;
    ClipId clip;
    MeshId mesh;
  } ids[2];
  for (gpu::Evaluator* ev : {&lod_ev, &exact_ev}) {
    Ids& id = ids[ev == &lod_ev ? 0 : 1];
    id.skeleton = ev->add_skeleton(w1.skeleton);
    id.clip = ev->add_clip(id.skeleton, w1.clip);
    id.mesh = ev->add_mesh(id.skeleton, w1.mesh);
  }
  ASSERT_EQ(ids[0].skeleton, ids[1].skeleton);
  constexpr uint32_t kCount = 49, kFrames = 12;
  std::vector<gpu::Instance> instances = test::w1_crowd(ids[0].skeleton, ids[0].clip, ids[0].mesh, kCount, 0, w1.clip.duration);
  const std::vector<gpu::Instance> start = instances;
  gpu::FrameOptions fo;
  fo.lod.enabled = true;
  fo.lod.eye = glm::vec3(0.0f, 1.6f, 0.0f);
  fo.lod.distance_2 = 5.0f;
  fo.lod.distance_4 = 9.0f;
  uint32_t periods[5] = {};
  for (const gpu::Instance& inst : instances) ++periods[gpu::lod_period(fo.lod, inst.world)];
  EXPECT_GT(periods[1], 3u);
  EXPECT_GT(periods[2], 5u);
  EXPECT_GT(periods[4], 10u);

  const double vmax = max_vertex_speed(w1);
  // SPEC 6's GPU position error, twice (both frames are float), on the mesh's bind diagonal.
  glm::dvec3 lo(1e300), hi(-1e300);
  for (const glm::vec3& p : w1.mesh.positions) lo = glm::min(lo, glm::dvec3(p)), hi = glm::max(hi, glm::dvec3(p));
  const double float_slack = 2.0 * 2e-5 * glm::length(hi - lo);
  std::vector<std::vector<std::vector<glm::vec3>>> exact(kFrames);  // [frame][instance]
  std::vector<uint32_t> last_update(kCount, 0);
  double worst_ratio = 0.0, worst_error = 0.0;
  for (uint32_t k = 0; k < kFrames; ++k) {
    for (uint32_t i = 0; i < kCount; ++i) instances[i].time = start[i].time + float(k / kFps);
    ASSERT_TRUE(exact_ev.evaluate(instances).ok());
    for (uint32_t i = 0; i < kCount; ++i) exact[k].push_back(exact_ev.skinned_vertices(i).positions);
    fo.lod.frame = k;
    ASSERT_TRUE(lod_ev.evaluate(instances, fo).ok());
    uint32_t skipped = 0;
    for (uint32_t i = 0; i < kCount; ++i) {
      const uint32_t p = gpu::lod_period(fo.lod, instances[i].world);
      // The first frame has no joints to reuse: every instance updates.
      const bool updates = k == 0 || (k + i) % p == 0;
      if (updates) last_update[i] = k;
      skipped += updates ? 0 : 1;
      const std::vector<glm::vec3> got = lod_ev.skinned_vertices(i).positions;
      const std::vector<glm::vec3>& then = exact[last_update[i]][i];
      ASSERT_EQ(got.size(), then.size());
      EXPECT_EQ(0, std::memcmp(got.data(), then.data(), 12 * got.size())) << "frame " << k << " instance " << i;
      const uint32_t lag = k - last_update[i];
      EXPECT_LT(lag, p);
      double error = 0.0;
      for (size_t v = 0; v < got.size(); ++v) error = std::max(error, double(glm::length(got[v] - exact[k][i][v])));
      // docs/gpu.md: at most the largest vertex speed times the lag (plus float rounding).
      const double bound = vmax * lag / kFps + float_slack;
      EXPECT_LE(error, bound) << "frame " << k << " instance " << i << " lag " << lag;
      worst_error = std::max(worst_error, error);
      if (lag > 0) worst_ratio = std::max(worst_ratio, error / (vmax * lag / kFps));
    }
    EXPECT_EQ(lod_ev.timings().lod_skipped, skipped) << "frame " << k;
    if (k > 0) {
      EXPECT_GT(skipped, 10u);
    }
  }
  std::printf("LOD on W1: largest vertex speed %.3f units/s; worst vertex error %.4f units (%.3f of the bound's speed x lag)\n",
              vmax, worst_error, worst_ratio);
  EXPECT_GT(worst_error, 0.0);  // LOD does lag
  // A batch of another layout reuses nothing: every instance updates.
  std::vector<gpu::Instance> fewer(instances.begin(), instances.begin() + 20);
  fo.lod.frame = 1;
  ASSERT_TRUE(lod_ev.evaluate(fewer, fo).ok());
  EXPECT_EQ(lod_ev.timings().lod_skipped, 0u);
  // Off by default.
  ASSERT_TRUE(lod_ev.evaluate(instances).ok());
  EXPECT_EQ(lod_ev.timings().lod_skipped, 0u);
}

}  // namespace
}  // namespace vkskin
