// GPU-vs-CPU error report per quantity (SPEC section 6), shared by `conform` and `crowd`.
#pragma once

#include "app/evaluate.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <string>

namespace vkskin::app {

// Errors of one quantity over many items; each item has its own limit (SPEC 6 scales some
// limits per pose or per mesh), and the quantity passes when no item exceeds its limit.
struct QuantityError {
  explicit QuantityError(const char* quantity) : name(quantity) {}
  const char* name;
  double max = 0.0, sum = 0.0;
  size_t count = 0;
  double worst_ratio = 0.0;  // largest error / limit
  double worst_limit = 0.0;
  std::string worst_item;    // where the largest error / limit is

  void add(double error, double limit, const std::string& item);
  double mean() const { return count ? sum / double(count) : 0.0; }
  bool pass() const { return worst_ratio <= 1.0; }
};

struct ConformanceReport {
  QuantityError joints{"joint world matrices (max element)"};
  QuantityError positions{"skinned positions (max distance)"};
  QuantityError normals{"skinned normals (max component)"};
  size_t cases = 0;

  bool pass() const { return joints.pass() && positions.pass() && normals.pass(); }
  void print(std::FILE* out) const;
  nlohmann::ordered_json to_json() const;
};

// Adds one case (a pose of the asset) to the report; `label` names the case in worst items.
void compare_pose(const io::Asset& asset, const AssetPose& gpu, const AssetPose& cpu, const std::string& label,
                  ConformanceReport& report);

}  // namespace vkskin::app
