// SPDX-License-Identifier: MIT
// The GPU cull kernel (gpu/culling.hpp, shaders/cull.comp) against the CPU reference's visible set
// (cpu::linear_blend_bounds + cpu::visible_instances) on the evaluator's world matrices.
#include "vkskin/cpu/bounds.hpp"
#include "gpu/culling.hpp"
#include "vkskin/model/bounds.hpp"
#include "vkskin/model/error.hpp"
#include "test_util.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace vkskin {
namespace {

class Culling : public test::GpuTest {
 protected:
  // Poses (and optionally skins) `count` W1 characters and prepares the culler over them.
  void setup(size_t count, bool skin, gpu::CullerOptions options = {}) {
    w1 = make_w1_character();
    gpu::Evaluator& ev = make_evaluator();
    const SkeletonId s = ev.add_skeleton(w1.skeleton);
    const ClipId c = ev.add_clip(s, w1.clip);
    mesh = ev.add_mesh(s, w1.mesh);
    instances = test::w1_crowd(s, c, mesh, count, 3, w1.clip.duration);
    gpu::FrameOptions fo;
    fo.skin_vertices = skin;
    ASSERT_TRUE(ev.evaluate(instances, fo).ok());
    culler = std::make_unique<gpu::Culler>(*ctx, options);
    const uint32_t cm = culler->add_mesh(ev.mesh(mesh));
    std::vector<gpu::CullInstance> cull(count);
    VkDeviceSize world_bytes = 0;
    for (size_t i = 0; i < count; ++i) {
      const gpu::OutputRange r = ev.joint_world_range(uint32_t(i));
      cull[i] = {cm, r.offset, r.count};
      world_bytes = std::max(world_bytes, r.offset + r.size);
    }
    culler->prepare(cull, ev.joint_world_range(0).buffer, world_bytes);
    // The CPU reference's bounds from the same world matrices, in double.
    const MeshBounds mb = compute_mesh_bounds(w1.mesh);
    cpu_bounds.clear();
    for (size_t i = 0; i < count; ++i) {
      const std::vector<glm::mat4> world = ev.joint_world(uint32_t(i));
      cpu_bounds.push_back(cpu::linear_blend_bounds(mb, std::vector<glm::dmat4>(world.begin(), world.end())));
    }
  }

  void TearDown() override {
    culler.reset();
    test::GpuTest::TearDown();
  }

  // How far inside (> 0) or outside (< 0) the culling rule an instance is: its smallest plane
  // margin of the box corner and the sphere.
  static double margin(const cpu::Frustum& f, const cpu::InstanceBounds& b) {
    double m = std::numeric_limits<double>::infinity();
    for (const cpu::Plane& p : f.planes) {
      const glm::dvec3 corner(p.normal.x >= 0 ? b.box.max.x : b.box.min.x, p.normal.y >= 0 ? b.box.max.y : b.box.min.y,
                              p.normal.z >= 0 ? b.box.max.z : b.box.min.z);
      m = std::min({m, p.distance(corner), p.distance(b.sphere.centre) + b.sphere.radius});
    }
    return m;
  }

  // Culls on the GPU and checks the set against the CPU's; returns the visible count. Instances
  // within float reach of a plane (|margin| < 1e-5 (1 + |centre|)) may go either way.
  size_t check(const cpu::Frustum& f) {
    culler->run(f);
    const gpu::CullReadback got = culler->readback();
    EXPECT_EQ(got.header.unbounded_count, 0u);
    EXPECT_EQ(got.header.dispatch[0], (got.header.visible_count + 63) / 64);
    EXPECT_EQ(got.header.dispatch[1], 1u);
    EXPECT_EQ(got.header.dispatch[2], 1u);
    const std::vector<uint32_t> want = cpu::visible_instances(f, cpu_bounds);
    std::vector<bool> gpu_keep(cpu_bounds.size(), false), cpu_keep(cpu_bounds.size(), false);
    for (uint32_t i : got.visible) gpu_keep.at(i) = true;
    for (uint32_t i : want) cpu_keep[i] = true;
    size_t ambiguous = 0;
    for (size_t i = 0; i < cpu_bounds.size(); ++i) {
      const double m = margin(f, cpu_bounds[i]);
      if (std::abs(m) < 1e-5 * (1 + glm::length(cpu_bounds[i].sphere.centre))) {
        ++ambiguous;
        continue;
      }
      EXPECT_EQ(gpu_keep[i], cpu_keep[i]) << "instance " << i << " margin " << m;
      // The kernel's box matches the reference's to float rounding.
      const glm::dvec3 scale(1.0 + glm::length(cpu_bounds[i].sphere.centre));
      EXPECT_LE(glm::length(got.boxes[i].min - cpu_bounds[i].box.min), 1e-5 * scale.x) << i;
      EXPECT_LE(glm::length(got.boxes[i].max - cpu_bounds[i].box.max), 1e-5 * scale.x) << i;
    }
    EXPECT_LE(ambiguous, cpu_bounds.size() / 100);
    return got.visible.size();
  }

