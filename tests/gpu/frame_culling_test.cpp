// SPDX-License-Identifier: MIT
// Culling inside the evaluator's frame (FrameOptions::cull; docs/gpu.md, "Culling and LOD"): the GPU's
// visible set against the CPU reference's (cpu::linear_blend_bounds + cpu::visible_instances on
// the same joint matrices), zero false culls (every vertex of a culled instance, skinned by the
// unculled frame, is outside the frustum), visible outputs bit for bit those of the unculled
// frame, dual quaternion frames never culled, the resident path, passes and mixed batches.
#include "vkskin/cpu/bounds.hpp"
#include "vkskin/model/bounds.hpp"
#include "test_util.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace vkskin {
namespace {

struct Frame {
  std::vector<std::vector<glm::vec3>> positions, normals;
  std::vector<std::vector<glm::mat4>> worlds;
};

class FrameCulling : public test::GpuTest {
 protected:
  void setup(size_t count, gpu::EvaluatorOptions o = {}) {
    w1 = make_w1_character();
    gpu::Evaluator& ev = make_evaluator(o);
    skeleton = ev.add_skeleton(w1.skeleton);
    clip = ev.add_clip(skeleton, w1.clip);
    mesh = ev.add_mesh(skeleton, w1.mesh);
    instances = test::w1_crowd(skeleton, clip, mesh, count, 5, w1.clip.duration);
    bounds = compute_mesh_bounds(w1.mesh);
  }

  Frame read(bool vertices = true) const {
    Frame f;
    for (uint32_t i = 0; i < instances.size(); ++i) {
      f.worlds.push_back(evaluator->joint_world(i));
      if (!vertices) continue;
      gpu::SkinnedOutput out = evaluator->skinned_vertices(i);
      f.positions.push_back(std::move(out.positions));
      f.normals.push_back(std::move(out.normals));
    }
    return f;
  }

  // The reference's bounds of instance i from the GPU's joint matrices (double).
  cpu::InstanceBounds cpu_bounds(const Frame& f, uint32_t i) const {
    return cpu::linear_blend_bounds(bounds, std::vector<glm::dmat4>(f.worlds[i].begin(), f.worlds[i].end()));
  }

  // The smallest plane margin of the box corner and the sphere (> 0 inside the culling rule).
  static double margin(const cpu::Frustum& f, const cpu::InstanceBounds& b) {
    double m = std::numeric_limits<double>::infinity();
    for (const cpu::Plane& p : f.planes) {
      const glm::dvec3 corner(p.normal.x >= 0 ? b.box.max.x : b.box.min.x, p.normal.y >= 0 ? b.box.max.y : b.box.min.y,
                              p.normal.z >= 0 ? b.box.max.z : b.box.min.z);
      m = std::min({m, p.distance(corner), p.distance(b.sphere.centre) + b.sphere.radius});
    }
    return m;
  }

  // A culled frame against the unculled one: the visible set equals the CPU's (but within float
  // reach of a plane), no culled instance has a vertex inside, visible outputs and every joint
  // are bit for bit the unculled frame's. Returns the visible count.
  size_t check(const cpu::Frustum& f, const Frame& unculled, const Frame& culled, size_t* false_culls = nullptr) {
    std::vector<cpu::InstanceBounds> all;
    for (uint32_t i = 0; i < instances.size(); ++i) all.push_back(cpu_bounds(unculled, i));
    const std::vector<uint32_t> want = cpu::visible_instances(f, all);
    size_t visible = 0, ambiguous = 0;
    for (uint32_t i = 0; i < instances.size(); ++i) {
      EXPECT_EQ(0, std::memcmp(culled.worlds[i].data(), unculled.worlds[i].data(), 64 * culled.worlds[i].size())) << i;
      const bool kept = !evaluator->culled(i);
      visible += kept ? 1 : 0;
      const double m = margin(f, all[i]);
      if (std::abs(m) < 1e-5 * (1 + glm::length(all[i].sphere.centre))) {
        ++ambiguous;
      } else {
        EXPECT_EQ(kept, std::binary_search(want.begin(), want.end(), i)) << "instance " << i << " margin " << m;
      }
      if (kept) {
        EXPECT_EQ(evaluator->vertex_range(i).count, w1.mesh.positions.size());
        EXPECT_EQ(culled.positions[i].size(), unculled.positions[i].size());
        EXPECT_EQ(0, std::memcmp(culled.positions[i].data(), unculled.positions[i].data(), 12 * unculled.positions[i].size())) << i;
        EXPECT_EQ(0, std::memcmp(culled.normals[i].data(), unculled.normals[i].data(), 12 * unculled.normals[i].size())) << i;
        continue;
      }
      EXPECT_EQ(evaluator->vertex_range(i).count, 0u);
      EXPECT_EQ(evaluator->vertex_range(i).size, 0u);
      EXPECT_TRUE(culled.positions[i].empty());
      size_t inside = 0;
      for (const glm::vec3& p : unculled.positions[i]) inside += cpu::point_in_frustum(f, glm::dvec3(p)) ? 1 : 0;
      EXPECT_EQ(inside, 0u) << "false cull of instance " << i;
      if (false_culls != nullptr) *false_culls += inside > 0 ? 1 : 0;
    }
    EXPECT_LE(ambiguous, instances.size() / 50 + 1);
    EXPECT_EQ(evaluator->timings().visible_instances, visible);
    EXPECT_EQ(evaluator->timings().vertices, visible * w1.mesh.positions.size());
    return visible;
  }

