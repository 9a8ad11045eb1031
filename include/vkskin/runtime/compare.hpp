// SPDX-License-Identifier: MIT
// GPU-vs-CPU error report per quantity (SPEC section 6), shared by `conform` and `crowd`. The
// comparison itself is the library's (gpu/conformance.hpp), so the commands and
// gpu::run_conformance fail the same results: a NaN or Inf on either side fails.
#pragma once

#include "vkskin/runtime/evaluate.hpp"
#include "vkskin/gpu/conformance.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <string>
#include <vector>

namespace vkskin {

/// [[nodiscard]]: a check's verdict; dropping it hides a failure.
struct [[nodiscard]] ConformanceReport {
  gpu::QuantityError joints, positions, normals;
  /// QuantityError::worst_instance indexes these: "<case>" for joints, "<case> primitive P" for
  /// vertices.
  std::vector<std::string> labels;
  size_t cases = 0;

  bool pass() const { return joints.pass() && positions.pass() && normals.pass(); }
  bool finite() const { return joints.finite() && positions.finite() && normals.finite(); }
  /// Where the worst (or first non-finite) item of `q` is, e.g. "instance 3 node 5".
  std::string worst_item(const gpu::QuantityError& q) const;
  /// The first quantity that holds a non-finite value, as "<item>: <quantity> not finite ..."; empty when none.
  std::string non_finite_problem() const;
  void print(std::FILE* out) const;
  /// Only for a finite report (the JSON writers refuse non-finite numbers; see non_finite_problem).
  nlohmann::ordered_json to_json() const;
};

/// Adds one case (a pose of the asset) to the report; `label` names the case in worst items.
/// `position_scale` scales the position tolerance (a scene agent's world scales its mesh).
void compare_pose(const io::Asset& asset, const AssetPose& gpu, const AssetPose& cpu, const std::string& label,
                  ConformanceReport& report, double position_scale = 1.0);

}  // namespace vkskin
