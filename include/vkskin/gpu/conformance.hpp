// SPDX-License-Identifier: MIT
// GPU-vs-CPU conformance: evaluates a batch on the GPU, recomputes it with the double-precision
// CPU reference from the evaluator's own validated assets, and reports the error per quantity
// against SPEC section 6.
//
// The checker below (QuantityError::add, the *_error functions, compare_joints/compare_vectors)
// is the one rule used by run_conformance and by the vkskin commands (conform, crowd --check):
// a value that is not finite on either side (GPU result or CPU reference) is an error of +inf and
// fails. A comparison with NaN is false, so a NaN that reached a plain `error > limit` or
// `std::max` would be skipped and a NaN output would pass.
#pragma once

#include "vkskin/cpu/reference.hpp"
#include "vkskin/gpu/evaluator.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <span>
#include <string>

namespace vkskin::gpu {

/// Errors of one quantity over many items (a joint's matrix, a vertex's position or normal); each
/// item's error is its largest component error.
struct QuantityError {
  uint64_t count = 0;           ///< items compared
  uint64_t non_finite = 0;      ///< items with a NaN or Inf on either side (each fails)
  double max = 0.0;             ///< largest error (+inf when non_finite > 0)
  double mean = 0.0;            ///< mean error (+inf when non_finite > 0)
  double sum = 0.0;
  double worst_ratio = 0.0;     ///< largest error / tolerance (pass: <= 1)
  double worst_error = 0.0;     ///< the error and tolerance of that item
  double worst_tolerance = 0.0;
  uint32_t worst_instance = UINT32_MAX;  ///< instance (run_conformance) or case index (the CLI)
  uint32_t worst_item = UINT32_MAX;      ///< joint (caller order) or vertex index

  /// One item. A non-finite error or tolerance makes the ratio +inf; a zero tolerance passes only
  /// an exact match.
  void add(double error, double tolerance, uint32_t instance, uint32_t item);
  bool finite() const { return non_finite == 0; }
  bool pass() const { return non_finite == 0 && worst_ratio <= 1.0; }
};

/// |reference - result|, +inf when either is not finite.
double component_error(double reference, double result);
double matrix_error(const glm::dmat4& reference, const glm::dmat4& result);  ///< largest element error
double vector_error(const glm::dvec3& reference, const glm::dvec3& result);  ///< largest component error

/// SPEC section 6 tolerances. joint_tolerance is NaN (fails every item) when the reference pose
/// itself is not finite.
double joint_tolerance(std::span<const glm::dmat4> reference_world);  ///< 1e-5 * (1 + largest |translation|)
double position_tolerance(const SkinnedMesh& mesh);                   ///< 2e-5 * bind-pose bbox diagonal
inline constexpr double kNormalTolerance = 1e-4;                      ///< normals and tangents
/// Positions also get 4e-7 x |p| for a world-space position p: float32 far from the origin.
inline constexpr double kFarPositionTolerance = 4e-7;

/// One case: item k of `reference` against item k of `result`. Items missing on one side (size
/// mismatch) count as non-finite errors.
void compare_joints(QuantityError& q, std::span<const glm::dmat4> reference, std::span<const glm::dmat4> result,
                    uint32_t instance);
void compare_vectors(QuantityError& q, std::span<const glm::dvec3> reference, std::span<const glm::dvec3> result,
                     double tolerance, uint32_t instance);

/// Positions: item k's tolerance is `tolerance` (position_tolerance) + kFarPositionTolerance x
/// |reference[k]| (SPEC 6).
void compare_positions(QuantityError& q, std::span<const glm::dvec3> reference, std::span<const glm::dvec3> result,
                       double tolerance, uint32_t instance);

/// "max 1.2e-06 mean 3e-07" or "not finite (3 items with NaN or Inf)": never prints a non-finite number.
std::string describe_max_mean(const QuantityError& q);

struct ConformanceOptions {
  FrameOptions frame;
  uint32_t instance_stride = 1;  ///< compare every k-th instance (the GPU still evaluates all)
};

struct [[nodiscard]] ConformanceReport {
  Status status;  ///< of the GPU frame; nothing is compared when it failed
  QuantityError joints;     ///< joint world matrices: tol 1e-5 * (1 + largest |translation| of the pose)
  QuantityError positions;  ///< skinned positions (largest component): tol 2e-5 * bind-pose bbox diagonal + 4e-7 |p|
  QuantityError normals;    ///< skinned normals (largest component): tol 1e-4
  QuantityError tangents;   ///< skinned tangents xyz (largest component): tol 1e-4 (as normals)
  uint32_t instances_checked = 0;
  bool pass() const { return status.ok() && joints.pass() && positions.pass() && normals.pass() && tangents.pass(); }
  std::string format() const;  ///< one line per quantity: max, mean, worst item, verdict
};

[[nodiscard]] ConformanceReport run_conformance(Evaluator& evaluator, std::span<const Instance> instances,
                                  const ConformanceOptions& options = {});
/// The same for instances with layer stacks (Instance::layer_first / layer_count into `layers`),
/// held to cpu::sample_layer_stack.
[[nodiscard]] ConformanceReport run_conformance(Evaluator& evaluator, std::span<const Instance> instances,
                                  std::span<const Layer> layers, const ConformanceOptions& options);

/// The CPU reference's local pose of an instance as the evaluator was asked for it, from the
/// evaluator's validated assets (evaluator joint order): its clip at clip_local_time, or its layer
/// stack through cpu::sample_layer_stack with each layer's time wrapped as the GPU wraps it.
/// Throws vkskin::Error where the reference does (a bad stack, a non-finite blend).
cpu::LocalPose reference_local_pose(const Evaluator& evaluator, const Instance& instance, std::span<const Layer> layers);

}  // namespace vkskin::gpu
