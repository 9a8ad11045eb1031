// SPDX-License-Identifier: MIT
#include "vkskin/model/layers.hpp"

#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace vkskin {
namespace {

bool in_unit_range(double w) { return std::isfinite(w) && w >= 0.0 && w <= 1.0; }

std::string quoted(const std::string& name) { return "'" + name + "'"; }

void check_clip(ClipId id, const Skeleton& skeleton, std::span<const Clip> clips, const char* what) {
  const uint32_t clip = id.value;
  if (clip >= clips.size()) {
    throw Error(std::string(what) + " " + std::to_string(clip),
                "no such clip (there are " + std::to_string(clips.size()) + ")");
  }
  if (clips[clip].joints.size() != skeleton.joint_count()) {
    throw Error(std::string(what) + " " + std::to_string(clip),
                "is of another skeleton (tracks for " + std::to_string(clips[clip].joints.size()) +
                    " joints, the skeleton has " + std::to_string(skeleton.joint_count()) + ")");
  }
}

}  // namespace

uint64_t skeleton_fingerprint(const Skeleton& skeleton) {
  // FNV-1a, 64 bit, over the joint count, the parents and the names (each name length-prefixed).
  uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const void* data, size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t k = 0; k < size; ++k) {
      h ^= p[k];
      h *= 1099511628211ull;
    }
  };
  const uint64_t n = skeleton.joint_count();
  mix(&n, sizeof n);
  for (int32_t p : skeleton.parents) mix(&p, sizeof p);
  for (const std::string& name : skeleton.names) {
    const uint64_t len = name.size();
    mix(&len, sizeof len);
    mix(name.data(), name.size());
  }
  return h;
}

JointMask build_joint_mask(const Skeleton& skeleton, const std::vector<MaskEntry>& entries) {
  const size_t n = skeleton.joint_count();
  if (skeleton.names.size() != n) {
    throw Error("skeleton", std::to_string(skeleton.names.size()) + " names for " + std::to_string(n) + " joints");
  }
  // The entry (index into entries) set on each joint, -1: none.
  std::vector<int64_t> entry_of(n, -1);
  for (size_t e = 0; e < entries.size(); ++e) {
    const MaskEntry& entry = entries[e];
    const std::string item = "mask entry " + quoted(entry.joint);
    if (entry.joint.empty()) throw Error("mask entry " + std::to_string(e), "empty joint name");
    if (!in_unit_range(entry.weight)) {
      throw Error(item, "weight " + number_text(entry.weight) + " is not a finite number in [0, 1]");
    }
    int64_t found = -1;
    for (size_t j = 0; j < n; ++j) {
      if (skeleton.names[j] != entry.joint) continue;
      if (found >= 0) throw Error(item, "ambiguous: several joints have that name");
      found = int64_t(j);
    }
    if (found < 0) throw Error(item, "no joint has that name");
    if (entry_of[found] >= 0) throw Error(item, "the joint is named by two entries");
    entry_of[found] = int64_t(e);
  }
  JointMask mask;
  mask.skeleton = skeleton_fingerprint(skeleton);
  mask.weights.assign(n, 0.0f);
  for (size_t j = 0; j < n; ++j) {
    // The nearest entry on the path from j up to its root (j itself first); the step bound keeps a
    // skeleton with a cycle from looping.
    int64_t k = int64_t(j);
    for (size_t steps = 0; k >= 0 && steps <= n; ++steps) {
      if (entry_of[k] >= 0) {
        mask.weights[j] = entries[entry_of[k]].weight;
        break;
      }
      const int32_t parent = skeleton.parents[k];
      if (parent >= int32_t(n)) throw Error("joint " + std::to_string(k), "parent index out of range");
      k = parent;
    }
  }
  return mask;
}

const char* layer_mode_name(LayerMode mode) {
  switch (mode) {
    case LayerMode::Normal: return "normal";
    case LayerMode::Additive: return "additive";
  }
  return "unknown";
}

