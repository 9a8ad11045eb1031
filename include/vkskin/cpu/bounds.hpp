// SPDX-License-Identifier: MIT
// Conservative bounds of skinned instances and frustum culling, in double (docs/gpu.md, "Culling and
// LOD", has the proofs). The GPU cull kernel (shaders/cull.comp) computes the same linear blend
// bounds in float and is held to visible_instances() by tests/gpu/culling_test.cpp.
//
// Linear blend: skinned v' = sum_i w_i J_i p with J_i p inside joint i's world sphere, so v' lies in
// the convex hull of the spheres (times sum w): not in their union, but in any convex set holding
// them, the box below or its enclosing sphere. Dual quaternion skinning is no convex combination
// of the J_i p; dual_quaternion_bounds() has its own bound.
#pragma once

#include "vkskin/model/bounds.hpp"
#include "vkskin/model/clip.hpp"
#include "vkskin/model/skeleton.hpp"

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace vkskin::cpu {

/// Float evaluation allowance added to every radius and box side: kBoundsPadding * (|centre| +
/// radius). It covers the GPU kernel's float32 arithmetic and SPEC 6's GPU position error
/// (2e-5 of the mesh's size), so that what the GPU skins stays inside what it bounds.
inline constexpr double kBoundsPadding = 1e-4;
/// Dual quaternion bounds give up (unbounded, never culled) where the lower bound on the norm of
/// a vertex's rotation blend falls below this (co-influencing joints near 180 degrees apart
/// while the pivot's weight is small): the bound grows as its inverse.
inline constexpr double kMinBlendNorm = 0.02;

struct Aabb {
  glm::dvec3 min{0.0}, max{0.0};
};

struct Sphere {
  glm::dvec3 centre{0.0};
  double radius = 0.0;
};

/// unbounded: the bound does not exist or is not trusted (a non-finite matrix; DQS with
/// near-opposite rotations); such an instance is always visible.
struct InstanceBounds {
  Aabb box;
  Sphere sphere;
  bool unbounded = false;
};

/// An upper bound on the spectral norm (largest stretch) of a, exact for a rotation times a
/// uniform or axis-aligned scale: sqrt(min(trace(G), max row sum |G|)), G = a^T a. Both are
/// norms of G that bound its largest eigenvalue; the largest column length is not (shear).
double spectral_norm_bound(const glm::dmat3& a);

/// Linear blend bounds from the instance's joint world matrices (skeleton order, as cpu::compose
/// returns them; skinning matrices are world * inverse_bind): the box of the joint spheres mapped
/// by world(joint) (centre transformed, radius times spectral_norm_bound) and the box's
/// circumsphere (what shaders/cull.comp computes in one pass), both grown by the weight slack and
/// kBoundsPadding.
InstanceBounds linear_blend_bounds(const MeshBounds& mesh, const std::vector<glm::dmat4>& world);

/// Dual quaternion bounds from the skinning matrices (cpu::skinning_matrices): a sphere about C,
/// the midpoint of the box of the used joints' translations t_k, of radius
///   W sigma rho + (W / N) max_k |t_k - C|,
/// W = 1 + weight slack, sigma the largest spectral_norm_bound of the polar stretches, rho the
/// mesh's bind radius, N a lower bound on the norm of every vertex's rotation blend from the
/// pivot weights and the alignments |dot(r_p, r_k)| of the mesh's pivot pairs (unbounded below
/// kMinBlendNorm). The box is the sphere's.
InstanceBounds dual_quaternion_bounds(const MeshBounds& mesh, const std::vector<glm::dmat4>& joint_matrices);

/// Pose-skip mode's bound (docs/gpu.md, "Culling and LOD"), before any pose is computed: per joint an
/// upper bound on its local translation length and on its largest |scale component| over every
/// time of a clip. Rotations never lengthen a chain, so joint j's origin lies within
/// reach_j = reach_parent + A_parent |t_j| of the model origin, A_j = A_parent s_j bounding the
/// stretch of its world 3x3.
struct PoseLimits {
  std::vector<double> translation;  ///< per joint
  std::vector<double> scale;        ///< per joint
};

/// Key maxima for STEP and LINEAR tracks (both stay in the keys' convex hull); for CUBICSPLINE
/// per segment max(|p0|, |p1|) + 4/27 (|b0| + |a1|) dt, b0 / a1 the out / in tangents (the
/// Hermite weights of the tangents never exceed 4/27). Rest values where a joint has no track;
/// clip may be null (rest pose). Throws for a clip of another joint count.
PoseLimits clip_pose_limits(const Skeleton& skeleton, const Clip* clip);

/// The linear blend bound of every pose within `limits`: a sphere about instance_world's origin
/// of radius spectral_norm_bound(instance_world) * max_k (reach_j + A_j (|c_k| + r_k)) over the
/// skin joints k (j = their joint), and its box; grown as linear_blend_bounds grows them.
InstanceBounds pose_free_bounds(const Skeleton& skeleton, const MeshBounds& mesh, const PoseLimits& limits,
                                const glm::dmat4& instance_world);

/// Inside: dot(normal, p) + d >= 0, |normal| = 1 (signed distance).
struct Plane {
  glm::dvec3 normal{0.0, 1.0, 0.0};
  double d = 0.0;
  double distance(const glm::dvec3& p) const { return glm::dot(normal, p) + d; }
};

/// Planes in the order left, right, bottom, top, near, far.
struct Frustum {
  std::array<Plane, 6> planes;
};

/// A pinhole camera, +Y up (SPEC 10): looks from eye at target, vertical field of view fov_y_deg,
/// aspect = width / height, clip distances along the view direction 0 < near < far.
struct Camera {
  glm::dvec3 eye{0.0}, target{0.0, 0.0, -1.0};
  double fov_y_deg = 40.0;
  double aspect = 16.0 / 9.0;
  double near = 0.1, far = 1000.0;
};

/// Throws vkskin::Error("camera", ...) for a non-finite value, eye == target, a view direction
/// along +Y (no horizon to orient the image), fov outside (0, 180), aspect <= 0 or bad clip range.
Frustum make_frustum(const Camera& camera);

bool point_in_frustum(const Frustum& f, const glm::dvec3& p);
/// Conservative: false only when the sphere lies wholly outside one plane, hence misses the frustum.
bool sphere_in_frustum(const Frustum& f, const Sphere& s);
/// Conservative likewise: false only when the box's corner farthest along some plane's normal
/// is outside that plane.
bool aabb_in_frustum(const Frustum& f, const Aabb& b);
/// Unbounded, or both the sphere and the box pass.
bool bounds_in_frustum(const Frustum& f, const InstanceBounds& b);

/// Indices of the instances that bounds_in_frustum keeps, ascending.
std::vector<uint32_t> visible_instances(const Frustum& f, std::span<const InstanceBounds> bounds);

}  // namespace vkskin::cpu
