// SPDX-License-Identifier: MIT
#include "vkskin/runtime/evaluate.hpp"

#include "vkskin/cpu/ik.hpp"
#include "vkskin/cpu/layers.hpp"
#include "vkskin/cpu/reference.hpp"
#include "vkskin/model/error.hpp"

#include <utility>

namespace vkskin {
namespace {

// result[n] = world[joint_of_node[n]]. joint_of_node is a permutation (every joint is one node):
// then the matrices are moved in place, cycle by cycle, instead of copied (128 bytes a node; a
// file of 10^6 nodes would hold both). Anything else is copied as before.
std::vector<glm::dmat4> to_node_order(std::vector<glm::dmat4> world, const std::vector<int32_t>& joint_of_node) {
  const size_t n = joint_of_node.size();
  std::vector<bool> seen(n, false);
  bool permutation = world.size() == n;
  for (size_t k = 0; permutation && k < n; ++k) {
    const int32_t j = joint_of_node[k];
    permutation = j >= 0 && size_t(j) < n && !seen[size_t(j)];
    if (permutation) seen[size_t(j)] = true;
  }
  if (!permutation) {
    std::vector<glm::dmat4> out;
    out.reserve(n);
    for (int32_t joint : joint_of_node) out.push_back(world.at(size_t(joint)));
    return out;
  }
  // seen[k] now means "slot k still holds joint k's matrix" until its cycle is moved.
  for (size_t start = 0; start < n; ++start) {
    if (!seen[start]) continue;
    const glm::dmat4 first = world[start];
    size_t k = start;
    while (size_t(joint_of_node[k]) != start) {
      const size_t from = size_t(joint_of_node[k]);
      world[k] = world[from];
      seen[k] = false;
      k = from;
    }
    world[k] = first;
    seen[k] = false;
  }
  return world;
}

// Mesh m's primitive: morphed with weights[m] (SPEC 14), then skinned.
template <class Worlds>
PrimitiveResult morph_and_skin(const SkinnedMesh& mesh, const Worlds& world, std::vector<double> weights,
                               bool dual_quaternion) {
  const std::vector<glm::dmat4> joints = cpu::skinning_matrices(mesh, world);
  cpu::SkinnedVertices v = cpu::skin_morphed(mesh, joints, weights, dual_quaternion);
  PrimitiveResult out{std::move(v.positions), std::move(v.normals), std::move(weights), {}};
  out.tangents.reserve(v.tangents.size());
  for (size_t i = 0; i < v.tangents.size(); ++i) out.tangents.emplace_back(v.tangents[i], double(mesh.tangents[i].w));
  return out;
}

}  // namespace

MorphWeights clip_morph_weights(const io::Asset& asset, std::optional<size_t> clip, double time) {
  const Clip* c = clip ? &asset.clips.at(*clip) : nullptr;
  MorphWeights out;
  for (const SkinnedMesh& mesh : asset.meshes) out.push_back(cpu::sample_morph_weights(mesh, c, time));
  return out;
}

MorphWeights layer_morph_weights(const io::Asset& asset, std::span<const JointMask> masks, const LayerStack& stack) {
  MorphWeights out;
  for (const SkinnedMesh& mesh : asset.meshes) {
    out.push_back(cpu::sample_layer_morph_weights(mesh, asset.skeleton, asset.clips, masks, stack));
  }
  return out;
}

AssetPose evaluate_cpu(const io::Asset& asset, std::optional<size_t> clip, double time, bool dual_quaternion,
                       const glm::dmat4& root) {
  const Clip* c = clip ? &asset.clips[*clip] : nullptr;
  const MorphWeights weights = clip_morph_weights(asset, clip, time);
  return evaluate_cpu_pose(asset, cpu::sample_clip(asset.skeleton, c, time, WrapMode::Clamp), dual_quaternion, root,
                           &weights);
}

AssetPose evaluate_cpu(const io::Asset& asset, const PoseInput& input, std::vector<bool>* reached) {
  const LayerStack* stack = input.layers;
  cpu::LocalPose local =
      stack ? cpu::sample_layer_stack(asset.skeleton, asset.clips, input.masks, *stack)
            : cpu::sample_clip(asset.skeleton, input.clip ? &asset.clips.at(*input.clip) : nullptr, input.time,
                               WrapMode::Clamp);
  if (!input.ik.empty()) {
    std::vector<glm::dmat4> world = cpu::compose(asset.skeleton, local, input.root);
    std::vector<bool> flags = cpu::apply_ik(asset.skeleton, local, world, input.ik, input.root);
    if (reached) *reached = std::move(flags);
  } else if (reached) {
    reached->clear();
  }
  const MorphWeights weights = stack ? layer_morph_weights(asset, input.masks, *stack)
                                     : clip_morph_weights(asset, input.clip, input.time);
  return evaluate_cpu_pose(asset, local, input.dual_quaternion, input.root, &weights);
}

AssetPose evaluate_cpu_pose(const io::Asset& asset, const cpu::LocalPose& pose, bool dual_quaternion,
                            const glm::dmat4& root, const MorphWeights* morph_weights) {
  const std::vector<glm::dmat4> world = cpu::compose(asset.skeleton, pose, root);
  AssetPose out;
  for (size_t m = 0; m < asset.meshes.size(); ++m) {
    const SkinnedMesh& mesh = asset.meshes[m];
    std::vector<double> weights = morph_weights ? morph_weights->at(m) : cpu::sample_morph_weights(mesh, nullptr, 0.0);
    out.primitives.push_back(morph_and_skin(mesh, world, std::move(weights), dual_quaternion));
  }
  out.node_world = to_node_order(std::move(world), asset.joint_of_node);
  return out;
}

StreamedPose evaluate_cpu_streamed(const io::Asset& asset, std::optional<size_t> clip, double time,
                                   bool dual_quaternion) {
  const Clip* c = clip ? &asset.clips[*clip] : nullptr;
  std::vector<bool> skin_joints(asset.skeleton.joint_count(), false);
  for (const SkinnedMesh& mesh : asset.meshes) {
    for (int32_t j : mesh.skin_joints) {
      if (j >= 0 && size_t(j) < skin_joints.size()) skin_joints[size_t(j)] = true;
    }
  }
  StreamedPose out{cpu::JointWorlds(asset.skeleton, c, time, WrapMode::Clamp, skin_joints), {}};
  for (const SkinnedMesh& mesh : asset.meshes) {
    out.primitives.push_back(morph_and_skin(mesh, out.joints, cpu::sample_morph_weights(mesh, c, time), dual_quaternion));
  }
  return out;
}

GpuClips::GpuClips(gpu::Evaluator& evaluator, const io::Asset& asset, SkeletonId skeleton)
    : evaluator_(&evaluator), asset_(&asset), skeleton_(skeleton), ids_(asset.clips.size(), kNoClip) {}

ClipId GpuClips::operator[](size_t clip) const {
  if (clip >= ids_.size()) throw Error("clip " + std::to_string(clip), "no such clip");
  if (ids_[clip] == kNoClip) ids_[clip] = evaluator_->add_clip(skeleton_, asset_->clips[clip]);
  return ids_[clip];
}

GpuAsset upload_asset(gpu::Evaluator& evaluator, const io::Asset& asset) {
  GpuAsset uploaded;
  uploaded.skeleton = evaluator.add_skeleton(asset.skeleton);
  uploaded.clips = GpuClips(evaluator, asset, uploaded.skeleton);
  for (const SkinnedMesh& mesh : asset.meshes) uploaded.meshes.push_back(evaluator.add_mesh(uploaded.skeleton, mesh));
  return uploaded;
}

namespace {

// The instances' morph weights (SPEC 14), mesh after mesh: `weights` rounded to float.
std::vector<float> flat_morph_weights(const MorphWeights& weights) {
  std::vector<float> out;
  for (const std::vector<double>& w : weights) out.insert(out.end(), w.begin(), w.end());
  return out;
}

// morph_weights: per mesh, as clip_morph_weights / layer_morph_weights give them.
void run_gpu_frame(gpu::Evaluator& evaluator, const GpuAsset& uploaded, const io::Asset& asset,
                   std::optional<size_t> clip, double time, bool dual_quaternion, const MorphWeights& morph_weights,
                   std::span<const Layer> layers = {}, std::span<const IkRequest> ik = {}) {
  const std::vector<float> weights = flat_morph_weights(morph_weights);
  gpu::Instance instance;
  instance.skeleton = uploaded.skeleton;
  instance.clip = clip ? uploaded.clips[*clip] : kNoClip;
  instance.time = float(time);
  instance.layer_count = uint32_t(layers.size());
  instance.ik_count = uint32_t(ik.size());
  std::vector<gpu::Instance> instances;
  uint32_t morph_first = 0;
  for (size_t m = 0; m < uploaded.meshes.size(); ++m) {
    instance.mesh = uploaded.meshes[m];
    instance.morph_first = morph_first;
    morph_first += uint32_t(morph_weights.at(m).size());
    instances.push_back(instance);
  }
  if (instances.empty()) instances.push_back(instance);  // pose only
  gpu::FrameOptions options;
  options.skinning = dual_quaternion ? gpu::SkinningMethod::DualQuaternion : gpu::SkinningMethod::LinearBlend;
  options.skin_vertices = !uploaded.meshes.empty();
  options.morph_weights = weights;
  const gpu::Status status = evaluator.evaluate(instances, layers, ik, options);
  if (!status) throw Error(asset.file_name + ": gpu", gpu::describe(status));
}

std::vector<PrimitiveResult> read_gpu_primitives(const gpu::Evaluator& evaluator, const io::Asset& asset,
                                                 uint32_t first, const MorphWeights* morph_weights) {
  std::vector<PrimitiveResult> out;
  for (size_t m = 0; m < asset.meshes.size(); ++m) {
    const gpu::SkinnedOutput skinned = evaluator.skinned_vertices(first + uint32_t(m));
    PrimitiveResult result;
    result.morph_weights = morph_weights ? morph_weights->at(m) : cpu::sample_morph_weights(asset.meshes[m], nullptr, 0.0);
    for (const glm::vec3& p : skinned.positions) result.positions.emplace_back(p);
    for (const glm::vec3& n : skinned.normals) result.normals.emplace_back(n);
    for (const glm::vec4& t : skinned.tangents) result.tangents.emplace_back(t);
    out.push_back(std::move(result));
  }
  return out;
}

}  // namespace

AssetPose evaluate_gpu(gpu::Evaluator& evaluator, const GpuAsset& uploaded, const io::Asset& asset,
                       std::optional<size_t> clip, double time, bool dual_quaternion) {
  const MorphWeights weights = clip_morph_weights(asset, clip, time);
  run_gpu_frame(evaluator, uploaded, asset, clip, time, dual_quaternion, weights);
  return read_gpu_pose(evaluator, asset, 0, &weights);
}

GpuStreamedPose evaluate_gpu_streamed(gpu::Evaluator& evaluator, const GpuAsset& uploaded, const io::Asset& asset,
                                      std::optional<size_t> clip, double time, bool dual_quaternion) {
  const MorphWeights weights = clip_morph_weights(asset, clip, time);
  run_gpu_frame(evaluator, uploaded, asset, clip, time, dual_quaternion, weights);
  GpuStreamedPose out;
  out.joint_world = evaluator.joint_world(0);
  out.primitives = read_gpu_primitives(evaluator, asset, 0, &weights);
  return out;
}

std::vector<Layer> upload_layer_stack(gpu::Evaluator& evaluator, GpuAsset& uploaded, const LayerStack& stack,
                                      const std::vector<JointMask>& masks) {
  std::vector<Layer> out;
  for (Layer l : stack.layers) {
    l.clip = uploaded.clips[l.clip.value];
    if (l.mask != kNoMask) {
      const JointMask& mask = masks.at(l.mask.value);
      const auto key = std::pair{mask.skeleton, mask.weights};
      auto it = uploaded.masks.find(key);
      if (it == uploaded.masks.end()) it = uploaded.masks.emplace(key, evaluator.add_mask(uploaded.skeleton, mask)).first;
      l.mask = it->second;
    }
    if (l.reference != kNoReference) {
      const LayerReference& ref = stack.references.at(l.reference.value);
      auto it = uploaded.references.find({ref.clip, ref.time});
      if (it == uploaded.references.end()) {
        it = uploaded.references.emplace(std::pair{ref.clip, ref.time}, evaluator.add_reference_pose(uploaded.clips[ref.clip.value], ref.time)).first;
      }
      l.reference = it->second;
    }
    out.push_back(l);
  }
  return out;
}

GpuStreamedPose evaluate_gpu_layers_streamed(gpu::Evaluator& evaluator, const GpuAsset& uploaded, const io::Asset& asset,
                                             std::span<const Layer> layers, const MorphWeights& morph_weights,
                                             bool dual_quaternion) {
  run_gpu_frame(evaluator, uploaded, asset, std::nullopt, 0.0, dual_quaternion, morph_weights, layers);
  GpuStreamedPose out;
  out.joint_world = evaluator.joint_world(0);
  out.primitives = read_gpu_primitives(evaluator, asset, 0, &morph_weights);
  return out;
}

std::vector<bool> gpu_ik_reached(const gpu::Evaluator& evaluator, uint32_t instance, size_t request_count) {
  std::vector<bool> reached;
  for (uint32_t k = 0; k < request_count; ++k) {
    const gpu::Evaluator::IkOutcome outcome = evaluator.ik_outcome(instance, k);
    if (outcome.straight_chain) {
      throw Error("ik request " + std::to_string(k) + ": mid_axis",
                  "omitted, and the chain is straight in this pose (no bend to take the hinge from)");
    }
    reached.push_back(outcome.reached);
  }
  return reached;
}

GpuStreamedPose evaluate_gpu_ik_streamed(gpu::Evaluator& evaluator, const GpuAsset& uploaded, const io::Asset& asset,
                                         std::optional<size_t> clip, double time, std::span<const Layer> layers,
                                         const MorphWeights& morph_weights, std::span<const IkRequest> ik,
                                         bool dual_quaternion, std::vector<bool>& reached) {
  run_gpu_frame(evaluator, uploaded, asset, clip, time, dual_quaternion, morph_weights, layers, ik);
  reached = gpu_ik_reached(evaluator, 0, ik.size());
  GpuStreamedPose out;
  out.joint_world = evaluator.joint_world(0);
  out.primitives = read_gpu_primitives(evaluator, asset, 0, &morph_weights);
  return out;
}

AssetPose evaluate_gpu_layers(gpu::Evaluator& evaluator, const GpuAsset& uploaded, const io::Asset& asset,
                              std::span<const Layer> layers, const MorphWeights& morph_weights, bool dual_quaternion) {
  run_gpu_frame(evaluator, uploaded, asset, std::nullopt, 0.0, dual_quaternion, morph_weights, layers);
  return read_gpu_pose(evaluator, asset, 0, &morph_weights);
}

AssetPose read_gpu_pose(const gpu::Evaluator& evaluator, const io::Asset& asset, uint32_t first,
                        const MorphWeights* morph_weights) {
  AssetPose out;
  const std::vector<glm::mat4> world = evaluator.joint_world(first);
  for (int32_t joint : asset.joint_of_node) out.node_world.push_back(glm::dmat4(world[joint]));
  out.primitives = read_gpu_primitives(evaluator, asset, first, morph_weights);
  return out;
}

}  // namespace vkskin
