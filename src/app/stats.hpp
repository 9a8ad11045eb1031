// SPDX-License-Identifier: MIT
// Median / min / max of repeated measurements (every figure vkskin reports is one of these).
#pragma once

#include <algorithm>
#include <vector>

namespace vkskin::app {

struct Summary {
  double median = 0.0, min = 0.0, max = 0.0;
};

inline Summary summarize(std::vector<double> values) {
  if (values.empty()) return {};
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  const double median = n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
  return {median, values.front(), values.back()};
}

// A rate (items per second) from a time in milliseconds; the fastest frame gives the max rate.
inline Summary rate_per_s(double items, const Summary& ms) {
  auto per_s = [&](double t) { return t > 0.0 ? items / (t * 1e-3) : 0.0; };
  return {per_s(ms.median), per_s(ms.max), per_s(ms.min)};
}

}  // namespace vkskin::app
