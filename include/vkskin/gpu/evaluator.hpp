// SPDX-License-Identifier: MIT
// The GPU evaluator: samples clips, composes hierarchies and skins meshes for a batch of instances
// with Vulkan compute, answering what the CPU reference (src/cpu/reference.hpp) answers.
//
// Errors (see model/error.hpp): asset uploads throw vkskin::Error / vkskin::VulkanError; evaluate()
// never throws and returns a Status. A frame allocates nothing once the evaluator has seen a batch
// at least that large (or reserve() was called); a larger batch grows the frame buffers first,
// which invalidates VkBuffer handles obtained earlier.
//
// Stages of a frame, each timed with GPU timestamps:
//   sample  - every joint's T, R, S from its clip, and with the default ComposeScheme also
//             local -> world (root = Instance::world), one instance per lane;
//   compose - local -> world when a separate kernel does it, then the mesh's skinning matrices
//             world * inverse_bind prepared for the skinning method;
//   skin    - world-space positions, normals, tangents (one thread per vertex, up to 16 instances),
//             morph targets applied first in the same pass (SPEC 14, docs/morph.md: weights per
//             instance from FrameOptions::morph_weights / Instance::morph_first).
// Batches whose per-instance outputs exceed maxStorageBufferRange are split into passes
// automatically; an instance's outputs never straddle two passes.
#pragma once

