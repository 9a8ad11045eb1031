// SPDX-License-Identifier: MIT
// The skin stage's two dispatches (shaders/skin.comp): the first computes only the regular
// formula and lists the vertex rows that need SPEC 3's fallback, the second redoes those with the
// full formula. A regular vertex sent through the second (FrameOptions::redo_all_vertices) comes
// out bit for bit as the first computed it, for every pipeline kind (linear blend, culled linear
// blend, dual quaternion; normals, tangents, unrolled and run-time influence loops), and regular
// input lists nothing. Which singular-joint vertices take the second dispatch is checked in
// degenerate_test.cpp (ZeroAndFlatScaleJointsFollowSpec3).
#include "vkskin/cpu/bounds.hpp"
#include "test_util.hpp"

#include <cstring>

namespace vkskin::test {
namespace {

using gpu::Instance;

struct Outputs {
  std::vector<gpu::SkinnedOutput> per_instance;
};

class Redo : public GpuTest {
 protected:
  Outputs read(size_t count) const {
    Outputs o;
    for (uint32_t i = 0; i < count; ++i) o.per_instance.push_back(evaluator->skinned_vertices(i));
    return o;
  }

  // Instance i's outputs are the same bytes in both frames.
  static void expect_same_bits(const Outputs& a, const Outputs& b, size_t i) {
    const gpu::SkinnedOutput& x = a.per_instance[i];
    const gpu::SkinnedOutput& y = b.per_instance[i];
    ASSERT_EQ(x.positions.size(), y.positions.size());
    ASSERT_EQ(x.normals.size(), y.normals.size());
    ASSERT_EQ(x.tangents.size(), y.tangents.size());
    EXPECT_EQ(0, std::memcmp(x.positions.data(), y.positions.data(), 12 * x.positions.size())) << "instance " << i;
    EXPECT_EQ(0, std::memcmp(x.normals.data(), y.normals.data(), 12 * x.normals.size())) << "instance " << i;
    EXPECT_EQ(0, std::memcmp(x.tangents.data(), y.tangents.data(), 16 * x.tangents.size())) << "instance " << i;
  }
};

// 20 instances (a full row of 16 and a row of 4) of meshes with 4, 8 and 20 influence slots (the
// last the run-time group loop), with normals or normals and tangents, posed by a random clip.
TEST_F(Redo, RegularVerticesThroughTheSecondDispatchAreBitIdentical) {
  Random rng(17);
  gpu::Evaluator& ev = make_evaluator();
  const Skeleton s = random_skeleton(rng, 24, 6, 1);
  const SkeletonId sid = ev.add_skeleton(s);
  const ClipId clip = ev.add_clip(sid, random_clip(rng, s));
  struct Shape {
    uint32_t influences;
    bool tangents;
  };
  for (const Shape shape : {Shape{4, false}, Shape{8, true}, Shape{20, true}}) {
    SCOPED_TRACE(std::to_string(shape.influences) + " influences" + (shape.tangents ? ", tangents" : ""));
    const SkinnedMesh mesh = random_mesh(rng, s, 300, shape.influences, true, shape.tangents);
    const MeshId mid = ev.add_mesh(sid, mesh);
    std::vector<Instance> batch(20);
    for (uint32_t i = 0; i < batch.size(); ++i) {
      batch[i].skeleton = sid, batch[i].clip = clip, batch[i].mesh = mid;
      batch[i].time = 0.05f * float(i);
      batch[i].world = glm::translate(glm::mat4(1.0f), glm::vec3(float(i), 0, 0));
    }
    for (auto method : {gpu::SkinningMethod::LinearBlend, gpu::SkinningMethod::DualQuaternion}) {
      SCOPED_TRACE(method == gpu::SkinningMethod::LinearBlend ? "linear blend" : "dual quaternion");
      gpu::FrameOptions fo;
      fo.skinning = method;
      gpu::Status st = ev.evaluate(batch, fo);
      ASSERT_TRUE(st.ok()) << gpu::describe(st);
      EXPECT_EQ(ev.timings().redone_rows, 0u) << "regular input needs no fallback";
      const Outputs first = read(batch.size());
      fo.redo_all_vertices = true;
      st = ev.evaluate(batch, fo);
      ASSERT_TRUE(st.ok()) << gpu::describe(st);
      EXPECT_EQ(ev.timings().redone_rows, 2 * mesh.vertex_count()) << "two rows of instances";
      const Outputs redone = read(batch.size());
      for (size_t i = 0; i < batch.size(); ++i) expect_same_bits(first, redone, i);
    }
  }
}

// A culled frame's second dispatch finds its rows' instances through the cull list, as the
// first: W1 characters, part of them in view.
TEST_F(Redo, CulledFramesRedoTheVisibleRows) {
  const Character w1 = make_w1_character();
  gpu::Evaluator& ev = make_evaluator();
  const SkeletonId sid = ev.add_skeleton(w1.skeleton);
  const ClipId clip = ev.add_clip(sid, w1.clip);
  const MeshId mid = ev.add_mesh(sid, w1.mesh);
  const std::vector<Instance> batch = w1_crowd(sid, clip, mid, 40, 3, w1.clip.duration);
  gpu::FrameOptions fo;
  fo.cull = true;
  fo.frustum = cpu::make_frustum({{6, 4, -8}, {6, 0, 10}, 40.0, 1.0, 0.5, 30.0});
  ASSERT_TRUE(ev.evaluate(batch, fo).ok());
  EXPECT_EQ(ev.timings().redone_rows, 0u);
  const uint32_t visible = ev.timings().visible_instances;
  ASSERT_GT(visible, 0u);
  ASSERT_LT(visible, batch.size());
  const Outputs first = read(batch.size());
  fo.redo_all_vertices = true;
  ASSERT_TRUE(ev.evaluate(batch, fo).ok());
  EXPECT_EQ(ev.timings().visible_instances, visible);
  EXPECT_EQ(ev.timings().redone_rows, (visible + 15) / 16 * w1.mesh.vertex_count());
  const Outputs redone = read(batch.size());
  for (size_t i = 0; i < batch.size(); ++i) expect_same_bits(first, redone, i);
}

}  // namespace
}  // namespace vkskin::test
