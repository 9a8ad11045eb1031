// SPDX-License-Identifier: MIT
// Layered poses (SPEC section 9): joint masks and layer stacks, as plain data in the style of
// ozz-animation's jobs — the evaluator (cpu::sample_layer_stack, later the GPU) takes a stack, the
// skeleton, its clips and its masks, and keeps no state between calls. validate_layer_stack() is
// the one check of a stack against those assets; it throws vkskin::Error naming the layer.
//
// GPU-friendly on purpose: a layer refers to its clip, mask and reference clip by index into the
// lists the evaluator is given (no pointers), every field is a fixed-size scalar, and a stack holds
// at most kMaxLayers, so a kernel can mirror a stack as kMaxLayers fixed-size records plus a count
// and a mask as one float per joint.
#pragma once

#include "vkskin/model/clip.hpp"
#include "vkskin/model/skeleton.hpp"

#include <cstdint>
#include <optional>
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
/// wrap).
struct LayerReference {
  uint32_t clip = 0;  ///< index into the clip list
  double time = 0.0;
};

struct Layer {
  uint32_t clip = 0;                ///< index into the clip list
  double time = 0.0;                ///< seconds; the clip is sampled at wrap(time * speed), as an instance
  double speed = 1.0;
  WrapMode wrap = WrapMode::Clamp;
  double weight = 1.0;              ///< in [0, 1]
  std::optional<uint32_t> mask;     ///< index into the mask list; none: weight 1 on every joint
  LayerMode mode = LayerMode::Normal;
  /// Additive layers only; none: the layer's own clip at its first key time (first_key_time()).
  std::optional<LayerReference> reference;
};

struct LayerStack {
  std::vector<Layer> layers;  ///< at most kMaxLayers; stack order matters for signs and additives
};

/// The smallest first-key time of any track of the clip (0 for a clip without tracks).
double first_key_time(const Clip& clip);

/// The reference of an additive layer, the default filled in.
LayerReference layer_reference(const Layer& layer, std::span<const Clip> clips);

/// One layer against the skeleton and the assets; errors name the problem only (the caller adds
/// which layer). Checks: clip index in range and of the skeleton's joint count, finite time, speed
/// and time * speed, weight finite in [0, 1], known wrap and mode, mask index in range and built
/// for this skeleton, reference only on an additive layer, its clip in range and of this skeleton,
/// its time finite.
void validate_layer(const Layer& layer, const Skeleton& skeleton, std::span<const Clip> clips,
                    std::span<const JointMask> masks);

/// At most kMaxLayers layers, each as validate_layer (errors name "layer K", K from 0).
void validate_layer_stack(const LayerStack& stack, const Skeleton& skeleton, std::span<const Clip> clips,
                          std::span<const JointMask> masks);

}  // namespace vkskin
