// SPDX-License-Identifier: MIT
// Layered poses (SPEC section 9): joint masks and layer stacks, as plain data in the style of
// ozz-animation's jobs — the CPU reference (cpu::sample_layer_stack) takes a stack, the skeleton,
// its clips and its masks, and keeps no state between calls. validate_layer_stack() is the one
// check of a stack against those assets; it throws vkskin::Error naming the layer.
//
// One Layer type for both backends: a layer refers to its clip, mask and reference by typed id
// (no pointers), every field is a fixed-size scalar, and a stack holds at most kMaxLayers, so the
// GPU evaluator takes the same layers (its own ids) and packs them as fixed-size records.
#pragma once

#include "vkskin/model/clip.hpp"
#include "vkskin/model/ids.hpp"
#include "vkskin/model/skeleton.hpp"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace vkskin {

constexpr size_t kMaxLayers = 8;

/// An identity of a skeleton (joint count, parents and names hashed): a mask remembers the
/// skeleton it was built for, and a stack refuses a mask of another one.
uint64_t skeleton_fingerprint(const Skeleton& skeleton);

/// Per-joint weights in [0, 1] for one skeleton, one per joint in skeleton order.
struct JointMask {
  std::vector<float> weights;
  uint64_t skeleton = 0;  ///< skeleton_fingerprint() of the skeleton it was built for
};

struct MaskEntry {
  std::string joint;  ///< joint name
  float weight = 1.0f;
};

/// SPEC 9: each entry applies to its joint's whole subtree unless a deeper entry overrides it;
/// joints no entry reaches get 0. Throws vkskin::Error for an unknown, empty, ambiguous (two joints
/// of that name) or repeated joint name, and for a weight that is not finite or outside [0, 1].
JointMask build_joint_mask(const Skeleton& skeleton, const std::vector<MaskEntry>& entries);

enum class LayerMode : uint8_t { Normal = 0, Additive = 1 };
const char* layer_mode_name(LayerMode mode);  ///< "normal", "additive"

/// The pose an additive layer is measured against: `clip` sampled at `time`, clamped (no speed, no
/// wrap). `clip` as Layer::clip: an index into the clip list on the CPU, an evaluator clip id on the GPU.
struct LayerReference {
  ClipId clip{0};     ///< the clip sampled
  double time = 0.0;  ///< seconds, clamped to the clip
};

/// One layer of a stack (SPEC 9), the same type for the CPU reference and the GPU evaluator. What
/// the ids refer to depends on the backend (docs/layers.md, "Ids"):
///  - CPU reference (cpu::sample_layer_stack, validate_layer): indices into the lists it is given:
///    `clip` into the clips, `mask` into the masks, `reference` into LayerStack::references;
///  - GPU evaluator (gpu::Evaluator::evaluate's layer span): the evaluator's ids, all of the
///    instance's skeleton: add_clip, add_mask, add_reference_pose.
/// upload_layer_stack (vkskin/runtime/evaluate.hpp) maps a stack of the first kind over a loaded
/// asset to layers of the second. The evaluator rounds time, speed and weight to float when it packs
/// its records.
struct Layer {
  ClipId clip{0};                       ///< the clip sampled
  double time = 0.0;                    ///< seconds; the clip is sampled at wrap(time * speed), as an instance
  double speed = 1.0;                   ///< time scale
  WrapMode wrap = WrapMode::Clamp;      ///< how time * speed maps onto the clip
  double weight = 1.0;                  ///< in [0, 1]
  MaskId mask = kNoMask;                ///< kNoMask: weight 1 on every joint
  LayerMode mode = LayerMode::Normal;   ///< normal (blended) or additive (applied on top)
  /// Additive layers only; kNoReference: the layer's own clip at its first key time (first_key_time()).
  ReferenceId reference = kNoReference;
};

/// A stack of layers for the CPU reference, with the explicit references its additive layers use.
struct LayerStack {
  std::vector<Layer> layers;  ///< at most kMaxLayers; stack order matters for signs and additives
  std::vector<LayerReference> references;  ///< Layer::reference indexes this
};

/// The smallest first-key time of any track of the clip (0 for a clip without tracks).
double first_key_time(const Clip& clip);

/// The reference of an additive layer (`references[layer.reference]`), the default filled in.
LayerReference layer_reference(const Layer& layer, std::span<const LayerReference> references,
                               std::span<const Clip> clips);

/// One layer against the skeleton and the assets (ids as indices: Layer); errors name the problem
/// only (the caller adds which layer). Checks: clip index in range and of the skeleton's joint
/// count, finite time, speed and time * speed, weight finite in [0, 1], known wrap and mode, mask
/// index in range and built for this skeleton, reference only on an additive layer, its index in
/// range, its clip in range and of this skeleton, its time finite.
void validate_layer(const Layer& layer, const Skeleton& skeleton, std::span<const Clip> clips,
                    std::span<const JointMask> masks, std::span<const LayerReference> references);

/// At most kMaxLayers layers, each as validate_layer against the stack's references (errors name
/// "layer K", K from 0).
void validate_layer_stack(const LayerStack& stack, const Skeleton& skeleton, std::span<const Clip> clips,
                          std::span<const JointMask> masks);

}  // namespace vkskin