  Character w1;
  MeshId mesh;
  std::vector<gpu::Instance> instances;
  std::unique_ptr<gpu::Culler> culler;
  std::vector<cpu::InstanceBounds> cpu_bounds;
};

// 10,000 W1 characters (a 100 x 100 grid 2 m apart, x and z in [0, 198]) seen by SPEC 12's W5
// camera moved with the grid's centre (eye 120 m before it, 40 m up), a close camera with near
// and far planes, and one that sees none.
TEST_F(Culling, MatchesTheCpuReferenceOn10000W1Instances) {
  setup(10000, false);
  const cpu::Frustum w5 = cpu::make_frustum({{99, 40, -21}, {99, 0, 99}, 40.0, 16.0 / 9.0, 0.1, 1000.0});
  const size_t seen = check(w5);
  EXPECT_GT(seen, 5000u);
  EXPECT_LT(seen, 9000u);
  const size_t close = check(cpu::make_frustum({{50, 3, 50}, {60, 0, 70}, 50.0, 1.5, 2.0, 25.0}));
  EXPECT_GT(close, 10u);
  EXPECT_LT(close, 400u);
  EXPECT_EQ(check(cpu::make_frustum({{99, 10, -50}, {99, 10, -100}, 40.0, 1.0, 0.1, 100.0})), 0u);
  std::vector<double> ms;
  for (int run = 0; run < 9; ++run) ms.push_back(culler->run(w5));
  std::sort(ms.begin(), ms.end());
  std::printf("cull of 10,000 W1 instances: median %.3f ms (min %.3f, max %.3f), %zu visible, %u dispatches\n", ms[4], ms[0],
              ms[8], seen, culler->dispatches());
}

// A camera looking down -Z whose left plane passes through instance 27's box centre: the box
// straddles the plane and is kept; instances far to the left are culled.
TEST_F(Culling, InstanceStraddlingAPlaneIsKept) {
  setup(64, false);
  const glm::dvec3 c = cpu_bounds[27].sphere.centre;
  const double fov = 40.0, aspect = 1.0, depth = 20.0;
  const double tx = std::tan(fov * glm::pi<double>() / 360.0) * aspect;
  // Inside is x_rel + tx z_rel >= 0 with x_rel = c.x - eye.x and z_rel = eye.z - c.z (view -Z).
  const glm::dvec3 eye(c.x + tx * depth, c.y, c.z + depth);
  const cpu::Frustum f = cpu::make_frustum({eye, eye + glm::dvec3(0, 0, -1), fov, aspect, 0.1, 100.0});
  EXPECT_NEAR(f.planes[0].distance(c), 0.0, 1e-9);
  EXPECT_LT(f.planes[0].distance(cpu_bounds[27].box.min), 0.0);  // part of the box is outside
  const size_t seen = check(f);
  const gpu::CullReadback got = culler->readback();
  EXPECT_TRUE(std::binary_search(got.visible.begin(), got.visible.end(), 27u));
  EXPECT_GT(seen, 0u);
  EXPECT_LT(seen, 64u);
}

// Joint blocks of 7 (10 dispatches for W1's 64 skin joints) give the boxes of one dispatch.
TEST_F(Culling, JointBlocksSplitAcrossDispatches) {
  gpu::CullerOptions o;
  o.joint_block = 7;
  setup(300, false, o);
  EXPECT_EQ(culler->dispatches(), 11u);
  const cpu::Frustum f = cpu::make_frustum({{10, 5, -10}, {20, 0, 20}, 40.0, 16.0 / 9.0, 0.1, 40.0});
  const size_t seen = check(f);
  EXPECT_GT(seen, 10u);
  EXPECT_LT(seen, 300u);
}

// The padding covers the GPU's float skinning: every vertex the GPU skinned for a culled instance
// lies outside the frustum (a camera sweep over 256 skinned characters).
TEST_F(Culling, GpuSkinnedVerticesOfCulledInstancesAreOutside) {
  setup(256, true);
  test::Random rng(9);
  size_t culled = 0;
  for (int cam = 0; cam < 12; ++cam) {
    const glm::dvec3 eye(rng.uniform(-10, 40), rng.uniform(1, 10), rng.uniform(-10, 40));
    const glm::dvec3 target(rng.uniform(0, 30), 0.5, rng.uniform(0, 30));
    const cpu::Frustum f = cpu::make_frustum({eye, target, 40.0, 16.0 / 9.0, 0.5, 25.0});
    check(f);
    const gpu::CullReadback got = culler->readback();
    for (uint32_t i = 0; i < 256; ++i) {
      if (std::binary_search(got.visible.begin(), got.visible.end(), i)) continue;
      ++culled;
      for (const glm::vec3& p : evaluator->skinned_vertices(i).positions)
        ASSERT_FALSE(cpu::point_in_frustum(f, glm::dvec3(p))) << "camera " << cam << " instance " << i;
    }
  }
  EXPECT_GT(culled, 256u);
}

// Two meshes in one batch: W1 and a random rig whose joints are stored children-first (the
// evaluator reorders them) and whose skin lists a shuffled subset of its joints, alternating
// instance by instance on a grid. The culler's mesh ids are added in the other order.
TEST_F(Culling, MixedMeshesWithReorderedJoints) {
  w1 = make_w1_character();
  test::Random rng(77);
  const Skeleton rig = test::random_skeleton(rng, 40, 9, 2, true);
  const Clip rig_clip = test::random_clip(rng, rig);
  const SkinnedMesh rig_mesh = test::random_mesh(rng, rig, 500, 4);
  gpu::Evaluator& ev = make_evaluator();
  const SkeletonId s0 = ev.add_skeleton(w1.skeleton), s1 = ev.add_skeleton(rig);
  const ClipId c0 = ev.add_clip(s0, w1.clip), c1 = ev.add_clip(s1, rig_clip);
  const MeshId m0 = ev.add_mesh(s0, w1.mesh), m1 = ev.add_mesh(s1, rig_mesh);
  constexpr uint32_t kCount = 400;
  for (uint32_t i = 0; i < kCount; ++i) {
    const bool w = i % 2 == 0;
    instances.push_back({w ? s0 : s1, w ? c0 : c1, w ? m0 : m1, float(0.1 * i), 1.0f, WrapMode::Loop, w1_instance_world(i, kCount)});
  }
  ASSERT_TRUE(ev.evaluate(instances, gpu::FrameOptions{gpu::SkinningMethod::LinearBlend, false}).ok());
  culler = std::make_unique<gpu::Culler>(*ctx);
  const uint32_t cm1 = culler->add_mesh(ev.mesh(m1)), cm0 = culler->add_mesh(ev.mesh(m0));
  const MeshBounds b0 = compute_mesh_bounds(w1.mesh), b1 = compute_mesh_bounds(rig_mesh);
  std::vector<gpu::CullInstance> cull;
  VkDeviceSize world_bytes = 0;
  for (uint32_t i = 0; i < kCount; ++i) {
    const gpu::OutputRange r = ev.joint_world_range(i);
    cull.push_back({i % 2 == 0 ? cm0 : cm1, r.offset, r.count});
    world_bytes = std::max(world_bytes, r.offset + r.size);
    const std::vector<glm::mat4> world = ev.joint_world(i);
    cpu_bounds.push_back(cpu::linear_blend_bounds(i % 2 == 0 ? b0 : b1, std::vector<glm::dmat4>(world.begin(), world.end())));
  }
  culler->prepare(cull, ev.joint_world_range(0).buffer, world_bytes);
  for (const glm::dvec3& eye : {glm::dvec3(-5, 4, -5), glm::dvec3(40, 6, 10), glm::dvec3(24, 30, 17)}) {
    const size_t seen = check(cpu::make_frustum({eye, {20, 0, 20}, 35.0, 1.5, 0.5, 30.0}));
    EXPECT_GT(seen, 10u);
    EXPECT_LT(seen, size_t(kCount));
  }
}

// A hand-made world buffer: two instances of a two-joint mesh, the second with a NaN matrix,
// which makes it unbounded and visible; a camera looking away culls the first.
TEST_F(Culling, NonFiniteMatricesAreVisibleAndCounted) {
  SkinnedMesh m;
  m.name = "pair";
  m.positions = {glm::vec3(0, 0, 0), glm::vec3(1, 0, 0)};
  m.influences_per_vertex = 1;
  m.joint_indices = {0, 1};
  m.weights = {1.0009f, 1.0f};  // kept as stored (SPEC 3): a weight slack of 9e-4
  m.skin_joints = {1, 0};
  m.inverse_bind = {glm::mat4(1.0f), glm::mat4(1.0f)};
  culler = std::make_unique<gpu::Culler>(*ctx);
  const uint32_t cm = culler->add_mesh(m);
  std::vector<glm::mat4> world(4, glm::mat4(1.0f));
  world[3][3].y = std::nanf("");
  vk::Buffer buffer(*ctx, world.size() * 64,
                    VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                    vk::MemoryUse::DeviceLocal);
  vk::upload(*ctx, buffer, 0, world.data(), world.size() * 64);
  const std::vector<gpu::CullInstance> two = {{cm, 0, 2}, {cm, 128, 2}};
  culler->prepare(two, buffer.get(), world.size() * 64);
  culler->run(cpu::make_frustum({{0, 0, 10}, {0, 0, 20}, 40.0, 1.0, 0.1, 100.0}));
  gpu::CullReadback got = culler->readback();
  EXPECT_EQ(got.header.unbounded_count, 1u);
  EXPECT_EQ(got.visible, std::vector<uint32_t>{1u});
  // Seen from the front, the finite one is visible, its box is [0, 1] x 0 x 0 grown by
  // (slack 9e-4 + padding 1e-4) * (|centre| 0.5 + radius 0.5) = 1e-3.
  culler->run(cpu::make_frustum({{0, 0, 10}, {0, 0, 0}, 40.0, 1.0, 0.1, 100.0}));
  got = culler->readback();
  EXPECT_EQ(got.visible, (std::vector<uint32_t>{0u, 1u}));
  EXPECT_NEAR(got.boxes[0].min.x, -1e-3, 2e-6);
  EXPECT_NEAR(got.boxes[0].max.x, 1.001, 2e-6);
  EXPECT_NEAR(got.boxes[0].min.y, -1e-3, 2e-6);
  EXPECT_NEAR(got.boxes[0].max.z, 1e-3, 2e-6);
  // Misuse is an error: an unknown mesh, joints beyond the instance's, a misaligned offset.
  EXPECT_THROW(culler->prepare(std::vector<gpu::CullInstance>{{cm + 1, 0, 2}}, buffer.get(), 256), Error);
  EXPECT_THROW(culler->prepare(std::vector<gpu::CullInstance>{{cm, 0, 1}}, buffer.get(), 256), Error);
  EXPECT_THROW(culler->prepare(std::vector<gpu::CullInstance>{{cm, 8, 2}}, buffer.get(), 256), Error);
  EXPECT_THROW(culler->prepare(std::vector<gpu::CullInstance>{{cm, 192, 2}}, buffer.get(), 256), Error);
  SkinnedMesh no_skin = m;
  no_skin.skin_joints.clear();
  no_skin.inverse_bind.clear();
  EXPECT_THROW(culler->add_mesh(no_skin), Error);
  culler.reset();
}

}  // namespace
}  // namespace vkskin
