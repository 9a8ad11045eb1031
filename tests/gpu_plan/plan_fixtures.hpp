// SPDX-License-Identifier: MIT
// Fixtures the frame planner's tests share: packing without a device, and a clip whose tracks
// all carry `keys` non-uniform keys (so that its joints cost the generic sampler's key search).
#pragma once

#include "gpu/asset_packing.hpp"
#include "vkskin/model/clip.hpp"
#include "vkskin/model/skeleton.hpp"

#include <cstdint>
#include <vector>

namespace vkskin::gpu::testing_fixtures {

// Packs without uploading.
struct NoDevice final : ArraySink {
  void sync(const HostArrays&) override {}
  void rollback() override {}
};

// `keys` non-uniform keys (gaps growing with k) on every track of every joint.
inline Clip keyed_clip(const Skeleton& s, uint32_t keys) {
  std::vector<float> times(keys);
  for (uint32_t k = 0; k < keys; ++k) times[k] = 0.01f * float(k) + 0.001f * float(k) * float(k);
  Clip c;
  c.name = "keyed";
  c.duration = times.back();
  c.joints.resize(s.joint_count());
  for (JointTracks& jt : c.joints) {
    jt.translation.times = times;
    jt.translation.values = std::vector<glm::vec3>(keys, glm::vec3(0.0f, 0.125f, 0.0f));
    jt.rotation.times = times;
    jt.rotation.values = std::vector<glm::quat>(keys, glm::quat(1.0f, 0.0f, 0.0f, 0.0f));
    jt.scale.times = times;
    jt.scale.values = std::vector<glm::vec3>(keys, glm::vec3(1.0f));
  }
  return c;
}

}  // namespace vkskin::gpu::testing_fixtures
