// SPDX-License-Identifier: MIT
// One asset evaluated at one time on either backend, in file order (what `eval` and `conform`
// report). Both backends answer from the same validated Asset.
#pragma once

#include "vkskin/cpu/reference.hpp"
#include "vkskin/cpu/joint_worlds.hpp"
#include "vkskin/gpu/evaluator.hpp"
#include "vkskin/io/asset.hpp"

#include <glm/glm.hpp>

#include <map>
#include <optional>
#include <span>
#include <vector>

namespace vkskin {

struct PrimitiveResult {
  std::vector<glm::dvec3> positions;
  std::vector<glm::dvec3> normals;  ///< empty when the mesh has none
  std::vector<double> morph_weights;  ///< the effective weights (SPEC 14); empty without targets
  /// Empty when the mesh has none: xyz skinned (unit), w the mesh's handedness.
  std::vector<glm::dvec4> tangents;
};

/// Effective morph weights (SPEC 14) per entry of Asset::meshes: a clip's at `time` (clamped, as
/// eval samples), the defaults without a clip; or a layer stack's (SPEC 9 rules).
using MorphWeights = std::vector<std::vector<double>>;
MorphWeights clip_morph_weights(const io::Asset& asset, std::optional<size_t> clip, double time);
MorphWeights layer_morph_weights(const io::Asset& asset, std::span<const JointMask> masks, const LayerStack& stack);

struct AssetPose {
  std::vector<glm::dmat4> node_world;  ///< file node (glTF) / file joint (BVH) order
  std::vector<PrimitiveResult> primitives;  ///< parallel to Asset::meshes
};

AssetPose evaluate_cpu(const io::Asset& asset, std::optional<size_t> clip, double time, bool dual_quaternion = false,
                       const glm::dmat4& root = glm::dmat4(1.0));

/// What one instance evaluates (as `eval --layer ... --ik ...` does): a clip's pose, or a layer
/// stack's (SPEC 9) over `masks`, then IK requests in order (SPEC 13), with the morph weights that
/// go with the clip or the stack (SPEC 14).
struct PoseInput {
  std::optional<size_t> clip;           ///< index into Asset::clips; none: the rest pose
  double time = 0.0;                    ///< seconds, clamped to the clip (the eval rule)
  const LayerStack* layers = nullptr;   ///< when set, used instead of clip and time
  std::span<const JointMask> masks;     ///< the stack's masks (Layer::mask indexes them)
  std::span<const IkRequest> ik;        ///< targets in the world frame (root included)
  bool dual_quaternion = false;
  glm::dmat4 root{1.0};                 ///< the instance's world transform
};
/// `reached`, when given, gets one flag per IK request. Throws vkskin::Error as
/// cpu::sample_layer_stack and cpu::apply_ik do ("ik request K: FIELD").
AssetPose evaluate_cpu(const io::Asset& asset, const PoseInput& input, std::vector<bool>* reached = nullptr);

/// The same from a local pose already sampled (a single clip's, or a layer stack's: SPEC 9), with
/// the morph weights that go with it (nullptr: the default weights).
AssetPose evaluate_cpu_pose(const io::Asset& asset, const cpu::LocalPose& pose, bool dual_quaternion = false,
                            const glm::dmat4& root = glm::dmat4(1.0), const MorphWeights* morph_weights = nullptr);
/// evaluate_cpu for a consumer that reads one node at a time (eval): the same numbers, but only the
/// world matrices of parents and skin joints are held (cpu::JointWorlds), not one per node.
struct StreamedPose {
  cpu::JointWorlds joints;                  ///< skeleton joint order; node n is joint_of_node[n]
  std::vector<PrimitiveResult> primitives;  ///< parallel to Asset::meshes
};
StreamedPose evaluate_cpu_streamed(const io::Asset& asset, std::optional<size_t> clip, double time,
                                   bool dual_quaternion = false);

/// Evaluator clip ids of an asset, parallel to Asset::clips. A clip is uploaded the first time its
/// id is asked for, so that a command using one clip of a file with K clips uploads one (SPEC 8:
/// loading costs O(keys used)). The evaluator and the asset must outlive this.
class GpuClips {
 public:
  GpuClips() = default;
  GpuClips(gpu::Evaluator& evaluator, const io::Asset& asset, SkeletonId skeleton);
  ClipId operator[](size_t clip) const;  ///< uploads on first use; throws as Evaluator::add_clip
  size_t size() const { return ids_.size(); }

