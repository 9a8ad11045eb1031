// SPDX-License-Identifier: MIT
// Workload W4 (SPEC 12): W2's crowd with a stack of 4 layers per instance, as GPU layer records
// and as the CPU reference's LayerStack (bench times both).
#pragma once

#include "vkskin/gpu/evaluator.hpp"
#include "vkskin/model/layers.hpp"

#include <cstdint>
#include <vector>

namespace vkskin::app {

// The two masks of W4 on the W1 skeleton: the left arm subtree (joint 10) and the spine (joint 1).
std::vector<JointMask> w4_masks(const Skeleton& w1_skeleton);

// Character i at frame k, t = w1_instance_time(i, k): normal layers at t (weight a) and t + 0.5
// (1 - a), a = frac(0.13 i); an additive layer at t + 1.0 masked to the left arm (reference: the
// clip's first key); a normal layer of weight 0.25 at t + 1.5 masked to the spine. All loop.
// Mask k of the stack is masks[k] of w4_masks (0 arm, 1 spine).
LayerStack w4_stack(uint32_t character, uint32_t frame, double duration);

// The same as GPU records, kLayersPerCharacter per character, written into `out` in place (sized
// by the caller: characters * 4) with the evaluator's clip and mask ids.
constexpr uint32_t kW4LayersPerCharacter = 4;
void w4_records(ClipId clip, const MaskId mask_ids[2], uint32_t characters, uint32_t frame, double duration,
                std::vector<Layer>& out);

}  // namespace vkskin::app
