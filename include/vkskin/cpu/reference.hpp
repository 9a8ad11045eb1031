// SPDX-License-Identifier: MIT
// The CPU reference evaluator: plain loops in double precision, written to be read and trusted.
// The GPU path (src/gpu) is held to it by the conformance tests (SPEC section 6).
//
// Every function checks its inputs' sizes and indices and throws vkskin::Error (item + problem)
// instead of reading out of bounds; non-finite times and outputs that float32 cannot hold (world
// matrices, skinning matrices, positions beyond ~3.4e38) are errors too, never results. Callers
// that skin one mesh every frame check it once (CheckedMesh) instead of per call.
#pragma once

#include "vkskin/cpu/morph.hpp"
#include "vkskin/model/clip.hpp"
#include "vkskin/model/mesh.hpp"
#include "vkskin/model/skeleton.hpp"

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <vector>

namespace vkskin::cpu {

struct LocalPose {
  std::vector<glm::dvec3> translation;
  std::vector<glm::dquat> rotation;
  std::vector<glm::dvec3> scale;
};

/// SPEC section 3: J3 (the 3x3 part of a joint matrix) is singular when
/// |det(J3)| <= 1e-12 * max(1, |J3|^3), with |J3| the largest absolute element of J3. A singular
/// joint moves positions but adds nothing to normals or tangents.
bool is_singular_joint(const glm::dmat3& j3);

/// The clip's local time for a global time t: clamped per track (SPEC section 2) unless wrap is
/// Loop, where t wraps into [0, duration).
double wrap_time(double t, double duration, WrapMode wrap);

/// Samples one track at time t (already wrapped). Clamps to the first/last key. Rotations come back
/// normalized in double; a CUBICSPLINE rotation whose components cancel to zero takes the key at or
/// before t. Throws Error for a non-finite t, an empty track, a value count that does not match the
/// key count, or a segment whose times do not increase.
glm::dvec3 sample_track(const Track<glm::vec3>& track, double t);
glm::dquat sample_track(const Track<glm::quat>& track, double t);

/// Local pose of every joint at time t: sampled tracks, rest values where a joint has no track.
/// clip may be null (rest pose).
LocalPose sample_clip(const Skeleton& skeleton, const Clip* clip, double t, WrapMode wrap);
LocalPose rest_pose(const Skeleton& skeleton);

/// world[j] = root * world[parent] * local[j] (root applies to every root joint).
std::vector<glm::dmat4> compose(const Skeleton& skeleton, const LocalPose& pose,
                                const glm::dmat4& root = glm::dmat4(1.0));

/// One joint of compose(): parent_world * T R S with the rotation normalized, and compose()'s checks
/// (non-finite local pose, zero quaternion, float32 overflow) as Error("joint J", ...). IK
/// (cpu/ik.hpp) recomposes a corrected subtree with it, bit for bit as compose() would.
glm::dmat4 compose_joint(const glm::dmat4& parent_world, size_t j, const glm::dvec3& translation, const glm::dquat& q,
                         const glm::dvec3& scale);

/// joint_matrix[k] = world[skin_joints[k]] * inverse_bind[k] (SPEC section 3).
std::vector<glm::dmat4> skinning_matrices(const SkinnedMesh& mesh, const std::vector<glm::dmat4>& world);

struct SkinnedVertices {
  std::vector<glm::dvec3> positions;
  std::vector<glm::dvec3> normals;   ///< empty when the mesh has none
  std::vector<glm::dvec3> tangents;  ///< empty when the mesh has none (xyz only; w is unchanged)
};

/// A mesh whose own inputs passed the skinning checks once, at upload (influence arrays, joint
/// indices, weights, finite attributes), with the bind directions' lengths that SPEC 3's
/// thresholds use every frame. Its linear_blend / dual_quaternion check only what a frame brings
/// (the joint matrices and the results) and are bit-identical to skin_linear_blend /
/// skin_dual_quaternion of the mesh, which are made of them. It refers to `mesh`, which must
/// outlive it unchanged.
class CheckedMesh {
 public:
  explicit CheckedMesh(const SkinnedMesh& mesh);  ///< throws Error as skin_linear_blend would
  const SkinnedMesh& mesh() const { return *mesh_; }

  /// `morphed` (SPEC 14): bind attributes after morphing, in place of the mesh's; nullptr: the mesh's.
  SkinnedVertices linear_blend(const std::vector<glm::dmat4>& joint_matrices,
                               const MorphedVertices* morphed = nullptr) const;
  SkinnedVertices dual_quaternion(const std::vector<glm::dmat4>& joint_matrices,
                                  const MorphedVertices* morphed = nullptr) const;

