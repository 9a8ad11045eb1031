// SPDX-License-Identifier: MIT
// SPEC 14 on the CPU reference: morph target weights (sampled, defaulted, layered) and the morph
// applied before skinning, in double precision.
#pragma once

#include "vkskin/model/clip.hpp"
#include "vkskin/model/layers.hpp"
#include "vkskin/model/mesh.hpp"

#include <glm/glm.hpp>

#include <span>
#include <vector>

namespace vkskin::cpu {

/// The effective weights of a mesh's targets when its skeleton plays `clip` at local time t
/// (already wrapped, as sample_track takes it): the mesh's morph_joint's weights track, each weight
/// sampled per SPEC 2 (LINEAR lerp, STEP, CUBICSPLINE Hermite with tangents scaled by the key
/// interval; clamped to the first / last key), else the mesh's default weights. clip may be null
/// (the defaults). Throws vkskin::Error for a track whose weight count is not the target count.
std::vector<double> sample_morph_weights(const SkinnedMesh& mesh, const Clip* clip, double t);

/// sample_morph_weights into `out` (one entry per target; else throws), allocating nothing.
void sample_morph_weights(const SkinnedMesh& mesh, const Clip* clip, double t, std::span<double> out);

/// The same for a layer stack (SPEC 14 with SPEC 9): weights blend like translations. Normal layers
/// w_i = weight_i * mask_i[morph_joint]: W < 1 adds the default weights with 1 - W, W >= 1 divides
/// by W; then each additive layer adds w * (sample - reference sample). A layer's clip without a
/// weights track for the mesh contributes the default weights. The stack is validated as
/// sample_layer_stack validates it.
std::vector<double> sample_layer_morph_weights(const SkinnedMesh& mesh, const Skeleton& skeleton,
                                               std::span<const Clip> clips, std::span<const JointMask> masks,
                                               const LayerStack& stack);

/// sample_layer_morph_weights into `out` (one entry per target) with `scratch` (two per target),
/// allocating nothing, for a stack validated before (validate_layer_stack; this one does not
/// check it again): a scene's weights frame after frame.
void sample_layer_morph_weights(const SkinnedMesh& mesh, std::span<const Clip> clips, std::span<const JointMask> masks,
                                const LayerStack& stack, std::span<double> out, std::span<double> scratch);

struct MorphedVertices {
  std::vector<glm::dvec3> positions;
  std::vector<glm::dvec3> normals;   ///< empty when the mesh has none
  std::vector<glm::dvec3> tangents;  ///< empty when the mesh has none (xyz; w stays the mesh's)
};

/// SPEC 14: p' = p + sum_k w_k dp_k, n' = normalize(n + sum_k w_k dn_k), tangent xyz likewise; a
/// direction that sums to zero stays zero. One weight per target. Throws on a size mismatch or a
/// non-finite result.
MorphedVertices morph_vertices(const SkinnedMesh& mesh, std::span<const double> weights);

/// True when any weight is non-zero (else morphing is the identity and is skipped).
bool any_morph_weight(std::span<const double> weights);

}  // namespace vkskin::cpu