 private:
  gpu::Evaluator* evaluator_ = nullptr;
  const io::Asset* asset_ = nullptr;
  SkeletonId skeleton_;
  mutable std::vector<ClipId> ids_;  ///< kNoClip until uploaded
};

/// The asset's skeleton and meshes uploaded once to an evaluator; clips on first use.
struct GpuAsset {
  SkeletonId skeleton;
  GpuClips clips;              ///< parallel to Asset::clips
  std::vector<MeshId> meshes;  ///< parallel to Asset::meshes
  /// The masks and reference poses upload_layer_stack has uploaded, by value: a stack uploaded
  /// again (a script evaluating in a loop) reuses them instead of growing the evaluator.
  std::map<std::pair<uint64_t, std::vector<float>>, MaskId> masks;  ///< by (JointMask::skeleton, weights)
  std::map<std::pair<ClipId, double>, ReferenceId> references;  ///< by (Asset::clips index, time)
};
GpuAsset upload_asset(gpu::Evaluator& evaluator, const io::Asset& asset);

/// One pose on the GPU: one instance per skinned primitive (an instance skins one mesh).
AssetPose evaluate_gpu(gpu::Evaluator& evaluator, const GpuAsset& uploaded, const io::Asset& asset,
                       std::optional<size_t> clip, double time, bool dual_quaternion = false);

/// evaluate_gpu for eval: the world matrices stay float32 (64 bytes a node, not a dmat4 copy of
/// 128); node n's is joint_world[joint_of_node[n]].
struct GpuStreamedPose {
  std::vector<glm::mat4> joint_world;       ///< skeleton joint order
  std::vector<PrimitiveResult> primitives;  ///< parallel to Asset::meshes
};
GpuStreamedPose evaluate_gpu_streamed(gpu::Evaluator& evaluator, const GpuAsset& uploaded, const io::Asset& asset,
                                      std::optional<size_t> clip, double time, bool dual_quaternion = false);

/// A layer stack over the asset's clips and `masks` (ids as indices: Asset::clips, `masks`,
/// stack.references) as the same layers with the evaluator's ids: clip k becomes uploaded.clips[k]
/// (uploaded on first use), a mask or reference the id add_mask or add_reference_pose gave it on
/// its first upload (uploaded.masks, uploaded.references); time, speed and weight are kept (the
/// evaluator rounds them to float).
std::vector<Layer> upload_layer_stack(gpu::Evaluator& evaluator, GpuAsset& uploaded, const LayerStack& stack,
                                      const std::vector<JointMask>& masks);
/// A layered pose on the GPU as evaluate_gpu_streamed gives a clip's: every instance (one per
/// skinned primitive) blends the same records.
/// morph_weights: the stack's (layer_morph_weights), per mesh.
GpuStreamedPose evaluate_gpu_layers_streamed(gpu::Evaluator& evaluator, const GpuAsset& uploaded, const io::Asset& asset,
                                             std::span<const Layer> layers, const MorphWeights& morph_weights,
                                             bool dual_quaternion = false);

/// SPEC 13's `reached` of instance `instance`'s first `request_count` IK requests in the last GPU
/// frame. A straight chain without mid_axis throws Error("ik request K: mid_axis", ...) as
/// cpu::apply_ik does.
std::vector<bool> gpu_ik_reached(const gpu::Evaluator& evaluator, uint32_t instance, size_t request_count);

/// IK (SPEC 13) on the GPU: a clip's pose (`layers` empty) or a layer stack's, with `ik` applied on
/// every instance; `reached` per request. A straight chain without mid_axis throws
/// Error("ik request K: mid_axis", ...) as cpu::apply_ik does.
GpuStreamedPose evaluate_gpu_ik_streamed(gpu::Evaluator& evaluator, const GpuAsset& uploaded, const io::Asset& asset,
                                         std::optional<size_t> clip, double time, std::span<const Layer> layers,
                                         const MorphWeights& morph_weights, std::span<const IkRequest> ik,
                                         bool dual_quaternion, std::vector<bool>& reached);

AssetPose evaluate_gpu_layers(gpu::Evaluator& evaluator, const GpuAsset& uploaded, const io::Asset& asset,
                              std::span<const Layer> layers, const MorphWeights& morph_weights,
                              bool dual_quaternion = false);

/// Reads back one character of the last GPU frame: instances first .. first + meshes - 1 hold its
/// skinned primitives in Asset::meshes order (instance `first` alone when it has no mesh).
/// morph_weights: what the frame used, per mesh (the effective weights printed); null: the defaults.
AssetPose read_gpu_pose(const gpu::Evaluator& evaluator, const io::Asset& asset, uint32_t first,
                        const MorphWeights* morph_weights = nullptr);

}  // namespace vkskin