 private:
  /// The one-shot skin_* functions: they have checked the mesh and this call's joint matrices
  /// (check_mesh) already, and a morphed call does not need the mesh's own bind lengths.
  struct Prechecked {
    bool bind_lengths = true;
  };
  CheckedMesh(const SkinnedMesh& mesh, Prechecked);
  friend SkinnedVertices skin_linear_blend(const SkinnedMesh&, const std::vector<glm::dmat4>&);
  friend SkinnedVertices skin_dual_quaternion(const SkinnedMesh&, const std::vector<glm::dmat4>&);
  friend SkinnedVertices skin_morphed(const SkinnedMesh&, const std::vector<glm::dmat4>&, std::span<const double>,
                                      bool);

  const SkinnedMesh* mesh_;
  size_t joints_needed_ = 0;                            ///< 1 + the largest joint index
  bool frame_checked_ = false;                          ///< one-shot: the joint matrices too
  std::vector<double> normal_length_, tangent_length_;  ///< per vertex (empty without them)
};

/// Linear blend skinning exactly as SPEC section 3: positions blend joint matrices; normals blend
/// the regular joints' normal matrices inverse(J3)^T and are normalized; tangents blend the regular
/// joints' J3 and normalize. A vertex whose regular terms are absent or cancel (length <= 1e-12 x
/// sum_i w_i |N_i| |n|, N_i the term's matrix, max-abs norm) takes normalize(cofactor(B) n), B = sum_i w_i J3_i over all its
/// influences (for tangents normalize(B t)); where that is zero too (length <= 1e-12 |B|^2 |n|,
/// resp. 1e-12 |B| |t|, max-abs norm), its normalized bind direction (zero if that is zero).
SkinnedVertices skin_linear_blend(const SkinnedMesh& mesh, const std::vector<glm::dmat4>& joint_matrices);

/// Dual quaternion hemisphere rule (docs/conventions.md, "Dual quaternion pivot"): each vertex blends in the
/// hemisphere of its first influence with non-zero weight, flipping a term q when
/// dot(pivot, q) < -kHemisphereTie. Rotations 180 degrees apart (|dot| <= kHemisphereTie) are a
/// tie; SPEC 3's (-Q) makes them exact for joints mirrored along different axes (diag(-1, 1, 1)
/// and diag(1, -1, 1) give Rx(pi) and Ry(pi)), where either choice is a valid DQS and the sign of
/// rounding noise would decide. A tie keeps the joint quaternion's stored sign, canonical: the
/// first of w, x, y, z with |component| > kCanonicalSignComponent is positive. Both thresholds
/// lie well above float32 rounding of a unit quaternion (~1e-7), so the GPU makes the same choice.
inline constexpr double kHemisphereTie = 1e-5;
inline constexpr double kCanonicalSignComponent = 1e-4;

/// Dual quaternion skinning (Kavan et al. 2007). Each joint matrix is split into a rigid part
/// (rotation + translation, as a unit dual quaternion) and a remaining scale/shear 3x3
/// S = R^T * M3 that is applied first, blended linearly (Kavan's two-phase scheme); for rigid
/// joints S = I and this is plain DQS. Mirrored joints use (-Q)(-S) (SPEC section 3); singular
/// joints (is_singular_joint) take the nearest proper rotation R of nearest_rotation_decompose (an
/// SVD; no mirror rule) with S = sym(R^T J3), so positions follow R S = J3.
/// Normals and tangents use the regular influences only: M_n = R_n S_n with R_n the dual quaternion
/// blend of the regular joints' rotations (pivot: their first) and S_n their stretch blend; normal
/// = normalize(inverse(M_n)^T n), tangent = normalize(M_n t); a vertex with no regular influence
/// or a singular M_n takes the fallback of skin_linear_blend.
SkinnedVertices skin_dual_quaternion(const SkinnedMesh& mesh, const std::vector<glm::dmat4>& joint_matrices);

/// SPEC 14 then SPEC 3: morph_vertices with `weights` (skipped when all are 0), then the chosen
/// skinning of the morphed bind positions, normals and tangents.
SkinnedVertices skin_morphed(const SkinnedMesh& mesh, const std::vector<glm::dmat4>& joint_matrices,
                             std::span<const double> weights, bool dual_quaternion);

}  // namespace vkskin::cpu
