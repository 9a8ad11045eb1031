// SPDX-License-Identifier: MIT
// GPU frustum culling of skinned instances (shaders/cull.comp; docs/gpu.md, "Culling and LOD"): from the
// joint world matrices the evaluator's pose stage leaves on the device and per-mesh joint spheres
// (model/bounds.hpp), each instance's conservative linear blend box is tested against a frustum
// and the visible instances are compacted into a list with a VkDispatchIndirectCommand, so a
// later stage can dispatch over them without the host reading the count.
//
// A separable piece for now: it reads the evaluator's world buffer (Evaluator::joint_world_range)
// and records into any command buffer, or runs standalone. The visible list is in no particular
// order (atomic compaction); cpu::visible_instances is the reference set.
//
// Linear blend bounds only: a dual quaternion frame must not be culled with them (DQS vertices
// leave the LBS hull; cpu::dual_quaternion_bounds has the DQS bound, not yet on the GPU).
//
// Errors: construction, add_mesh, prepare and run throw vkskin::Error / vkskin::VulkanError.
// record() neither throws nor allocates.
#pragma once

#include "vkskin/cpu/bounds.hpp"
#include "gpu/asset_packing.hpp"
#include "gpu/frame_plan.hpp"
#include "vkskin/model/mesh.hpp"
#include "vkskin/vk/buffer.hpp"
#include "vkskin/vk/commands.hpp"
#include "vkskin/vk/context.hpp"
#include "vkskin/vk/handles.hpp"
#include "vkskin/vk/pipeline.hpp"

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace vkskin::gpu {

struct CullerOptions {
  // Skin joints one lane maps per dispatch: each is one loop iteration, so this stays well under
  // kLoopBudget (batch.hpp); meshes with more joints take more dispatches. Tests lower it.
  uint32_t joint_block = 16384;
};

// One instance to cull: its culler mesh and where its joint world matrices lie in the world
// buffer, as Evaluator::joint_world_range(i) gives them (offset in bytes, joint count).
struct CullInstance {
  uint32_t mesh = 0;
  VkDeviceSize world_offset = 0;
  uint32_t joint_count = 0;
  // Evaluator frames: the cull segment the instance is skinned in (kNoCullSegment: none) and its
  // rank there; a visible instance's rank is appended to the segment's list.
  uint32_t segment = 0xffffffffu;
  uint32_t rank = 0;
};
constexpr uint32_t kNoCullSegment = 0xffffffffu;

// An evaluator frame's cull segment (docs/gpu.md, "Culling and LOD"): its ranks are listed from
// list_base (segments do not overlap), and its skin dispatch has vertex_groups workgroups in x.
struct CullSegment {
  uint32_t list_base = 0, vertex_groups = 0;
  uint32_t ranks = 0;  // the segment's ranks (at most kMaxCullSegment)
};

// The visible buffer's layout (cull.comp's Visible): a 32-byte header, then one uint per instance.
struct CullHeader {
  uint32_t visible_count;
  uint32_t dispatch[3];  // VkDispatchIndirectCommand: ceil(visible_count / group_divisor), 1, 1
  uint32_t unbounded_count;
  uint32_t pad[3];
};
static_assert(sizeof(CullHeader) == 32);

struct CullReadback {
  CullHeader header{};
  std::vector<uint32_t> visible;  // sorted ascending here (the device order is arbitrary)
  std::vector<cpu::Aabb> boxes;   // per instance, as the kernel computed them (float)
};

class Culler {
 public:
  explicit Culler(vk::Context& ctx, CullerOptions options = {});
  ~Culler();
  Culler(const Culler&) = delete;
  Culler& operator=(const Culler&) = delete;

  // The mesh as the evaluator holds it (Evaluator::mesh(id)): its skin_joints index the joints of
  // the world buffer's per-instance matrices. Re-uploads the sphere table (not a per-frame path).
  uint32_t add_mesh(const SkinnedMesh& mesh);
  // A mesh record without a bound: its instances are always visible (counted as unbounded).
  uint32_t add_unbounded_mesh();

  // Writes the instance table and binds `world` (bytes [0, world_bytes), storage + uniform texel
  // usage, such as the evaluator's world buffer). Grows the buffers when the batch is larger
  // (allocating only then). Throws for an unknown mesh, a mesh whose joints exceed the instance's
  // joint_count, an offset not at a vec4, or a world range beyond maxTexelBufferElements.
  void prepare(std::span<const CullInstance> instances, VkBuffer world, VkDeviceSize world_bytes);
  // An evaluator frame: also per instance its visible flag, and per segment the visible ranks
  // and the indirect records of skin_matrices (workgroups of `segment_divisor` lanes) and skin.
  // `order` maps list_base + rank to the instance (read by skin_matrices.comp).
  void prepare(std::span<const CullInstance> instances, VkBuffer world, VkDeviceSize world_bytes,
               std::span<const CullSegment> segments, std::span<const uint32_t> order, uint32_t segment_divisor);

  // Records the cull of the prepared batch: clears the header, one dispatch per joint block, the
  // indirect record, then a barrier making list and record visible to compute shaders, indirect
  // dispatch, transfer and host. The world buffer's writes must be made visible to compute
  // shader reads before it (the caller's barrier). group_divisor > 0.
  void record(VkCommandBuffer cmd, const cpu::Frustum& frustum, uint32_t group_divisor = 64) const;

  // Standalone: records, submits and waits; returns the GPU time of the cull in ms (host wall
  // time where the queue has no timestamps).
  double run(const cpu::Frustum& frustum, uint32_t group_divisor = 64);

  CullReadback readback() const;  // slow: downloads the header, list and boxes

  VkBuffer visible_buffer() const { return visible_.get(); }
  static constexpr VkDeviceSize kDispatchOffset = 4;               // of the indirect record
  static constexpr VkDeviceSize kListOffset = sizeof(CullHeader);  // of the index list
  uint32_t dispatches() const;  // joint blocks of the prepared batch (plus one for the record)
  uint32_t instance_count() const { return instance_count_; }

  // Evaluator frames. Per segment 32 bytes: {visible count, skin_matrices' record}, {skin's record, 0}.
  VkBuffer segment_buffer() const { return segments_.get(); }
  static constexpr VkDeviceSize kSegmentBytes = 32;
  static constexpr VkDeviceSize kSkinMatrixRecord = 4;  // offsets within a segment
  static constexpr VkDeviceSize kSkinRecord = 16;
  VkBufferView segment_view() const { return segments_view_.get(); }  // RGBA32UI, 2 texels per segment
  VkBufferView list_view() const { return list_view_.get(); }         // RGBA32UI: 4 entries per texel
  // The entry where the segments' rank masks start in the list (cull.comp), and the RGBA32UI
  // texel where skin.comp's rows start (common.glsl's cull_list).
  uint32_t window_base() const { return list_capacity_; }
  uint32_t row_texel_base() const { return (list_capacity_ + list_capacity_ / 32) / 4; }
  VkBufferView order_view() const { return order_view_.get(); }       // R32UI
  // Per instance of the last evaluator frame, 1 = visible (host-mapped: valid after its fence).
  const uint32_t* visible_flags() const { return static_cast<const uint32_t*>(flags_.mapped()); }
  // The world buffer was replaced (its handle may be reused): the next prepare makes a new view.
  void forget_world() {
    world_ = VK_NULL_HANDLE;
    world_bytes_ = 0;
  }
  // Changes whenever a buffer or view above is replaced (descriptor sets must be rewritten).
  uint64_t generation() const { return generation_; }

 private:
  void grow(uint32_t instances);
  void grow_segments(uint32_t segments);
  void grow_list(uint32_t entries);
  void write_descriptors();

  vk::Context& ctx_;
  CullerOptions options_;
  std::vector<glm::vec4> spheres_;
  std::vector<uint32_t> sphere_joints_;
  struct MeshRecord {
    uint32_t first = 0, count = 0, slack_bits = 0, max_joint = 0;
  };
  std::vector<MeshRecord> meshes_;
  vk::Buffer sphere_buffer_, joint_buffer_, mesh_buffer_;
  vk::UniqueBufferView sphere_view_, joint_view_, world_view_;
  vk::Buffer instance_buffer_, box_buffer_, visible_;
  uint32_t capacity_ = 0, instance_count_ = 0, max_skin_joints_ = 0;
  VkBuffer world_ = VK_NULL_HANDLE;
  VkDeviceSize world_bytes_ = 0;
  bool descriptors_dirty_ = true;
  // Evaluator frames.
  vk::Buffer flags_, segments_, segment_info_, list_, order_;
  vk::UniqueBufferView segments_view_, list_view_, order_view_;
  uint32_t segment_capacity_ = 0, segment_count_ = 0, segment_divisor_ = 64, list_capacity_ = 0;
  uint64_t generation_ = 0;

  vk::ComputeLayout layout_;
  vk::UniquePipeline pipeline_;
  vk::UniqueDescriptorPool pool_;
  VkDescriptorSet set_ = VK_NULL_HANDLE;
  vk::CommandSlot commands_;
  vk::UniqueQueryPool queries_;
};

// The evaluator's culling state (docs/gpu.md, "Culling and LOD"): the Culler, created on the first
// culled frame with every mesh's joint spheres (a mesh without skin joints gets the unbounded
// record), and its per-frame tables written from the frame plan's placements and segments.
class FrameCuller {
 public:
  // The cull of a planned frame of `count` instances whose joint matrices are in `world`. Throws
  // as Culler::prepare / add_mesh; allocates only when the batch grows. Returns true when the
  // culler's buffers or views changed (descriptor sets that name them must be rewritten).
  bool prepare(vk::Context& ctx, const PackedAssets& assets, const FramePlan& plan, uint32_t count, VkBuffer world,
               VkDeviceSize world_bytes, uint32_t workgroup_size);
  Culler* culler() const { return culler_.get(); }

 private:
  std::unique_ptr<Culler> culler_;
  std::vector<uint32_t> mesh_;  // evaluator mesh -> culler mesh
  uint32_t unbounded_ = 0;      // the culler's mesh record without a bound
  uint64_t generation_ = 0;
  std::vector<CullInstance> instances_;
  std::vector<CullSegment> segments_;
};

}  // namespace vkskin::gpu
