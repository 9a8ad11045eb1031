// SPDX-License-Identifier: MIT
// Keyframe clips: per-joint translation / rotation / scale tracks with their own key times.
#pragma once

#include "vkskin/model/key_array.hpp"
#include "vkskin/model/skeleton.hpp"

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace vkskin {

enum class Interpolation : uint8_t { Step = 0, Linear = 1, CubicSpline = 2 };
enum class WrapMode : uint8_t { Clamp = 0, Loop = 1 };

const char* interpolation_name(Interpolation interpolation);

/// One animated property. For CubicSpline, values holds 3 entries per key in glTF order:
/// in-tangent, value, out-tangent; otherwise one value per key. An empty track means
/// "no channel": the joint keeps its rest value for that property. The key arrays are shared
/// copy-on-write (KeyArray), so copying a Track is O(1) and tracks that alias one glTF sampler
/// hold its keys once.
template <class T>
struct Track {
  KeyArray<float> times;  ///< seconds, strictly increasing
  KeyArray<T> values;
  Interpolation interpolation = Interpolation::Linear;

  bool empty() const { return times.empty(); }
  size_t key_count() const { return times.size(); }
};

struct JointTracks {
  Track<glm::vec3> translation;
  Track<glm::quat> rotation;
  Track<glm::vec3> scale;
  /// Morph target weights of the joint's (glTF node's) mesh (SPEC 14): weight_count values per
  /// key, key-major (CubicSpline: per key the weight_count in-tangents, values, out-tangents, in
  /// glTF's layout).
  Track<float> weights;
  uint32_t weight_count = 0;
};

struct Clip {
  std::string name;
  std::vector<JointTracks> joints;  ///< one per skeleton joint (same order as the Skeleton)
  float duration = 0.0f;            ///< largest last-key time of any track
  WrapMode wrap = WrapMode::Clamp;  ///< default wrap; an instance may override it

  size_t track_count() const;  ///< number of non-empty tracks
  size_t key_count() const;    ///< keys over all tracks
};

/// Checks a clip against its skeleton: one JointTracks per joint, strictly increasing finite
/// times, value counts that match the interpolation, finite values, non-zero quaternions.
/// Normalizes rotation keys (SPEC section 2) and recomputes duration. Throws vkskin::Error.
void validate_clip(Clip& clip, const Skeleton& skeleton);

/// Applies a joint reorder (old_to_new from validate_skeleton) to a clip built for the old order.
void remap_clip(Clip& clip, const std::vector<int32_t>& old_to_new);

}  // namespace vkskin
