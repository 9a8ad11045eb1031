// SPDX-License-Identifier: MIT
// Bad input to the evaluator API: each case is a clear Status (per frame) or vkskin::Error (assets);
// fence timeouts.
#include "test_util.hpp"
#include "vkskin/vk/buffer.hpp"
#include "vkskin/vk/commands.hpp"

#include "vkskin/model/error.hpp"

#include <type_traits>

namespace vkskin::test {
namespace {

using gpu::StatusCode;

// Typed ids (model/ids.hpp): the evaluator takes each kind only where it belongs; a clip id where
// a skeleton or mesh id is expected does not compile.
using gpu::Evaluator;
static_assert(std::is_invocable_v<decltype(&Evaluator::add_mesh), Evaluator&, SkeletonId, const SkinnedMesh&>);
static_assert(!std::is_invocable_v<decltype(&Evaluator::add_mesh), Evaluator&, ClipId, const SkinnedMesh&>);
static_assert(!std::is_invocable_v<decltype(&Evaluator::add_mesh), Evaluator&, uint32_t, const SkinnedMesh&>);
static_assert(!std::is_invocable_v<decltype(&Evaluator::add_clip), Evaluator&, MeshId, const Clip&>);
static_assert(!std::is_invocable_v<decltype(&Evaluator::add_reference_pose), Evaluator&, MaskId, double>);
static_assert(std::is_same_v<std::invoke_result_t<decltype(&Evaluator::add_clip), Evaluator&, SkeletonId, const Clip&>, ClipId>);
static_assert(!std::is_invocable_v<decltype(&Evaluator::mesh), const Evaluator&, ClipId>);
static_assert(!std::is_assignable_v<decltype(gpu::Instance::mesh)&, ClipId> &&
              !std::is_assignable_v<decltype(gpu::Instance::clip)&, MeshId> &&
              !std::is_assignable_v<decltype(gpu::Instance::skeleton)&, uint32_t>);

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
  SkeletonId sa, sb;
  ClipId ca, cb;
  MeshId ma;
};

TEST_F(EvaluatorErrors, GoodBatchWorks) {
  std::vector<gpu::Instance> batch(4, good());
  const gpu::Status s = evaluator->evaluate(batch);
  EXPECT_TRUE(s.ok()) << gpu::describe(s);
  EXPECT_EQ(evaluator->joint_world(3).size(), 10u);
  EXPECT_EQ(evaluator->skinned_vertices(3).positions.size(), 30u);
  EXPECT_NE(evaluator->vertex_range(0).buffer, VkBuffer(VK_NULL_HANDLE));
}

TEST_F(EvaluatorErrors, ChunkInstancesChangeNoResult) {
  // EvaluatorOptions::chunk_instances (instances per skinning thread): 37 instances at distinct
  // times skinned in chunks of 1, 5 and 16 give the same bits; 0 and 17 are refused.
  Random rng(9);
  const Skeleton s = random_skeleton(rng, 10, 4, 1);
  const Clip clip = random_clip(rng, s);
  const SkinnedMesh mesh = random_mesh(rng, s, 70, 4);
  std::vector<gpu::SkinnedOutput> first;
  for (const uint32_t chunk : {16u, 1u, 5u}) {
    gpu::EvaluatorOptions o;
    o.chunk_instances = chunk;
    gpu::Evaluator& ev = make_evaluator(o);
    gpu::Instance one;
    one.skeleton = ev.add_skeleton(s);
    one.clip = ev.add_clip(one.skeleton, clip);
    one.mesh = ev.add_mesh(one.skeleton, mesh);
    std::vector<gpu::Instance> batch(37, one);
    for (uint32_t k = 0; k < batch.size(); ++k) batch[k].time = 0.05f * float(k);
    ASSERT_TRUE(ev.evaluate(batch).ok());
    for (uint32_t k = 0; k < batch.size(); ++k) {
      const gpu::SkinnedOutput out = ev.skinned_vertices(k);
      if (chunk == 16) {
        first.push_back(out);
        continue;
      }
      EXPECT_EQ(out.positions, first[k].positions) << "chunk " << chunk << ", instance " << k;
      EXPECT_EQ(out.normals, first[k].normals) << "chunk " << chunk << ", instance " << k;
    }
  }
  // The instances differ (times past the clip's last key clamp to one pose).
  EXPECT_TRUE(std::any_of(first.begin(), first.end(), [&](const gpu::SkinnedOutput& o) { return o.positions != first[0].positions; }));
  for (const uint32_t bad : {0u, 17u}) {
    gpu::EvaluatorOptions o;
    o.chunk_instances = bad;
    EXPECT_THROW(make_evaluator(o), Error) << bad;
  }
}

TEST_F(EvaluatorErrors, EmptyBatch) {
  const gpu::Status s = evaluator->evaluate({});
  EXPECT_EQ(s.code, StatusCode::EmptyBatch);
  EXPECT_THROW(evaluator->joint_world(0), Error);  // no successful frame to read
}

TEST_F(EvaluatorErrors, UnknownIds) {
  gpu::Instance i = good();
  i.skeleton = SkeletonId(7);
  gpu::Status s = run_with(i);
  EXPECT_EQ(s.code, StatusCode::UnknownSkeleton);
  EXPECT_EQ(s.instance, 2u);
  i = good();
  i.clip = ClipId(42);
  EXPECT_EQ(run_with(i, 0).code, StatusCode::UnknownClip);
  i = good();
  i.mesh = MeshId(3);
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
  const SkeletonId big = evaluator->add_skeleton(random_skeleton(rng, 1024, 16, 1));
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
  const SkeletonId s = evaluator->add_skeleton(skeleton_a);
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
  EXPECT_THROW(evaluator->add_clip(SkeletonId(99), short_clip), Error);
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


// A frame whose fence times out (forced to 1 ns here; a slow machine does the same with the real
// 20 s) is an error that leaves the device idle before anything is freed: the evaluator's buffers
// and command buffer are destroyed below while, without the wait in vk::wait_for_fence, lavapipe's
// queue thread would still be skinning into them (the validation layer reports a destroyed
// in-use object then, and TearDown fails on it; outside the layer that was a use-after-free).
class FenceTimeout : public GpuTest {};

TEST_F(FenceTimeout, TimedOutFrameIsAnErrorAndFreesNothingInUse) {
  gpu::EvaluatorOptions o;
  o.fence_timeout_ns = 1;
  {
    // The constructor's pipeline warm-up submits too: the same error, thrown, and nothing in use freed.
    try {
      gpu::Evaluator warm(*ctx, o);
      ADD_FAILURE() << "a 1 ns warm-up did not time out";
    } catch (const VulkanError& e) {
      EXPECT_EQ(e.result(), VK_TIMEOUT) << e.what();
    }
  }
  EXPECT_TRUE(ctx->device_lost());
  EXPECT_EQ(ctx->validation_message_count(), 0u) << ctx->last_validation_message();
  ctx = std::make_unique<vk::Context>(validated_options());  // a lost device stays lost: a new one
  o.warm_pipelines = false;
  gpu::Evaluator& ev = make_evaluator(o);
  const Character w1 = make_w1_character();
  const SkeletonId s = ev.add_skeleton(w1.skeleton);
  const ClipId c = ev.add_clip(s, w1.clip);
  const MeshId m = ev.add_mesh(s, w1.mesh);
  const std::vector<gpu::Instance> crowd = w1_crowd(s, c, m, 64, 3, w1.clip.duration);
  const gpu::Status st = ev.evaluate(crowd);
  EXPECT_EQ(st.code, StatusCode::Timeout) << gpu::describe(st);
  EXPECT_NE(gpu::describe(st).find("timed out"), std::string::npos) << gpu::describe(st);
  EXPECT_TRUE(ctx->device_lost());
  // Every later frame is refused without touching the device.
  EXPECT_EQ(ev.evaluate(crowd).code, StatusCode::DeviceLost);
  evaluator.reset();  // frees the frame's buffers now: TearDown counts the validation messages
}

// vk::wait_for_fence, which every submit here waits with: after a timeout the submitted work has
// finished (its fence is signalled) by the time the error returns, so its objects can be freed.
TEST_F(FenceTimeout, WaitReturnsTheTimeoutOnlyOnceTheWorkIsDone) {
  EXPECT_EQ(ctx->fence_timeout_ns(), 60'000'000'000ull);  // ContextOptions' default
  vk::Buffer big(*ctx, 256ull << 20, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::DeviceLocal);
  const vk::CommandSlot slot = vk::make_command_slot(*ctx, VK_COMMAND_POOL_CREATE_TRANSIENT_BIT);
  VkCommandBufferBeginInfo bi{};
  bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  ASSERT_EQ(vkBeginCommandBuffer(slot.cmd, &bi), VK_SUCCESS);
  for (int k = 0; k < 8; ++k) vkCmdFillBuffer(slot.cmd, big.get(), 0, VK_WHOLE_SIZE, uint32_t(k));  // 2 GiB of stores
  ASSERT_EQ(vkEndCommandBuffer(slot.cmd), VK_SUCCESS);
  VkSubmitInfo si{};
  si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  si.commandBufferCount = 1;
  si.pCommandBuffers = &slot.cmd;
  const VkFence fence = slot.fence.get();
  ASSERT_EQ(vkQueueSubmit(ctx->queue(), 1, &si, fence), VK_SUCCESS);
  ctx->set_fence_timeout_ns(1);
  EXPECT_EQ(vk::wait_for_fence(*ctx, fence), VK_TIMEOUT);
  EXPECT_EQ(vkGetFenceStatus(ctx->device(), fence), VK_SUCCESS);  // done: nothing is in use any more
  EXPECT_TRUE(ctx->device_lost());
}

}  // namespace
}  // namespace vkskin::test
