// Bad input to the evaluator API: each case is a clear Status (per frame) or vkskin::Error (assets).
#include "test_util.hpp"

namespace vkskin::test {
namespace {

using gpu::StatusCode;

class EvaluatorErrors : public GpuTest {
 protected:
  void SetUp() override {
    GpuTest::SetUp();
    gpu::Evaluator& ev = make_evaluator();
    Random rng(5);
    skeleton_a = random_skeleton(rng, 10, 4, 1);
    const Skeleton b = random_skeleton(rng, 12, 3, 2);
    sa = ev.add_skeleton(skeleton_a);
    sb = ev.add_skeleton(b);
    ca = ev.add_clip(sa, random_clip(rng, skeleton_a));
    cb = ev.add_clip(sb, random_clip(rng, b));
    ma = ev.add_mesh(sa, random_mesh(rng, skeleton_a, 30, 4));
  }
  gpu::Instance good() const {
    gpu::Instance i;
    i.skeleton = sa;
    i.clip = ca;
    i.mesh = ma;
    i.time = 0.3f;
    return i;
  }
  gpu::Status run_with(gpu::Instance bad, uint32_t at = 2) {
    std::vector<gpu::Instance> batch(4, good());
    batch[at] = bad;
    return evaluator->evaluate(batch);
  }
  Skeleton skeleton_a;
  uint32_t sa = 0, sb = 0, ca = 0, cb = 0, ma = 0;
};

TEST_F(EvaluatorErrors, GoodBatchWorks) {
  std::vector<gpu::Instance> batch(4, good());
  const gpu::Status s = evaluator->evaluate(batch);
  EXPECT_TRUE(s.ok()) << gpu::describe(s);
  EXPECT_EQ(evaluator->joint_world(3).size(), 10u);
  EXPECT_EQ(evaluator->skinned_vertices(3).positions.size(), 30u);
  EXPECT_NE(evaluator->vertex_range(0).buffer, VkBuffer(VK_NULL_HANDLE));
}

TEST_F(EvaluatorErrors, EmptyBatch) {
  const gpu::Status s = evaluator->evaluate({});
  EXPECT_EQ(s.code, StatusCode::EmptyBatch);
  EXPECT_THROW(evaluator->joint_world(0), Error);  // no successful frame to read
}

TEST_F(EvaluatorErrors, UnknownIds) {
  gpu::Instance i = good();
  i.skeleton = 7;
  gpu::Status s = run_with(i);
  EXPECT_EQ(s.code, StatusCode::UnknownSkeleton);
  EXPECT_EQ(s.instance, 2u);
  i = good();
  i.clip = 42;
  EXPECT_EQ(run_with(i, 0).code, StatusCode::UnknownClip);
  i = good();
  i.mesh = 3;
  s = run_with(i, 3);
  EXPECT_EQ(s.code, StatusCode::UnknownMesh);
  EXPECT_EQ(s.instance, 3u);
  EXPECT_NE(gpu::describe(s).find("instance 3"), std::string::npos);
}

TEST_F(EvaluatorErrors, AssetOfAnotherSkeleton) {
  gpu::Instance i = good();
  i.clip = cb;
  EXPECT_EQ(run_with(i).code, StatusCode::AssetMismatch);
  i = good();
  i.skeleton = sb;
  i.clip = cb;  // mesh ma belongs to skeleton a
  EXPECT_EQ(run_with(i).code, StatusCode::AssetMismatch);
}

TEST_F(EvaluatorErrors, NonFiniteTimeAndTransform) {
  gpu::Instance i = good();
  i.time = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(run_with(i).code, StatusCode::NonFiniteTime);
  i = good();
  i.speed = std::numeric_limits<float>::infinity();
  EXPECT_EQ(run_with(i).code, StatusCode::NonFiniteTime);
  i = good();
  i.time = 3e38f;
  i.speed = 100.0f;  // the product overflows
  EXPECT_EQ(run_with(i).code, StatusCode::NonFiniteTime);
  i = good();
  i.world[3][1] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(run_with(i).code, StatusCode::NonFiniteTransform);
  i = good();
  i.world[0][2] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(run_with(i).code, StatusCode::NonFiniteTransform);
  i = good();
  i.world[1][3] = 0.5f;  // a projective last row
  EXPECT_EQ(run_with(i).code, StatusCode::NonAffineTransform);
  // The evaluator stays usable after rejected frames.
  std::vector<gpu::Instance> batch(2, good());
  EXPECT_TRUE(evaluator->evaluate(batch).ok());
}

TEST_F(EvaluatorErrors, BatchLargerThanDeviceMemory) {
  Random rng(9);
  const uint32_t big = evaluator->add_skeleton(random_skeleton(rng, 1024, 16, 1));
  // 1024 joints x 112 bytes x 40,000 instances = 4.6 GB, more than the device heap.
  const uint64_t need = 40000ull * 1024 * 112;
  ASSERT_GT(need, ctx->device_local_heap_size());
  std::vector<gpu::Instance> batch(40000);
  for (auto& i : batch) i.skeleton = big;
  const gpu::Status s = evaluator->evaluate(batch);
  EXPECT_EQ(s.code, StatusCode::OutOfDeviceMemory) << gpu::describe(s);
  std::vector<gpu::Instance> small(3, good());
  EXPECT_TRUE(evaluator->evaluate(small).ok());
}

TEST_F(EvaluatorErrors, InstanceLargerThanOneBinding) {
  gpu::EvaluatorOptions o;
  o.max_binding_bytes = 512;  // a 10-joint skeleton needs 640 bytes of joint matrices
  evaluator = std::make_unique<gpu::Evaluator>(*ctx, o);
  const uint32_t s = evaluator->add_skeleton(skeleton_a);
  std::vector<gpu::Instance> batch(2);
  batch[0].skeleton = batch[1].skeleton = s;
  EXPECT_EQ(evaluator->evaluate(batch).code, StatusCode::BatchTooLarge);
}

TEST_F(EvaluatorErrors, UseAfterDeviceLost) {
  std::vector<gpu::Instance> batch(2, good());
  ASSERT_TRUE(evaluator->evaluate(batch).ok());
  ctx->mark_device_lost();  // what a VK_ERROR_DEVICE_LOST or a fence timeout records
  const gpu::Status s = evaluator->evaluate(batch);
  EXPECT_EQ(s.code, StatusCode::DeviceLost);
  EXPECT_EQ(s.result, VK_ERROR_DEVICE_LOST);
  Random rng(1);
  EXPECT_THROW(evaluator->add_mesh(sa, random_mesh(rng, skeleton_a, 5, 2)), VulkanError);
}

TEST_F(EvaluatorErrors, InvalidAssetsThrow) {
  Skeleton cyclic = skeleton_a;
  cyclic.parents[0] = 3;
  EXPECT_THROW(evaluator->add_skeleton(cyclic), Error);
  Clip short_clip;
  short_clip.joints.resize(3);
  EXPECT_THROW(evaluator->add_clip(sa, short_clip), Error);
  EXPECT_THROW(evaluator->add_clip(99, short_clip), Error);
  Random rng(3);
  SkinnedMesh bad = random_mesh(rng, skeleton_a, 10, 2);
  bad.joint_indices[4] = 1000;
  EXPECT_THROW(evaluator->add_mesh(sa, bad), Error);
  bad = random_mesh(rng, skeleton_a, 10, 2);
  bad.positions[2].x = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(evaluator->add_mesh(sa, bad), Error);
  // Failed uploads leave the evaluator as it was.
  EXPECT_EQ(evaluator->skeleton_count(), 2u);
  EXPECT_EQ(evaluator->mesh_count(), 1u);
  std::vector<gpu::Instance> batch(2, good());
  EXPECT_TRUE(evaluator->evaluate(batch).ok());
}

TEST_F(EvaluatorErrors, TimingsReported) {
  std::vector<gpu::Instance> batch(64, good());
  ASSERT_TRUE(evaluator->evaluate(batch).ok());
  const gpu::FrameTimings& t = evaluator->timings();
  EXPECT_TRUE(t.gpu_valid);
  EXPECT_GT(t.sample_ms, 0.0);
  EXPECT_GT(t.compose_ms, 0.0);
  EXPECT_GT(t.skin_ms, 0.0);
  EXPECT_GE(t.wall_ms, t.gpu_total_ms * 0.5);
  EXPECT_EQ(t.instances, 64u);
  EXPECT_EQ(t.vertices, 64u * 30);
}

}  // namespace
}  // namespace vkskin::test
