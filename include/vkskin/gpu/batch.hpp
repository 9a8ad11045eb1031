// SPDX-License-Identifier: MIT
// What a GPU frame is asked to do: the instances of a batch, the frame options, the evaluator's
// compose schemes and status codes. No Vulkan types (the host-side frame planner uses them too);
// gpu/evaluator.hpp includes this header and is the one to include.
#pragma once

#include "vkskin/cpu/bounds.hpp"
#include "vkskin/model/clip.hpp"
#include "vkskin/model/ids.hpp"
#include "vkskin/model/ik.hpp"
#include "vkskin/model/layers.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <limits>
#include <span>

namespace vkskin::gpu {

constexpr uint32_t kMaxInstanceLayers = uint32_t(kMaxLayers);  ///< 8
/// An instance without its own morph weights: its mesh's default weights (SPEC 14).
constexpr uint32_t kDefaultMorphWeights = std::numeric_limits<uint32_t>::max();

struct Instance {
  SkeletonId skeleton{0};
  ClipId clip = kNoClip;  ///< a clip added for this skeleton, or kNoClip (rest pose)
  MeshId mesh = kNoMesh;  ///< a mesh added for this skeleton, or kNoMesh (pose only)
  float time = 0.0f;        ///< seconds; the clip is sampled at wrap(time * speed)
  float speed = 1.0f;
  WrapMode wrap = WrapMode::Clamp;
  glm::mat4 world{1.0f};    ///< root transform applied to every root joint
  /// A layer stack (SPEC 9): layers [layer_first, layer_first + layer_count) of the span given to
  /// Evaluator::evaluate (vkskin::Layer with the evaluator's ids: add_clip, add_mask,
  /// add_reference_pose, all of this skeleton). 0 = the single clip above; otherwise clip, time, speed and wrap above are
  /// not used. At most kMaxInstanceLayers. Instances may share layer records.
  uint32_t layer_first = 0;
  uint32_t layer_count = 0;
  /// IK requests (SPEC 13): requests [ik_first, ik_first + ik_count) of the span given to
  /// Evaluator::evaluate, applied in order after composition. Joints in the caller's order.
  uint32_t ik_first = 0;
  uint32_t ik_count = 0;
  /// Morph target weights (SPEC 14; docs/morph.md): weights [morph_first, morph_first + T) of
  /// FrameOptions::morph_weights, T the mesh's target count; kDefaultMorphWeights: the mesh's
  /// defaults. A clip's `weights` channel is sampled by the caller (cpu::sample_morph_weights, or
  /// cpu::sample_layer_morph_weights for a stack), so both backends use the same weights.
  uint32_t morph_first = kDefaultMorphWeights;
};

/// How a resident batch's IK request is driven on the device, frame after frame (SPEC 13 scenes,
/// docs/ik.md "Scenes"); parallel to the request span given to prepare_resident.
///  - FootLock (a two_bone request): ik.comp steps the lock state kept in the request's record
///    before solving: planted when the end joint's y in the instance's root space (inverse of
///    Instance::world) is <= plant_y (set_resident_plant_height per frame); a lock starts on landing (P = the end's position, weight 1),
///    is released when the foot lifts or |P - start| > reach (l1 + l2), its weight then falling by
///    `fall` per frame; the pole is the mid joint's offset from the start-end line. The request's
///    target and weight are the initial state (weight 0: unlocked).
///  - TargetInstance (an aim request): the target is instance `target_instance`'s world
///    translation of the same frame (after the stage before the pose stage wrote it).
struct IkDrive {
  enum class Kind : uint8_t { Fixed = 0, FootLock = 1, TargetInstance = 2 };
  Kind kind = Kind::Fixed;
  float plant_y = 0.0f, fall = 1.0f, reach = 1.0f;
  uint32_t target_instance = 0;
  bool follow = false;  ///< FootLock: P follows the end within reach instead of a release (scene::FootLock::follow)
};

/// A foot lock's state in a resident batch (Evaluator::resident_foot_lock); also what its frame saw.
struct FootLockState {
  bool locked = false, planted = false;
  glm::vec3 target{0.0f};       ///< P
  float weight = 0.0f;
  glm::vec3 unlocked_end{0.0f};  ///< the end joint's world position before IK, last frame
};

enum class SkinningMethod : uint8_t { LinearBlend, DualQuaternion };

/// How poses are sampled and composed (docs/performance.md, has the figures of each):
///   InstancePerLane        - the default, the measured winner on lavapipe: one kernel, one instance
///                            per lane sampling and composing its joints in order (pose.comp);
///   InstancePerLaneTwoPass - the same mapping in two kernels, local poses through memory;
///   WorkgroupPerInstance   - sampling per lane, then a workgroup per instance composing one
///                            hierarchy level per step, thread per joint, barrier between levels.
enum class ComposeScheme : uint8_t { InstancePerLane, InstancePerLaneTwoPass, WorkgroupPerInstance };

/// Animation LOD by distance (docs/gpu.md, "Culling and LOD"): an instance whose root (the translation
/// of Instance::world) lies farther than distance_2 from eye updates its pose every 2nd frame,
/// farther than distance_4 every 4th, on the frames where (frame + instance) % period == 0 (so the
/// load is even); on the others its joints keep the values of its last update (and its vertices
/// are skinned from them). Valid only for a batch equal in layout to the previous frame's (the same
/// instances in the same order): otherwise, and in the first frame, every instance updates.
/// Off by default: eval and conform stay exact.
struct LodOptions {
  bool enabled = false;
  glm::vec3 eye{0.0f};
  float distance_2 = 50.0f, distance_4 = 100.0f;
  uint64_t frame = 0;
};

/// LOD: the update period (1, 2 or 4) of an instance at `world`, and whether it updates this frame.
uint32_t lod_period(const LodOptions& lod, const glm::mat4& world) noexcept;
bool lod_updates(const LodOptions& lod, uint32_t instance, const glm::mat4& world) noexcept;

struct FrameOptions {
  SkinningMethod skinning = SkinningMethod::LinearBlend;
  /// false: pose only (W2) - joint world matrices, no skinning; instances' meshes are ignored.
  /// Joint world matrices are always produced (skinning needs them anyway).
  bool skin_vertices = true;
  /// Frustum culling (docs/gpu.md, "Culling and LOD"): pose -> cull -> skinning matrices -> skin in one
  /// command buffer; only instances whose linear blend bound meets `frustum` get skinning matrices
  /// and vertices (indirect dispatches, no host readback within the frame). Every instance still
  /// gets its pose. Culled instances have no vertex output this frame (Evaluator::vertex_range is
  /// empty, Evaluator::culled is true). Dual quaternion frames are never culled (no GPU DQS bound
  /// yet): `cull` is ignored for them and every instance is skinned.
  bool cull = false;
  cpu::Frustum frustum{};
  LodOptions lod{};  ///< per-frame evaluate() only (a resident batch ignores it)
  /// Diagnostics (tests): every skinned vertex also takes the second skinning dispatch, the one
  /// that redoes SPEC 3's fallback cases; the output must not change (docs/conventions.md, "Singular joints").
  bool redo_all_vertices = false;
  /// The morph weights instances refer to (Instance::morph_first), finite. Read during evaluate().
  std::span<const float> morph_weights{};
};

enum class StatusCode : uint8_t {
  Ok,
  EmptyBatch,          ///< no instances
  UnknownSkeleton,     ///< Status::instance names the instance
  UnknownClip,
  UnknownMesh,
  AssetMismatch,       ///< the clip or mesh was added for another skeleton
  NonFiniteTime,       ///< time or speed (or their product) is NaN or infinite
  NonFiniteTransform,  ///< world has a NaN or infinite element
  NonAffineTransform,  ///< world's last row is not 0 0 0 1 (joint matrices are affine)
  BatchTooLarge,       ///< one instance exceeds a binding, or more passes than supported
  OutOfDeviceMemory,   ///< the batch's buffers do not fit the device
  DeviceLost,          ///< the device was lost (now or in an earlier frame); recreate the Context
  Timeout,             ///< the frame did not finish within fence_timeout_ns; the device counts as lost
  VulkanFailure,       ///< another Vulkan error; Status::result has it
  LoopLimit,           ///< the batch needs more loop iterations per GPU thread than kLoopBudget allows
  NonFiniteResult,     ///< a joint matrix or skinned vertex came out NaN or infinite (float32 overflow);
                       /// Status::instance names the lowest instance to blame when known
  BadLayer,            ///< a layer stack: more than 8 layers or a range outside the layer span, a weight
                       /// outside [0, 1] or not finite, a non-finite time or speed, an unknown mode or
                       /// wrap, a reference on a normal layer; Status::layer names the layer
  UnknownMask,         ///< a layer's mask id (Status::layer)
  UnknownReference,    ///< a layer's reference id (Status::layer)
  NoResidentBatch,     ///< evaluate_resident without a prepared resident batch (or after evaluate())
  BadIk,               ///< an IK request: a range outside the request span, or a request that fails
                       /// validate_ik_request for the instance's skeleton; Status::layer names it
  NullCommandBuffer,   ///< record_frame was given VK_NULL_HANDLE
  NoRecordedFrame,     ///< finish_recorded_frame without a record_frame before it
  BadMorphWeights,     ///< an instance's morph weight range lies outside FrameOptions::morph_weights, or
                       // a weight is not finite
};

/// Loop iterations one GPU thread may run in one dispatch, all loops of the kernel together.
/// lavapipe (gallivm) ends every loop of a kernel silently once 65,535 iterations have run in total
/// per lane group (tests/gpu/loop_budget_test.cpp measures it); the evaluator splits its kernels'
/// loops into dispatches that each stay below this budget, with a margin for the loops the
/// compiler adds, and rejects a batch with StatusCode::LoopLimit where no split can.
constexpr uint32_t kLoopBudget = 49152;

/// The instance's clip-local time as the evaluator samples it: wrap(time * speed) in double
/// (cpu::wrap_time), rounded to float and, when looping, kept below the duration. The conformance
/// runner hands the same value to the CPU reference.
float clip_local_time(const Instance& instance, float duration) noexcept;
float clip_local_time(float time, float speed, WrapMode wrap, float duration) noexcept;  ///< a layer's

}  // namespace vkskin::gpu