  Character w1;
  SkeletonId skeleton;
  ClipId clip;
  MeshId mesh;
  std::vector<gpu::Instance> instances;
  MeshBounds bounds;
};

gpu::FrameOptions culled_options(const cpu::Frustum& f) {
  gpu::FrameOptions fo;
  fo.cull = true;
  fo.frustum = f;
  return fo;
}

// 600 W1 characters (a 25 x 24 grid 2 m apart) seen by a camera inside the crowd: a good part is
// culled, by every plane.
TEST_F(FrameCulling, VisibleSetIsTheCpuReferencesAndOutputsAreUnchanged) {
  setup(600);
  ASSERT_TRUE(evaluator->evaluate(instances).ok());
  const Frame unculled = read();
  const cpu::Frustum f = cpu::make_frustum({{24, 6, -8}, {24, 0, 24}, 40.0, 16.0 / 9.0, 0.5, 40.0});
  ASSERT_TRUE(evaluator->evaluate(instances, culled_options(f)).ok());
  const size_t visible = check(f, unculled, read());
  EXPECT_GT(visible, 100u);
  EXPECT_LT(visible, 500u);
  const gpu::FrameTimings& t = evaluator->timings();
  if (t.gpu_valid) {
    EXPECT_GT(t.cull_ms, 0.0);
  }
  // A camera that sees nothing skins nothing; the next unculled frame skins everything again.
  ASSERT_TRUE(evaluator->evaluate(instances, culled_options(cpu::make_frustum({{24, 6, -8}, {24, 6, -50}, 40.0, 1.0, 0.5, 40.0}))).ok());
  EXPECT_EQ(evaluator->timings().visible_instances, 0u);
  EXPECT_EQ(evaluator->timings().vertices, 0u);
  ASSERT_TRUE(evaluator->evaluate(instances).ok());
  EXPECT_EQ(evaluator->timings().visible_instances, 600u);
  EXPECT_FALSE(evaluator->culled(0));
}

// Every visible instance's vertices come from the culled frame itself: an unculled frame of other
// times overwrites every output first, so that a visible instance the culled skin dispatch missed
// or placed at another's rank keeps wrong values. The characters' grid places are shuffled over
// the instances (as W5's random crowd), so that the culled ones leave gaps in most windows of 16
// consecutive ranks (skin.comp's culled rows).
TEST_F(FrameCulling, VisibleOutputsComeFromTheCulledFrameWithCulledOnesSpreadOverTheRows) {
  setup(320);
  std::vector<glm::mat4> worlds;
  for (const gpu::Instance& in : instances) worlds.push_back(in.world);
  for (size_t i = 0; i < instances.size(); ++i) instances[i].world = worlds[(i * 97) % instances.size()];
  ASSERT_TRUE(evaluator->evaluate(instances).ok());
  const Frame unculled = read();
  std::vector<gpu::Instance> other = instances;
  for (gpu::Instance& in : other) in.time += 0.3f;
  ASSERT_TRUE(evaluator->evaluate(other).ok());
  const cpu::Frustum f = cpu::make_frustum({{20, 6, -8}, {20, 0, 24}, 40.0, 16.0 / 9.0, 0.5, 40.0});
  ASSERT_TRUE(evaluator->evaluate(instances, culled_options(f)).ok());
  const size_t visible = check(f, unculled, read());
  EXPECT_GT(visible, 80u);
  EXPECT_LT(visible, 280u);
  size_t mixed = 0;  // windows of 16 consecutive instances (one mesh, one pass: their ranks) with both
  for (uint32_t w = 0; w + 16 <= instances.size(); w += 16) {
    size_t kept = 0;
    for (uint32_t i = w; i < w + 16; ++i) kept += evaluator->culled(i) ? 0 : 1;
    mixed += kept > 0 && kept < 16 ? 1 : 0;
  }
  EXPECT_GE(mixed, 10u);
  // A narrow view keeps few, most more than 64 ranks apart: rows ended by their span (cull.comp).
  ASSERT_TRUE(evaluator->evaluate(other).ok());
  const cpu::Frustum narrow = cpu::make_frustum({{20, 6, -8}, {20, 0, 24}, 6.0, 1.0, 0.5, 40.0});
  ASSERT_TRUE(evaluator->evaluate(instances, culled_options(narrow)).ok());
  const size_t few = check(narrow, unculled, read());
  EXPECT_GT(few, 2u);
  EXPECT_LT(few, 80u);  // 16 of them span more than 64 ranks
}

// 50 camera positions with the W5 scene's lens (fov 40 degrees, 16:9) orbiting and crossing a
// moving crowd of 300: the GPU path never culls an instance with a vertex in view.
TEST_F(FrameCulling, SweepOf50CamerasHasNoFalseCulls) {
  setup(300);
  size_t false_culls = 0, culled = 0;
  for (int cam = 0; cam < 50; ++cam) {
    for (size_t i = 0; i < instances.size(); ++i) instances[i].time = float(0.033 * cam + 0.01 * i);
    ASSERT_TRUE(evaluator->evaluate(instances).ok());
    const Frame unculled = read();
    const double a = 2.0 * glm::pi<double>() * cam / 50.0;
    const double r = 8.0 + 30.0 * (cam % 5) / 4.0;
    const glm::dvec3 centre(17, 0, 12);
    const glm::dvec3 eye = centre + glm::dvec3(r * std::cos(a), 1.0 + (cam % 7) * 4.0, r * std::sin(a));
    const glm::dvec3 target = centre + glm::dvec3(6.0 * std::sin(3 * a), 0.0, 6.0 * std::cos(2 * a));
    const cpu::Frustum f = cpu::make_frustum({eye, target, 40.0, 1280.0 / 720.0, 0.1 + cam % 3, 20.0 + 10.0 * (cam % 4)});
    ASSERT_TRUE(evaluator->evaluate(instances, culled_options(f)).ok());
    culled += instances.size() - check(f, unculled, read(), &false_culls);
  }
  EXPECT_EQ(false_culls, 0u);
  EXPECT_GT(culled, 2000u);  // the sweep culls (out of 15,000 instance-frames)
  EXPECT_LT(culled, 14000u);
}

// Dual quaternion frames are never culled (there is no GPU DQS bound): cull is ignored.
TEST_F(FrameCulling, DualQuaternionFramesAreNotCulled) {
  setup(200);
  gpu::FrameOptions dq;
  dq.skinning = gpu::SkinningMethod::DualQuaternion;
  ASSERT_TRUE(evaluator->evaluate(instances, dq).ok());
  const Frame unculled = read();
  gpu::FrameOptions fo = culled_options(cpu::make_frustum({{10, 3, -5}, {10, 3, -50}, 40.0, 1.0, 0.5, 40.0}));  // sees none
  fo.skinning = gpu::SkinningMethod::DualQuaternion;
  ASSERT_TRUE(evaluator->evaluate(instances, fo).ok());
  EXPECT_EQ(evaluator->timings().visible_instances, 200u);
  EXPECT_EQ(evaluator->timings().cull_ms, 0.0);
  const Frame got = read();
  for (uint32_t i = 0; i < 200; ++i) {
    EXPECT_FALSE(evaluator->culled(i));
    EXPECT_EQ(0, std::memcmp(got.positions[i].data(), unculled.positions[i].data(), 12 * got.positions[i].size())) << i;
  }
}

// The resident batch culls every frame with the frustum it was prepared with, as evaluate does.
TEST_F(FrameCulling, ResidentBatchCulls) {
  setup(400);
  ASSERT_TRUE(evaluator->evaluate(instances).ok());
  const Frame unculled = read();
  const cpu::Frustum f = cpu::make_frustum({{30, 10, -10}, {10, 0, 20}, 40.0, 16.0 / 9.0, 0.5, 45.0});
  ASSERT_TRUE(evaluator->prepare_resident(instances, {}, culled_options(f)).ok());
  for (int frame = 0; frame < 2; ++frame) {
    ASSERT_TRUE(evaluator->evaluate_resident().ok());
    const size_t visible = check(f, unculled, read());
    EXPECT_GT(visible, 50u);
    EXPECT_LT(visible, 350u);
  }
}

// Storage passes (a 2 MiB binding: 11 W1 instances' vertices per pass), instances without a
// mesh and a mesh without skin joints (never culled) in one batch: the same visible set as in
// one pass, outputs unchanged.
TEST_F(FrameCulling, PassesAndMixedInstances) {
  gpu::EvaluatorOptions o;
  o.max_binding_bytes = 2u << 20;
  setup(240, o);
  SkinnedMesh rigid = w1.mesh;
  rigid.name = "rigid";
  rigid.skin_joints.clear();
  rigid.inverse_bind.clear();
  rigid.joint_indices.clear();
  rigid.weights.clear();
  rigid.influences_per_vertex = 0;
  MeshId rigid_mesh = kNoMesh;
  try {
    rigid_mesh = evaluator->add_mesh(skeleton, rigid);
  } catch (const Error&) {
    // The evaluator may refuse a skin without joints; then only pose-only instances are mixed in.
  }
  for (size_t i = 0; i < instances.size(); i += 7) instances[i].mesh = kNoMesh;
  if (rigid_mesh != kNoMesh) instances[3].mesh = rigid_mesh;
  ASSERT_TRUE(evaluator->evaluate(instances).ok());
  EXPECT_GT(evaluator->timings().passes, 10u);
  const Frame unculled = read();
  const cpu::Frustum f = cpu::make_frustum({{15, 5, -8}, {15, 0, 15}, 40.0, 16.0 / 9.0, 0.5, 30.0});
  ASSERT_TRUE(evaluator->evaluate(instances, culled_options(f)).ok());
  const Frame culled = read();
  std::vector<cpu::InstanceBounds> all;
  size_t visible = 0, skinned = 0;
  for (uint32_t i = 0; i < instances.size(); ++i) {
    EXPECT_EQ(0, std::memcmp(culled.worlds[i].data(), unculled.worlds[i].data(), 64 * culled.worlds[i].size())) << i;
    if (instances[i].mesh != mesh) {
      EXPECT_FALSE(evaluator->culled(i)) << i;  // nothing to cull, or no bound
      EXPECT_EQ(culled.positions[i], unculled.positions[i]) << i;
      visible += instances[i].mesh != kNoMesh ? 1 : 0;
      continue;
    }
    ++skinned;
    const cpu::InstanceBounds b = cpu_bounds(unculled, i);
    if (std::abs(margin(f, b)) > 1e-5 * (1 + glm::length(b.sphere.centre))) {
      EXPECT_EQ(!evaluator->culled(i), cpu::bounds_in_frustum(f, b)) << i;
    }
    if (evaluator->culled(i)) continue;
    ++visible;
    EXPECT_EQ(0, std::memcmp(culled.positions[i].data(), unculled.positions[i].data(), 12 * unculled.positions[i].size())) << i;
  }
  EXPECT_EQ(evaluator->timings().visible_instances, visible);
  EXPECT_GT(visible, 20u);
  EXPECT_LT(visible, skinned);
}

// Fewer instances per chunk (EvaluatorOptions::chunk_instances 3): 32,770 instances of a 3-vertex
// mesh make a segment of 32,766 ranks (the largest multiple of 3 within kMaxCullSegment) and one
// of 4. The culled frame is refused without the cap rule of FramePlan::write_tables (a segment of
// 32,769 ranks); every other instance visible, outputs bit for bit the unculled frame's.
TEST_F(FrameCulling, SmallChunksKeepSegmentsUnderTheCap) {
  test::Random rng(5);
  const Skeleton skel = test::random_skeleton(rng, 3, 2, 1);
  gpu::EvaluatorOptions o;
  o.chunk_instances = 3;
  gpu::Evaluator& ev = make_evaluator(o);
  const SkeletonId s = ev.add_skeleton(skel);
  const ClipId c = ev.add_clip(s, test::random_clip(rng, skel));
  const MeshId m = ev.add_mesh(s, test::random_mesh(rng, skel, 3, 2));
  std::vector<gpu::Instance> batch(32770, gpu::Instance{s, c, m});
  for (uint32_t i = 0; i < batch.size(); ++i) {
    batch[i].time = 0.01f * float(i % 89);
    batch[i].world = glm::translate(glm::mat4(1.0f), i % 2 == 0 ? glm::vec3(0.0f) : glm::vec3(1000, 0, 0));
  }
  ASSERT_TRUE(ev.evaluate(batch).ok());
  std::vector<std::vector<glm::vec3>> unculled;
  for (uint32_t i = 0; i < batch.size(); i += 2) unculled.push_back(ev.skinned_vertices(i).positions);
  const gpu::Status st = ev.evaluate(batch, culled_options(cpu::make_frustum({{0, 0, -20}, {0, 0, 0}, 40.0, 1.0, 0.5, 60.0})));
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_EQ(ev.timings().visible_instances, batch.size() / 2);
  size_t wrong = 0;
  for (uint32_t i = 0; i < batch.size(); ++i) {
    if (ev.culled(i) != (i % 2 == 1)) ++wrong;
    if (i % 2 == 0 && ev.skinned_vertices(i).positions != unculled[i / 2]) ++wrong;
  }
  EXPECT_EQ(wrong, 0u);
}

// skin.comp's rows at their limits (cull.comp's FINISH pass: up to 16 visible ranks within 64
// consecutive ones): 130 instances of a 3-vertex mesh (their ranks), visible at the origin, culled
// 1 km away, in patterns whose rows end exactly at the 64-rank span or the 16th rank. An unculled
// frame of other times overwrites the outputs before each culled one.
TEST_F(FrameCulling, RowsEndAtTheirSpanAndCount) {
  test::Random rng(11);
  const Skeleton skel = test::random_skeleton(rng, 3, 2, 1);
  gpu::Evaluator& ev = make_evaluator();
  const SkeletonId s = ev.add_skeleton(skel);
  const ClipId c = ev.add_clip(s, test::random_clip(rng, skel));
  const MeshId m = ev.add_mesh(s, test::random_mesh(rng, skel, 3, 2));
  const cpu::Frustum f = cpu::make_frustum({{0, 0, -20}, {0, 0, 0}, 40.0, 1.0, 0.5, 60.0});
  const std::vector<std::vector<uint32_t>> patterns = {
      {0, 64, 128},        // one per row, each at the previous row's span end
      {0, 63, 64, 127},    // ranks 63 and 127 as a row's last rank (second mask's bit 31)
      {1, 65, 66, 129},    // first rank not at 0
      {0, 4, 8, 12, 16, 20, 24, 28, 32, 36, 40, 44, 48, 52, 56, 60, 64, 68},  // 16 within 61, then 64
      {10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 74, 75},  // 17 in a run
  };
  std::vector<gpu::Instance> batch(130, gpu::Instance{s, c, m});
  for (const std::vector<uint32_t>& visible : patterns) {
    std::vector<bool> seen(batch.size(), false);
    for (uint32_t r : visible) seen[r] = true;
    for (uint32_t i = 0; i < batch.size(); ++i) {
      batch[i].time = 0.01f * float(i);
      batch[i].world = glm::translate(glm::mat4(1.0f), seen[i] ? glm::vec3(0.0f) : glm::vec3(1000, 0, 0));
    }
    ASSERT_TRUE(ev.evaluate(batch).ok());
    std::vector<std::vector<glm::vec3>> unculled;
    for (uint32_t i = 0; i < batch.size(); ++i) unculled.push_back(ev.skinned_vertices(i).positions);
    std::vector<gpu::Instance> other = batch;
    for (gpu::Instance& in : other) in.time += 0.3f;
    ASSERT_TRUE(ev.evaluate(other).ok());
    ASSERT_TRUE(ev.evaluate(batch, culled_options(f)).ok());
    EXPECT_EQ(ev.timings().visible_instances, visible.size());
    for (uint32_t i = 0; i < batch.size(); ++i) {
      EXPECT_EQ(ev.culled(i), !seen[i]) << "pattern from " << visible.front() << ", instance " << i;
      if (seen[i]) EXPECT_EQ(ev.skinned_vertices(i).positions, unculled[i]) << "pattern from " << visible.front() << ", instance " << i;
    }
  }
}

}  // namespace
}  // namespace vkskin
