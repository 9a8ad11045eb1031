// SPDX-License-Identifier: MIT
// Typed ids of skeletons, clips, meshes, joint masks and reference poses: one distinct type per
// kind, so that a clip id given where a mesh id is expected does not compile. An id is a uint32_t
// inside (no cost), made explicitly from one and read back through `value`. What an id refers to
// depends on who takes it: the GPU evaluator's ids (gpu::Evaluator::add_skeleton, add_clip, ...),
// or, on the CPU reference, an index into the lists it is given (docs/layers.md, "Ids").
#pragma once

#include <compare>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>

namespace vkskin {

/// An id of one kind of asset, `Tag` naming the kind. Explicit from uint32_t, never converted to
/// another kind or back to an integer implicitly; equal and ordered as its value.
template <class Tag>
struct Id {
  uint32_t value = 0;  ///< the index behind the id

  constexpr Id() = default;
  /// An id from its index (`ClipId{3}`).
  constexpr explicit Id(uint32_t v) noexcept : value(v) {}
  /// Equal when the values are.
  constexpr bool operator==(const Id&) const = default;
  /// Ordered as the values (for sorted containers).
  constexpr auto operator<=>(const Id&) const = default;
};

struct SkeletonTag;   ///< tag of SkeletonId
struct ClipTag;       ///< tag of ClipId
struct MeshTag;       ///< tag of MeshId
struct MaskTag;       ///< tag of MaskId
struct ReferenceTag;  ///< tag of ReferenceId

using SkeletonId = Id<SkeletonTag>;    ///< a skeleton (gpu::Evaluator::add_skeleton)
using ClipId = Id<ClipTag>;            ///< a clip (add_clip; on the CPU an index into the clip list)
using MeshId = Id<MeshTag>;            ///< a mesh (add_mesh)
using MaskId = Id<MaskTag>;            ///< a joint mask (add_mask; on the CPU an index into the mask list)
/// A reference pose of an additive layer (add_reference_pose; on the CPU an index into
/// LayerStack::references).
using ReferenceId = Id<ReferenceTag>;

/// No clip: an instance in its rest pose.
inline constexpr ClipId kNoClip{std::numeric_limits<uint32_t>::max()};
/// No mesh: an instance posed only.
inline constexpr MeshId kNoMesh{std::numeric_limits<uint32_t>::max()};
/// No mask: a layer of weight 1 on every joint.
inline constexpr MaskId kNoMask{std::numeric_limits<uint32_t>::max()};
/// No explicit reference: an additive layer measured against its own clip at its first key time
/// (SPEC 9).
inline constexpr ReferenceId kNoReference{std::numeric_limits<uint32_t>::max()};

}  // namespace vkskin

namespace std {

/// Hashes an id as its value (for unordered containers).
template <class Tag>
struct hash<vkskin::Id<Tag>> {
  /// The hash of the value.
  size_t operator()(const vkskin::Id<Tag>& id) const noexcept { return hash<uint32_t>{}(id.value); }
};

}  // namespace std
