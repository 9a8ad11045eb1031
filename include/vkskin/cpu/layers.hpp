// SPDX-License-Identifier: MIT
// Layered poses on the CPU reference (SPEC section 9): a stack of up to 8 clips blended per joint,
// in double precision, written as literally as the SPEC states it. The GPU path will be held to it.
#pragma once

#include "vkskin/cpu/reference.hpp"
#include "vkskin/model/layers.hpp"

#include <span>

namespace vkskin::cpu {

/// The local pose of a layer stack (the type sample_clip returns; compose and the skinning functions
/// take it as they take a single clip's pose). Validates the stack first (validate_layer_stack) and
/// throws vkskin::Error on bad input; a joint whose result is not finite is an error too, never a
/// result. Rules, per joint j (SPEC 9):
/// - every layer samples its clip as sample_clip does at wrap(time * speed); an additive layer's
///   reference is sampled at its time, clamped;
/// - normal layers: w_i = weight_i * mask_i[j], W = sum w_i; W < 1: the rest transform joins with
///   weight 1 - W, as the last term; W >= 1: every w_i is divided by W. Translation and scale are
///   the weighted sums; rotation is normalize(sum s_i w_i q_i), s_i = +-1 so that
///   dot(s_i q_i, q_first) >= 0, q_first the first term (stack order, rest last) with w > 0;
/// - additive layers then apply in stack order with w = weight * mask[j]:
///   t += w (t_a - t_r); r = r * slerp(identity, d, w), d = conj(r_r) r_a on the shorter arc;
///   s *= 1 + w (s_a / s_r - 1) per component, factor 1 where the s_r component is 0.
/// Exactness (no rounding where the rule is an identity): a joint with one term of non-zero weight
/// takes that term as sampled, bit for bit (so a one-layer stack of weight 1 without a mask is
/// sample_clip exactly, and a joint a mask cuts off is its rest); an additive layer with w = 0 on a
/// joint, or whose sample equals its reference in a component (translation, rotation, scale),
/// leaves that component untouched.
LocalPose sample_layer_stack(const Skeleton& skeleton, std::span<const Clip> clips, std::span<const JointMask> masks,
                             const LayerStack& stack);

}  // namespace vkskin::cpu
