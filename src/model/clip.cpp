// SPDX-License-Identifier: MIT
#include "vkskin/model/clip.hpp"
#include "vkskin/model/text.hpp"

#include "vkskin/model/error.hpp"

#include "vkskin/math/quat.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_set>
#include <utility>

namespace vkskin {
namespace {

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool finite(const glm::quat& q) {
  return std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && std::isfinite(q.w);
}

// Arrays already checked or normalized in this clip, by storage identity: tracks that alias one
// glTF sampler are checked once and stay shared after normalization.
struct SharedKeys {
  std::unordered_set<const void*> checked_times;
  std::map<std::pair<const void*, size_t>, KeyArray<glm::quat>> normalized;  // (original, per_key) -> result
};

template <class T>
void validate_track(Track<T>& track, const std::string& item, SharedKeys& shared) {
  if (track.empty()) {
    if (!track.values.empty()) throw Error(item, "has values but no key times");
    return;
  }
  const size_t per_key = track.interpolation == Interpolation::CubicSpline ? 3 : 1;
  if (track.values.size() != track.times.size() * per_key) {
    throw Error(item, std::to_string(track.values.size()) + " values for " + std::to_string(track.times.size()) +
                          " keys (" + interpolation_name(track.interpolation) + " needs " +
                          std::to_string(per_key) + " per key)");
  }
  // Read through const references: a non-const operator[] would un-share the keys.
  const KeyArray<float>& times = std::as_const(track).times;
  if (!shared.checked_times.count(times.identity())) {
    for (size_t k = 0; k < times.size(); ++k) {
      if (!std::isfinite(times[k])) throw Error(item + ": key " + std::to_string(k), "time is not finite");
      if (k > 0 && !(times[k] > times[k - 1])) {
        throw Error(item + ": key " + std::to_string(k), "time " + std::to_string(times[k]) +
                                                             " is not after the previous key's " +
                                                             std::to_string(times[k - 1]));
      }
    }
    shared.checked_times.insert(times.identity());
  }
  if constexpr (std::is_same_v<T, glm::quat>) {
    const auto key = std::make_pair(track.values.identity(), per_key);
    if (const auto done = shared.normalized.find(key); done != shared.normalized.end()) {
      track.values = done->second;
      return;
    }
  }
  const KeyArray<T>& values = std::as_const(track).values;
  for (size_t v = 0; v < values.size(); ++v) {
    if (!finite(values[v])) throw Error(item + ": key " + std::to_string(v / per_key), "value is not finite");
  }
  if constexpr (std::is_same_v<T, glm::quat>) {
    // glTF requires unit rotation keys; some files are off by ~2e-4, so normalize (SPEC section 3).
    // Cubic tangents are not rotations and stay as they are. Only a change detaches shared keys.
    const auto key = std::make_pair(values.identity(), per_key);
    for (size_t v = per_key / 3; v < values.size(); v += per_key) {
      const glm::quat& stored = values[v];
      const double len = std::sqrt(double(stored.x) * stored.x + double(stored.y) * stored.y +
                                   double(stored.z) * stored.z + double(stored.w) * stored.w);
      if (len < 1e-6) {
        throw Error(item + ": key " + std::to_string(v / per_key), "rotation is a zero quaternion");
      }
      const glm::quat q = quat_normalize_rounded(stored);
      if (q != stored) track.values[v] = q;
    }
    shared.normalized[key] = track.values;
  }
}

template <class T>
size_t keys(const Track<T>& t) { return t.key_count(); }

void validate_weights_track(const JointTracks& tracks, const std::string& item, SharedKeys& shared) {
  const Track<float>& track = tracks.weights;
  if (track.empty()) {
    if (!track.values.empty()) throw Error(item, "has values but no key times");
    return;
  }
  if (tracks.weight_count == 0) throw Error(item, "has keys but no weights per key");
  const size_t per_key = (track.interpolation == Interpolation::CubicSpline ? 3 : 1) * size_t(tracks.weight_count);
  if (track.values.size() / per_key != track.times.size() || track.values.size() % per_key != 0) {
    throw Error(item, std::to_string(track.values.size()) + " values for " + std::to_string(track.times.size()) +
                          " keys (" + interpolation_name(track.interpolation) + " with " +
                          std::to_string(tracks.weight_count) + " weights needs " + std::to_string(per_key) +
                          " per key)");
  }
  Track<glm::vec3> times_only;  // the shared time checks of validate_track
  times_only.times = track.times;
  times_only.interpolation = Interpolation::Step;
  times_only.values = KeyArray<glm::vec3>(track.times.size());
  validate_track(times_only, item, shared);
  for (size_t v = 0; v < track.values.size(); ++v) {
    if (!std::isfinite(track.values[v])) throw Error(item + ": key " + std::to_string(v / per_key), "value is not finite");
  }
}

}  // namespace

const char* interpolation_name(Interpolation interpolation) {
  switch (interpolation) {
    case Interpolation::Step: return "STEP";
    case Interpolation::Linear: return "LINEAR";
    case Interpolation::CubicSpline: return "CUBICSPLINE";
  }
  return "unknown";
}

size_t Clip::track_count() const {
  size_t count = 0;
  for (const JointTracks& j : joints) {
    count += !j.translation.empty() + !j.rotation.empty() + !j.scale.empty() + !j.weights.empty();
  }
  return count;
}

size_t Clip::key_count() const {
  size_t count = 0;
  for (const JointTracks& j : joints) count += keys(j.translation) + keys(j.rotation) + keys(j.scale) + keys(j.weights);
  return count;
}

void validate_clip(Clip& clip, const Skeleton& skeleton) {
  const std::string clip_item = "clip " + quoted_name(clip.name);
  if (clip.joints.size() != skeleton.joint_count()) {
    throw Error(clip_item, "has tracks for " + std::to_string(clip.joints.size()) + " joints, skeleton has " +
                               std::to_string(skeleton.joint_count()));
  }
  float duration = 0.0f;
  SharedKeys shared;
  for (size_t j = 0; j < clip.joints.size(); ++j) {
    std::string joint = clip_item + ": joint " + std::to_string(j);
    if (!skeleton.names[j].empty()) joint += " " + quoted_name(skeleton.names[j]);
    JointTracks& tracks = clip.joints[j];
    validate_track(tracks.translation, joint + ": translation track", shared);
    validate_track(tracks.rotation, joint + ": rotation track", shared);
    validate_track(tracks.scale, joint + ": scale track", shared);
    validate_weights_track(tracks, joint + ": weights track", shared);
    for (const KeyArray<float>* times :
         {&tracks.translation.times, &tracks.rotation.times, &tracks.scale.times, &tracks.weights.times}) {
      if (!times->empty()) duration = std::max(duration, times->back());
    }
  }
  clip.duration = duration;
}

void remap_clip(Clip& clip, const std::vector<int32_t>& old_to_new) {
  if (clip.joints.size() != old_to_new.size()) {
    throw Error("clip " + quoted_name(clip.name), "joint remap does not match its track count");
  }
  std::vector<JointTracks> remapped(clip.joints.size());
  for (size_t old = 0; old < old_to_new.size(); ++old) remapped[old_to_new[old]] = std::move(clip.joints[old]);
  clip.joints = std::move(remapped);
}

}  // namespace vkskin