#include "vkskin/gpu/batch.hpp"
#include "vkskin/model/clip.hpp"
#include "vkskin/model/mesh.hpp"
#include "vkskin/model/skeleton.hpp"
#include "vkskin/vk/buffer.hpp"
#include "vkskin/vk/context.hpp"

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace vkskin::gpu {

struct EvaluatorOptions {
  uint32_t workgroup_size = 64;
  ComposeScheme compose = ComposeScheme::InstancePerLane;
  uint64_t fence_timeout_ns = 20'000'000'000ull;  ///< a frame taking longer is treated as a hang
  /// Bytes one storage-buffer binding may cover; 0 = the device's maxStorageBufferRange. Lower
  /// values force pass splitting (tests).
  uint64_t max_binding_bytes = 0;
  bool warm_pipelines = true;  ///< run every pipeline once at construction (lavapipe JIT-compiles then)
  /// Instances per skinning thread in unculled frames, 1..16 (16 measured best on lavapipe; a GPU
  /// with more lanes than vertices may prefer fewer: scripts/gpu_check.sh measures them).
  uint32_t chunk_instances = 16;
};

/// [[nodiscard]]: a frame's Status says whether its outputs exist; dropping it hides a failure.
struct [[nodiscard]] Status {
  StatusCode code = StatusCode::Ok;
  uint32_t instance = std::numeric_limits<uint32_t>::max();  ///< offending instance, when one is to blame
  VkResult result = VK_SUCCESS;
  uint32_t layer = std::numeric_limits<uint32_t>::max();  ///< offending layer (index into the layer span)

  [[nodiscard]] bool ok() const { return code == StatusCode::Ok; }
  explicit operator bool() const { return ok(); }
  const char* message() const;  ///< static text, no allocation
};
std::string describe(const Status& status);  ///< message plus instance and VkResult

/// GPU stage times: sample_ms is the sampling kernel (with ComposeScheme::InstancePerLane the fused
/// sample + compose kernel), compose_ms the composition (if separate) and the skinning matrices.
struct FrameTimings {
  bool gpu_valid = false;  ///< false when the queue has no timestamps
  double sample_ms = 0.0, compose_ms = 0.0, skin_ms = 0.0, gpu_total_ms = 0.0;
  double pose_stage_ms = 0.0;  ///< sample + compose + IK (the pose stage proper, without skinning matrices)
  double ik_ms = 0.0;  ///< the IK part of pose_stage_ms (SPEC 13: ik.comp's dispatches), 0 without IK requests
  double wall_ms = 0.0;    ///< host time of evaluate(): checks, table upload, recording, submit, wait
  double upload_ms = 0.0;  ///< host: validating the batch and writing the instance/chunk tables
  double record_ms = 0.0;  ///< host: recording the command buffer
  double submit_wait_ms = 0.0;  ///< host: vkQueueSubmit until the fence signalled
  double pre_stage_ms = 0.0;  ///< GPU: a resident batch's stage before the pose stage (agents), else 0
  double cull_ms = 0.0;       ///< GPU: the frustum cull of a culled frame (FrameOptions::cull), else 0
  /// Skinned instances of the frame: with culling, those whose bound met the frustum (read after
  /// the fence from the cull's host-mapped flags, never within the frame); `vertices` counts theirs.
  uint32_t visible_instances = 0;
  uint32_t lod_skipped = 0;  ///< instances whose pose LOD did not update this frame (FrameOptions::lod)
  /// Vertex rows (a vertex of up to 16 instances) the second skinning dispatch redid with SPEC 3's
  /// fallback: 0 on regular input.
  uint32_t redone_rows = 0;
  uint32_t passes = 0;     ///< storage-range splits of the last batch
  uint32_t instances = 0;
  uint64_t joints = 0, vertices = 0;
};

/// Where an instance's output lies, for binding as a vertex/storage buffer by the caller.
struct OutputRange {
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceSize offset = 0;
  VkDeviceSize size = 0;
  uint32_t stride = 0;  ///< bytes per element (joint matrix or vertex)
  uint32_t count = 0;   ///< joints or vertices
};

/// Skinned vertex output layout, per instance, per vertex, `stride` bytes:
///   vec4 position (xyz, w = 1), then vec4 normal (xyz, 0) when the mesh has normals, then
///   vec4 tangent (xyz, w = handedness) when it has tangents. World space (SPEC 3).
/// Joint world matrices: per instance, per joint (in the evaluator's joint order, see
/// joint_order()), one column-major mat4.
struct SkinnedOutput {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;
  std::vector<glm::vec4> tangents;
};

/// A stage recorded before the pose stage, in the same command buffer, by evaluate_resident: it may
/// rewrite the resident tables on the device (GpuInstance::world, GpuLayer time and weight; layouts in
/// records.hpp), with a compute barrier after it. frame_done() is called after the frame succeeded.
class FrameStage {
 public:
  virtual ~FrameStage() = default;
  virtual void record(VkCommandBuffer cmd) const = 0;
  virtual void frame_done() {}
};

/// The tables a resident batch's pose stage reads: one GpuInstance per instance and the GpuLayer
/// records of the layered instances (Evaluator::resident_layer_record says which is which).
struct ResidentTables {
  VkBuffer instances = VK_NULL_HANDLE;
  VkDeviceSize instance_bytes = 0;
  VkBuffer layers = VK_NULL_HANDLE;
  VkDeviceSize layer_bytes = 0;
  uint32_t instance_count = 0, layer_count = 0;
};

class Evaluator {
 public:
  explicit Evaluator(vk::Context& ctx, EvaluatorOptions options = {});
  ~Evaluator();
  Evaluator(const Evaluator&) = delete;
  Evaluator& operator=(const Evaluator&) = delete;

  /// Validates a copy (validate_skeleton, which may reorder joints parent-before-child; clips and
  /// meshes for it are given in the caller's order and remapped) and uploads it. Throws on bad input.
  SkeletonId add_skeleton(const Skeleton& skeleton);
  ClipId add_clip(SkeletonId skeleton, const Clip& clip);
  MeshId add_mesh(SkeletonId skeleton, const SkinnedMesh& mesh);
  /// Layer stacks (SPEC 9; docs/layers.md, "Layered poses"). A mask is given in the caller's joint order,
  /// built for the skeleton as the caller gave it (build_joint_mask: its fingerprint must match);
  /// it is stored once in the evaluator's joint order. A reference pose is `clip` sampled once by
  /// the CPU reference in double at `time` (clamped) and stored as float T, R, S per joint; every
  /// clip also gets one at its first key time, the default of an additive layer. Both throw
  /// vkskin::Error on bad input.
  MaskId add_mask(SkeletonId skeleton, const JointMask& mask);
  ReferenceId add_reference_pose(ClipId clip, double time);

  /// Grows the frame buffers for batches up to these totals (optional: evaluate grows on demand).
  void reserve(uint32_t instances, uint64_t joints, uint64_t skin_joints, uint64_t vertices, bool tangents = false);

  /// Evaluates one frame and waits for it. No exceptions; no allocation in steady state.
  [[nodiscard]] Status evaluate(std::span<const Instance> instances, const FrameOptions& options = {});
  /// The same with layer stacks: an instance with layer_count > 0 blends layers
  /// [layer_first, layer_first + layer_count) of `layers` (SPEC 9). Layer errors name the instance
  /// and the layer (Status::layer). The first batch with a stack creates the layered pose pipeline.
  /// (No default for options: evaluate(instances, {}) stays the single-clip call.)
  [[nodiscard]] Status evaluate(std::span<const Instance> instances, std::span<const Layer> layers, const FrameOptions& options);
  /// The same with IK (SPEC 13, docs/ik.md): an instance with ik_count > 0 applies requests
  /// [ik_first, ik_first + ik_count) of `ik` (joints in the caller's order) in order after
  /// composition, in the pose stage (ik.comp). BadIk names the instance and the request
  /// (Status::layer); a request whose subtree needs more loop iterations than kLoopBudget is
  /// LoopLimit. Resident batches take theirs in prepare_resident.
  [[nodiscard]] Status evaluate(std::span<const Instance> instances, std::span<const Layer> layers, std::span<const IkRequest> ik,
                  const FrameOptions& options);
  /// Engine integration (docs/library.md, "Frames in your command buffer"): the same frame as
  /// evaluate(), recorded into `cmd`, a primary command buffer of the caller in the recording state
  /// on a queue family with compute (the Context's device). Nothing is submitted: the caller submits
  /// `cmd` with its own semaphores and fence, and after that fence calls finish_recorded_frame(),
  /// which checks the frame (NonFiniteResult) and makes its outputs readable. The recorded commands
  /// end with a barrier from the compute writes to later compute-shader and transfer reads; to draw
  /// the outputs as vertex buffers in the same buffer, record a VkMemoryBarrier from
  /// COMPUTE_SHADER / SHADER_WRITE to VERTEX_INPUT / VERTEX_ATTRIBUTE_READ after it. One frame in
  /// flight per evaluator: its tables live in the evaluator's buffers, so do not call evaluate,
  /// record_frame or prepare_resident again before that fence signalled. vertex_range() and
  /// joint_world_range() answer as soon as record_frame returned (the buffers the commands write).
  [[nodiscard]] Status record_frame(VkCommandBuffer cmd, std::span<const Instance> instances,
                                    std::span<const Layer> layers = {}, std::span<const IkRequest> ik = {},
                                    const FrameOptions& options = {});
  [[nodiscard]] Status finish_recorded_frame();
  /// What request `request` of `instance` gave in the last frame: reached (SPEC 13), and
  /// straight_chain when it had no mid_axis on a straight chain (no correction; an error for eval).
  struct IkOutcome {
    bool reached = false, straight_chain = false;
  };
  [[nodiscard]] IkOutcome ik_outcome(uint32_t instance, uint32_t request) const;  ///< throws Error on misuse
  const FrameTimings& timings() const { return timings_; }

  /// A resident batch (docs/scenes.md, "Agent stage"): planned, checked and its tables written once, then
  /// run frame after frame by evaluate_resident without re-uploading anything; `before_pose`
  /// (optional) is recorded ahead of the pose stage and may rewrite the tables on the device. Any
  /// evaluate() call ends the resident batch (its tables are overwritten); evaluate_resident then
  /// returns NoResidentBatch. Same Status rules as evaluate().
  [[nodiscard]] Status prepare_resident(std::span<const Instance> instances, std::span<const Layer> layers, const FrameOptions& options);
  /// The same with IK requests driven on the device (IkDrive, parallel to `ik`; empty: all Fixed):
  /// the records stay resident, so a foot lock's state carries from frame to frame.
  [[nodiscard]] Status prepare_resident(std::span<const Instance> instances, std::span<const Layer> layers,
                                        std::span<const IkRequest> ik, std::span<const IkDrive> drives,
                                        const FrameOptions& options);
  [[nodiscard]] Status evaluate_resident(FrameStage* before_pose = nullptr);
  /// A resident foot lock's state (request `request` of `instance`), read after a frame or set
  /// between frames (a jump to another frame seeds it from the reference). Throw Error on misuse.
  FootLockState resident_foot_lock(uint32_t instance, uint32_t request) const;
  void set_resident_foot_lock(uint32_t instance, uint32_t request, const FootLockState& state);
  /// The frame's plant height (IkDrive::plant_y) of a resident foot lock, between frames.
  void set_resident_plant_height(uint32_t instance, uint32_t request, float plant_y);
  ResidentTables resident_tables() const;  ///< empty when there is no resident batch
  /// Turns culling of the resident batch's frames on with `frustum` (copied), or off (nullptr),
  /// from the next evaluate_resident; the last frame's outputs count as gone (frame_ok false).
  [[nodiscard]] Status set_resident_culling(const cpu::Frustum* frustum);
  /// New morph weights (SPEC 14) for the resident batch's next frames: the same layout as
  /// prepare_resident's FrameOptions::morph_weights (same size; instances keep their morph_first),
  /// written into the batch's host-visible table, nothing allocated. A resident batch morphs every
  /// instance of a mesh with targets (zero weights included), so any weight may change; instances
  /// with kDefaultMorphWeights keep the mesh's defaults. BadMorphWeights for another size or a
  /// non-finite weight (nothing written then); NoResidentBatch without a batch. Call between frames.
  [[nodiscard]] Status set_resident_morph_weights(std::span<const float> weights);
  /// The GpuLayer record (index into ResidentTables::layers) that layer `layer` of instance
  /// `instance`'s stack was written to (each layered instance has its own records, ordered as the
  /// pose kernel reads them); UINT32_MAX when the instance runs as a single clip or out of range.
  uint32_t resident_layer_record(uint32_t instance, uint32_t layer) const;

  /// Readback of the last frame (slow helpers for tests and the CLI; they throw on misuse).
  /// joint_world returns matrices in the caller's original joint order.
  std::vector<glm::mat4> joint_world(uint32_t instance) const;
  SkinnedOutput skinned_vertices(uint32_t instance) const;
  OutputRange joint_world_range(uint32_t instance) const;
  /// Chosen joints of many instances in one readback (a crowd's feet, frame after frame):
  /// out[k] = world matrix of joint refs[k].joint (caller order) of instance refs[k].instance.
  struct JointRef {
    uint32_t instance = 0, joint = 0;
  };
  void read_joints(std::span<const JointRef> refs, std::span<glm::mat4> out) const;
  /// Size 0 when the instance was not skinned this frame: no mesh, pose only, or culled.
  OutputRange vertex_range(uint32_t instance) const;
  /// True when the last frame culled the instance (FrameOptions::cull): it has its joints but no
  /// vertices this frame (vertex_range empty, skinned_vertices empty; the buffer keeps old values).
  bool culled(uint32_t instance) const;

  /// Validated assets as the GPU sees them (the conformance runner feeds them to the CPU reference).
  size_t skeleton_count() const;
  size_t clip_count() const;
  size_t mesh_count() const;
  const Skeleton& skeleton(SkeletonId id) const;
  const Clip& clip(ClipId id) const;
  const SkinnedMesh& mesh(MeshId id) const;
  SkeletonId clip_skeleton(ClipId clip) const;
  SkeletonId mesh_skeleton(MeshId mesh) const;
  size_t mask_count() const;
  const JointMask& mask(MaskId id) const;  ///< in the evaluator's joint order (validated skeleton's fingerprint)
  SkeletonId mask_skeleton(MaskId mask) const;
  size_t reference_count() const;
  LayerReference reference(ReferenceId id) const;  ///< {clip id, time}
  /// old_to_new of validate_skeleton: the caller's joint j is the evaluator's joint_order(s)[j].
  const std::vector<int32_t>& joint_order(SkeletonId skeleton) const;

  vk::Context& context() const { return ctx_; }
  uint64_t device_memory_bytes() const;  ///< asset + frame buffers
  /// Asset bytes uploaded since construction: arrays grow append-only with doubling capacity and
  /// equal key arrays are stored once, so this stays within a small factor of the assets' size.
  uint64_t asset_upload_bytes() const;

 private:
  struct Impl;
  Status begin_frame(std::span<const Instance> instances, std::span<const Layer> layers, std::span<const IkRequest> ik,
                     const FrameOptions& options);
  Status end_frame(uint32_t instance_count);
  vk::Context& ctx_;
  std::unique_ptr<Impl> impl_;
  FrameTimings timings_;
};

}  // namespace vkskin::gpu
