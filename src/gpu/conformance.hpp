// GPU-vs-CPU conformance: evaluates a batch on the GPU, recomputes it with the double-precision
// CPU reference from the evaluator's own validated assets, and reports the error per quantity
// against SPEC section 6.
#pragma once

#include "gpu/evaluator.hpp"

#include <cstdint>
#include <span>
#include <string>

namespace vkskin::gpu {

struct QuantityError {
  uint64_t count = 0;           // elements / components compared
  double max = 0.0;             // largest absolute error
  double mean = 0.0;            // mean absolute error
  double worst_ratio = 0.0;     // largest error / tolerance (pass: <= 1)
  double worst_error = 0.0;     // the error and tolerance of that item
  double worst_tolerance = 0.0;
  uint32_t worst_instance = UINT32_MAX;
  uint32_t worst_item = UINT32_MAX;  // joint (caller order) or vertex index
  bool pass() const { return worst_ratio <= 1.0; }
};

struct ConformanceOptions {
  FrameOptions frame;
  uint32_t instance_stride = 1;  // compare every k-th instance (the GPU still evaluates all)
};

struct ConformanceReport {
  Status status;  // of the GPU frame; nothing is compared when it failed
  QuantityError joints;     // joint world matrix elements: tol 1e-5 * (1 + largest |translation| of the pose)
  QuantityError positions;  // skinned position components: tol 2e-5 * bind-pose bbox diagonal
  QuantityError normals;    // skinned normal components: tol 1e-4
  QuantityError tangents;   // skinned tangent components: tol 1e-4 (as normals)
  uint32_t instances_checked = 0;
  bool pass() const { return status.ok() && joints.pass() && positions.pass() && normals.pass() && tangents.pass(); }
  std::string format() const;  // one line per quantity: max, mean, worst item, verdict
};

ConformanceReport run_conformance(Evaluator& evaluator, std::span<const Instance> instances,
                                  const ConformanceOptions& options = {});

}  // namespace vkskin::gpu
