// SPDX-License-Identifier: MIT
// compose() for a consumer that reads world matrices one joint at a time (vkskin eval, SPEC 8:
// memory bounded by the file's size). Neither the whole LocalPose nor the whole world array is
// held: only the world matrices of joints that are some joint's parent (or that `keep` marks) are
// stored; any other joint's world matrix is recomputed from its parent's on demand with exactly
// the arithmetic of sample_clip() + compose(), so it is bit for bit what compose() returns.
#pragma once

#include "vkskin/cpu/reference.hpp"

#include <cstdint>
#include <vector>

namespace vkskin::cpu {

class JointWorlds {
 public:
  /// Checks and throws exactly as compose(skeleton, sample_clip(skeleton, clip, t, wrap), root)
  /// (the same errors, in the same order). `clip` and `skeleton` must outlive this.
  JointWorlds(const Skeleton& skeleton, const Clip* clip, double t, WrapMode wrap, const std::vector<bool>& keep = {},
              const glm::dmat4& root = glm::dmat4(1.0));

  size_t size() const { return slot_.size(); }
  glm::dmat4 world(size_t joint) const;  ///< throws Error for a joint out of range

 private:
  static constexpr uint32_t kNotKept = UINT32_MAX;
  const Skeleton* skeleton_;
  const Clip* clip_;
  double local_t_ = 0.0;
  glm::dmat4 root_;
  std::vector<uint32_t> slot_;  ///< joint -> index in kept_, kNotKept when recomputed
  std::vector<glm::dmat4> kept_;
};

/// skinning_matrices() reading the world matrices from a JointWorlds (same checks and results).
std::vector<glm::dmat4> skinning_matrices(const SkinnedMesh& mesh, const JointWorlds& world);

}  // namespace vkskin::cpu
