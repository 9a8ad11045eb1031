// SPDX-License-Identifier: MIT
// GPU record layouts and binding numbers that mirror shaders/common.glsl (evaluator-internal).
// Host-side only: no Vulkan types, so that asset packing and frame planning build without Vulkan.
#pragma once

#include <glm/glm.hpp>

#include <cstdint>

namespace vkskin::gpu {

// Bindings of shaders/common.glsl.
enum Binding : uint32_t {
  kInstances, kParents, kRest, kTracks, kTimes, kValues, kLocalsOut, kLocalsIn, kWorldOut, kWorldIn,
  kSkinJoints, kInverseBinds, kSkinmatOut, kSkinmatIn, kVertices, kInfluenceJoints, kInfluenceWeights,
  kVerticesOut, kChunks, kLevels, kFrameStatus, kLayers, kMasks, kReferencePoses,
  kCullList, kCullSegments, kCullOrder, kSkinFlags, kIkRequests, kIkLists, kIkTexels,
  kInstanceTexels, kBindingCount
};

// The four per-instance frame buffers written through storage bindings.
enum FrameBuffer : uint32_t { kLocals, kWorld, kSkinmat, kVertexOut, kFrameBufferCount };

// Texels per skin joint in skinmat (SKINMAT_TEXELS_LB / _DQ of shaders/common.glsl).
constexpr uint32_t kSkinmatTexels[2] = {3, 4};
constexpr uint32_t kMaxInfluenceGroups = 64;  // skin.comp's bound on texels of 4 slots per vertex
constexpr uint32_t kStaticGroupVariants = 4;  // 1..4 texels (up to 16 slots) get unrolled pipelines
// Mesh layouts without morph targets; the same layouts with skin.comp's MORPH constant follow them.
constexpr uint32_t kMorphVariant = (kStaticGroupVariants + 1) * 4;
constexpr uint32_t kSkinVariants = 2 * kMorphVariant;
// Morph entries (target, deltas) of one vertex the skinning kernel accepts: its entry loop runs
// once per instance of a chunk, so 16 x (kMaxMorphEntries + slack) stays inside kLoopBudget
// (docs/morph.md). A mesh with a vertex moved by more targets is refused at upload.
constexpr uint32_t kMaxMorphEntries = 2048;
// Morph weights are stored as windows (docs/morph.md): the chunk-table texel of a rank and target
// holds that target's weights of the rank and the next 3 (MORPH_WINDOW of shaders/morph.glsl).
constexpr uint32_t kMorphWindow = 4;
constexpr uint32_t kInstanceDenseClip = 1;  // INSTANCE_DENSE_CLIP of shaders/common.glsl
constexpr uint32_t kLayerDenseClip = 1;     // LAYER_DENSE_CLIP of shaders/common.glsl (= kInstanceDenseClip)
constexpr uint32_t kLayerAdditive = 2;      // LAYER_ADDITIVE
constexpr uint32_t kLayerNoMask = 0xffffffffu;  // GpuLayer::mask_base of a layer without mask
// GpuInstance::flags of a layered instance: every layer's clip is dense (INSTANCE_LAYERS_DENSE),
// and the number of normal layers, which come first in its records (INSTANCE_NORMAL_SHIFT).
constexpr uint32_t kInstanceLayersDense = 2;
constexpr uint32_t kInstanceLayersLinear = 4;  // ... and every one has LINEAR interpolation
constexpr uint32_t kInstanceNormalShift = 8;
// GpuInstance::flags of a single clip: dense with LINEAR interpolation (INSTANCE_DENSE_LINEAR):
// the pose kernels' loop without the step / cubic code.
constexpr uint32_t kInstanceDenseLinear = 16;

// Variant index of a mesh layout (skin.comp's specialization constants 2-4): influence texels
// 1..kStaticGroupVariants unrolled, 0 = dynamic; attributes bit 0 normals, bit 1 tangents.
// morph: skin.comp's MORPH variant (the mesh has targets and the chunk's instances a non-zero weight).
constexpr uint32_t skin_variant(uint32_t groups, uint32_t attributes, bool morph = false) {
  return (groups <= kStaticGroupVariants ? groups : 0) * 4 + attributes + (morph ? kMorphVariant : 0);
}

// The skinning pipelines of a mesh layout (skin.comp's constants 1, 6, 7): the first dispatch per
// method and, for linear blend, culled frames (dual quaternion frames never cull), then the
// second dispatch (REDO) per method.
enum SkinKind : uint32_t { kSkinLinear, kSkinDual, kSkinLinearCulled, kRedoLinear, kRedoDual, kSkinKinds };
// The skin_flags words of a redo region's header (common.glsl): a VkDispatchIndirectCommand, the
// entry count; and per entry (a vertex row).
constexpr uint32_t kFlagHeaderWords = 4;
constexpr uint32_t kFlagEntryWords = 2;

// Mirror InstanceRec (std430) and the chunk table layout of shaders/common.glsl.
struct alignas(16) GpuInstance {
  uint32_t joint_base, joint_count, track_base, level_base;
  uint32_t local_w, world_w, local_r, world_r;
  uint32_t skin_base, skin_count, skinmat_w, skinmat_r;
  uint32_t layer_base;   // first GpuLayer of the instance's stack in the layer buffer
  uint32_t layer_count;  // 0: the single clip of track_base / time / flags; 1..8: a layer stack whose
                         // normal layers come first (stack order kept among the normal and among the
                         // additive ones), their count in flags >> kInstanceNormalShift
  float time;
  uint32_t flags;
  glm::mat4 world;
};
static_assert(sizeof(GpuInstance) == 128);

// One layer of a stack (LayerRec of shaders/common.glsl, std430, 32 bytes), read from a storage
// buffer by the pose stage. Plain values only, so that a device stage can write them:
//   track_base - first track of the layer's clip (3 per joint, T R S, evaluator joint order)
//   flags      - kLayerDenseClip when the clip has sampling.glsl's dense layout, | kLayerAdditive
//   time       - clip-local seconds, already wrap(time * speed) (gpu::clip_local_time)
//   weight     - in [0, 1]
//   mask_base  - first float of the mask in the masks texel array (one per joint), or kLayerNoMask
//   ref_base   - additive: texel of joint 0's reference translation in reference_poses (vec4 T,
//                R (xyzw), S per joint); unused for normal layers
struct GpuLayer {
  uint32_t track_base, flags;
  float time, weight;
  uint32_t mask_base, ref_base, pad0, pad1;
};
static_assert(sizeof(GpuLayer) == 32);

// One IK request of one instance (IkRec of shaders/common.glsl, std430, 128 bytes), written by
// the host per frame, its `result` by ik.comp (host-mapped, read after the fence). Joints in the
// evaluator's order; vectors as SPEC 13 has them (double rounded once); twist as its half-angle
// sine and cosine, computed on the host (no trigonometry in the kernel, shaders/ik.glsl).
struct GpuIk {
  uint32_t type;  // kIkAim | kIkHasMidAxis
  uint32_t start, mid, end;  // aim: start = the joint
  uint32_t list_base, list_count;  // the subtree in the IK list buffer (joint | tag << 24)
  uint32_t result;  // kIkReached | kIkStraight
  uint32_t pad;
  glm::vec4 target;  // w = weight
  glm::vec4 pole;    // aim: w = cos of half the largest turn (IK_LIMIT); foot lock: its state (below)
  glm::vec4 axis;    // mid_axis (two_bone, w = soften) or forward (aim)
  glm::vec4 up;
  glm::vec4 offset;
  glm::vec4 twist;   // (sin(t / 2), cos(t / 2), t != 0, 0)
};
static_assert(sizeof(GpuIk) == 128);
constexpr uint32_t kIkAim = 1, kIkHasMidAxis = 2;  // IK_AIM, IK_HAS_MID_AXIS of shaders/ik.glsl
// IK_FOOT_LOCK (up = (plant_y, fall, reach, 0), the state in target = (P, weight) and pole = (the
// unlocked end, locked + 2 planted), one 32-byte store; twist.w = 1 for FootLock::follow),
// IK_KEEP_END (tag 4 below),
// IK_TARGET_INSTANCE (pad = the instance), IK_LIMIT (aim: pole.w, offset.w = cos, sin of half
// the largest turn).
constexpr uint32_t kIkFootLock = 4, kIkKeepEnd = 8, kIkTargetInstance = 16, kIkLimit = 32;
constexpr uint32_t kIkDirect = 64;  // IK_DIRECT: its slot is solved by a direct dispatch (FramePlan::ik_slot_modes)
constexpr uint32_t kIkReached = 1, kIkStraight = 2;  // IK_REACHED, IK_STRAIGHT
constexpr uint32_t kIkTagShift = 24;  // IK_TAG_*: 0 below mid, 1 start, 2 mid, 3 below start only, 4 end and below (keep end)
struct GpuChunk {
  uint32_t vertex_base, vertex_count, influence_base, influence_groups;
  uint32_t skinmat_r, skinmat_step, vertex_w, vertex_step;
  uint32_t count;
  uint32_t list_base;  // a cull segment's first chunk: the segment's first entry in the cull list / order
  // MORPH chunks (docs/morph.md): the chunk-table texel of rank 0's first morph weight window, and
  // the mesh's target count. Texel morph_weights + r * morph_targets + t holds the weights (float
  // bits) of target t of ranks r, r + 1, r + 2, r + 3 of the cull segment.
  uint32_t morph_weights, morph_targets;
};
static_assert(sizeof(GpuChunk) == 48);

constexpr uint32_t kNoSegment = 0xffffffffu;  // NO_SEGMENT of shaders/common.glsl

// The push constants of shaders/common.glsl.
struct Push {
  uint32_t first_instance, instance_count, group_base, group_count;
  uint32_t block_first, block_count;  // loop work of one dispatch (common.glsl)
  uint32_t segment = kNoSegment;      // culled frames: the cull segment of an indirect dispatch
  uint32_t flag_header = 0, flag_base = 0;  // skin dispatches: their redo region in skin_flags (words)
  uint32_t redo_all = 0;                    // tests: every vertex row goes to the second dispatch
  uint32_t cull_rows = 0;                   // culled skin dispatches: Culler::row_texel_base()
};
static_assert(sizeof(Push) == 44);

// The FrameStatus block of shaders/common.glsl.
struct GpuFrameStatus {
  uint32_t flags, instance;
  uint32_t redone;  // vertex rows the second skinning dispatch redid
  uint32_t pad;
};

}  // namespace vkskin::gpu