double first_key_time(const Clip& clip) {
  double first = std::numeric_limits<double>::infinity();
  auto take = [&first](const auto& track) {
    if (!track.empty()) first = std::min(first, double(track.times.front()));
  };
  for (const JointTracks& j : clip.joints) {
    take(j.translation);
    take(j.rotation);
    take(j.scale);
  }
  return std::isfinite(first) ? first : 0.0;
}

LayerReference layer_reference(const Layer& layer, std::span<const LayerReference> references,
                               std::span<const Clip> clips) {
  if (layer.reference != kNoReference) {
    if (layer.reference.value >= references.size()) {
      throw Error("reference " + std::to_string(layer.reference.value), "no such reference");
    }
    return references[layer.reference.value];
  }
  if (layer.clip.value >= clips.size()) throw Error("clip " + std::to_string(layer.clip.value), "no such clip");
  return LayerReference{layer.clip, first_key_time(clips[layer.clip.value])};
}

void validate_layer(const Layer& layer, const Skeleton& skeleton, std::span<const Clip> clips,
                    std::span<const JointMask> masks, std::span<const LayerReference> references) {
  check_clip(layer.clip, skeleton, clips, "clip");
  if (!std::isfinite(layer.time)) throw Error("time", number_text(layer.time) + " is not finite");
  if (!std::isfinite(layer.speed)) throw Error("speed", number_text(layer.speed) + " is not finite");
  if (!std::isfinite(layer.time * layer.speed)) {
    throw Error("time * speed", number_text(layer.time) + " * " + number_text(layer.speed) + " is not finite");
  }
  if (layer.wrap != WrapMode::Clamp && layer.wrap != WrapMode::Loop) {
    throw Error("wrap", "unknown wrap mode " + std::to_string(int(layer.wrap)));
  }
  if (!in_unit_range(layer.weight)) {
    throw Error("weight", number_text(layer.weight) + " is not a finite number in [0, 1]");
  }
  if (layer.mode != LayerMode::Normal && layer.mode != LayerMode::Additive) {
    throw Error("mode", "unknown layer mode " + std::to_string(int(layer.mode)));
  }
  if (layer.mask != kNoMask) {
    const std::string item = "mask " + std::to_string(layer.mask.value);
    if (layer.mask.value >= masks.size()) {
      throw Error(item, "no such mask (there are " + std::to_string(masks.size()) + ")");
    }
    const JointMask& mask = masks[layer.mask.value];
    if (mask.weights.size() != skeleton.joint_count() || mask.skeleton != skeleton_fingerprint(skeleton)) {
      throw Error(item, "is of another skeleton");
    }
    for (size_t j = 0; j < mask.weights.size(); ++j) {
      if (!in_unit_range(mask.weights[j])) {
        throw Error(item + ": joint " + std::to_string(j),
                    "weight " + number_text(mask.weights[j]) + " is not a finite number in [0, 1]");
      }
    }
  }
  if (layer.reference != kNoReference) {
    if (layer.mode != LayerMode::Additive) throw Error("reference", "only an additive layer has a reference");
    if (layer.reference.value >= references.size()) {
      throw Error("reference " + std::to_string(layer.reference.value),
                  "no such reference (there are " + std::to_string(references.size()) + ")");
    }
    const LayerReference& reference = references[layer.reference.value];
    check_clip(reference.clip, skeleton, clips, "reference clip");
    if (!std::isfinite(reference.time)) {
      throw Error("reference time", number_text(reference.time) + " is not finite");
    }
  }
}

void validate_layer_stack(const LayerStack& stack, const Skeleton& skeleton, std::span<const Clip> clips,
                          std::span<const JointMask> masks) {
  if (stack.layers.size() > kMaxLayers) {
    throw Error("layer stack", std::to_string(stack.layers.size()) + " layers; at most " +
                                   std::to_string(kMaxLayers) + " are supported", ErrorCode::Limit);
  }
  for (size_t k = 0; k < stack.layers.size(); ++k) {
    try {
      validate_layer(stack.layers[k], skeleton, clips, masks, stack.references);
    } catch (const Error& e) {
      throw Error("layer " + std::to_string(k) + ": " + e.item(), e.problem(), e.code());
    }
  }
}

}  // namespace vkskin
