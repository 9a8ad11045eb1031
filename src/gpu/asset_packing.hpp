// SPDX-License-Identifier: MIT
// CPU-side packing of validated skeletons, clips and meshes into the arrays the shaders read
// (shaders/common.glsl), with key-array dedup and the per-asset records the frame planner uses.
// No Vulkan: the device copies of these arrays are device_arrays.hpp's.
#pragma once

#include "vkskin/model/clip.hpp"
#include "vkskin/model/layers.hpp"
#include "vkskin/model/mesh.hpp"
#include "vkskin/model/skeleton.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace vkskin::gpu {

// Loop iterations per unit of work, counted generously against kLoopBudget (every loop the
// kernel runs for the unit, plus kLoopOverhead for loops the compiler may add): a key search
// over n keys runs ceil(log2 n) + 1 times, slerp's 8-term series (if not unrolled) 8 times,
// polar_decompose's Newton iteration at most 20 times plus its exit, and nearest_rotation's 12
// Jacobi sweeps: a SIMD group whose lanes hold singular and regular joints at once runs both.
constexpr uint32_t kLoopOverhead = 8;
constexpr uint32_t kSlerpIterations = 9;
constexpr uint32_t kPolarIterations = 21 + 12;

struct SkeletonRec {
  uint32_t joint_base, joint_count, rest_track_base, level_base;
  uint32_t level_count, widest_level;  // hierarchy levels and the most joints on one
  std::vector<int32_t> old_to_new;
  uint64_t fingerprint = 0;  // skeleton_fingerprint of the caller's skeleton (masks are checked against it)
};
struct ClipRec {
  uint32_t skeleton, track_base;
  float duration;
  uint32_t flags;  // GpuInstance::flags for instances of this clip
  uint32_t joint_cost;  // loop iterations the sampler may spend on one joint (key searches, slerp)
  uint32_t ref_base = 0;  // texel of the default additive reference (first key time) in reference_poses
  bool dense_linear = false;  // dense with LINEAR interpolation (the layered kernel's fastest loop)
};
// A joint mask (one float per joint, evaluator joint order) and an additive reference pose (3
// texels per joint: T, R, S), both uploaded once.
struct MaskRec {
  uint32_t skeleton, base;
};
struct ReferenceRec {
  uint32_t clip, base;
  double time;
};
struct MeshRec {
  uint32_t skeleton, vertex_base, vertex_count, vertex_stride, attributes;
  uint32_t influence_base, influence_groups, skin_base, skin_count, out_stride;
  uint32_t variant;  // skin pipeline variant (records.hpp's skin_variant), without MORPH
  // Morph targets (docs/morph.md): their count (0: none) and the (target, vertex) entries stored
  // after the mesh's vertices, behind one header texel per vertex.
  uint32_t morph_targets = 0, morph_entries = 0;
};

// The packed arrays, one per texel-buffer binding of shaders/common.glsl, appended to in place.
struct HostArrays {
  static constexpr size_t kCount = 13;
  std::vector<int32_t> parents, levels;
  std::vector<glm::vec4> rest, values, inverse_binds, vertices, influence_weights, reference_poses;
  std::vector<glm::uvec4> tracks, influence_joints;
  std::vector<float> times, masks;
  std::vector<uint32_t> skin_joints;

  // Calls f on every array.
  template <class F>
  void for_each(F&& f) {
    f(parents), f(rest), f(levels), f(tracks), f(times), f(values), f(skin_joints), f(inverse_binds), f(vertices),
        f(influence_joints), f(influence_weights), f(masks), f(reference_poses);
  }
};

// Where add_* hands the grown host arrays: sync uploads their new tails (and may throw); rollback
// runs after the host arrays were truncated back because something threw once appending began.
class ArraySink {
 public:
  virtual void sync(const HostArrays& arrays) = 0;
  virtual void rollback() = 0;

 protected:
  ~ArraySink() = default;
};

// A validated, remapped mesh and its record, ready to be appended (add_mesh's first half).
struct PreparedMesh {
  SkinnedMesh mesh;
  MeshRec rec;
};

// Validated assets as the GPU sees them and their packed arrays. A failed add_* (validation or
// upload) leaves everything as it was.
struct PackedAssets {
  std::vector<Skeleton> skeletons;
  std::vector<SkeletonRec> skeleton_recs;
  std::vector<Clip> clips;
  std::vector<ClipRec> clip_recs;
  std::vector<SkinnedMesh> meshes;
  std::vector<MeshRec> mesh_recs;
  std::vector<JointMask> masks;  // evaluator joint order, fingerprint of the validated skeleton
  std::vector<MaskRec> mask_recs;
  std::vector<ReferenceRec> reference_recs;
  HostArrays arrays;
  // Key-time and key-value arrays stored once whatever the number of tracks, clips or files that
  // use them (a sampler shared by many glTF channels, clips repeating a track): content hash ->
  // (first element, element count) of candidates, compared in full before reuse.
  std::unordered_multimap<uint64_t, std::pair<uint32_t, uint32_t>> known_times, known_values;

  // Validates a copy (may reorder joints parent-before-child) and appends it; returns its id.
  uint32_t add_skeleton(const Skeleton& skeleton, ArraySink& sink);
  // Remaps the clip to the skeleton's joint order, validates and appends it; returns its id.
  uint32_t add_clip(uint32_t skeleton, const Clip& clip, ArraySink& sink);
  // add_mesh in two halves, so that the skin pipelines of the mesh's layout (rec.variant) can be
  // created in between: prepare validates and throws on bad input, add appends.
  PreparedMesh prepare_mesh(uint32_t skeleton, const SkinnedMesh& mesh) const;
  uint32_t add_mesh(PreparedMesh prepared, ArraySink& sink);
  // A mask given in the caller's joint order for the caller's skeleton (its fingerprint); stored
  // remapped. Throws for a size, fingerprint or weight (finite, [0, 1]) that does not fit.
  uint32_t add_mask(uint32_t skeleton, const JointMask& mask, ArraySink& sink);
  // The clip sampled once in double (cpu::sample_clip, clamped) at `time`, stored as float.
  uint32_t add_reference_pose(uint32_t clip, double time, ArraySink& sink);

 private:
  template <class Append>
  void append_assets(Append append, ArraySink& sink);
  template <class T>
  void pack_track(const Track<T>& track, bool dense);
  void append_reference_pose(const Skeleton& skeleton, const Clip& clip, double time);
};

// FNV-1a over bytes: the content key of key-time and key-value arrays stored once.
uint64_t content_hash(const void* data, size_t bytes);

}  // namespace vkskin::gpu
