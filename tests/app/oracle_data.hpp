// SPDX-License-Identifier: MIT
// Reading the expected results in data/oracle (see its README): a manifest's
// {"offset": BYTES, "count": FLOATS} records point into a float32 little-endian .bin.
#pragma once

#include "cli.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace vkskin::cli_test {

inline std::filesystem::path oracle(const std::string& rel) { return std::filesystem::path(VKSKIN_ORACLE_DIR) / rel; }

inline std::vector<float> read_floats(const std::filesystem::path& path) {
  const std::string bytes = read_text(path);
  std::vector<float> f(bytes.size() / 4);
  std::memcpy(f.data(), bytes.data(), f.size() * 4);
  return f;
}

// The `count` floats a record points at; a record past the end of the data is an error.
inline const float* record(const std::vector<float>& data, const nlohmann::json& r, size_t count) {
  const size_t offset = r.at("offset").get<size_t>() / 4;
  EXPECT_EQ(r.at("count").get<size_t>(), count);
  if (offset + count > data.size()) throw std::runtime_error("oracle record out of range");
  return data.data() + offset;
}

// The largest errors of one eval output against one oracle case (node_world, positions, normals):
// 3x3 parts relative to each node's own scale (its largest expected column length), translations
// and positions relative to the model size `diag`, normals absolute.
struct CaseErrors {
  double matrix = 0.0, translation = 0.0, position = 0.0, normal = 0.0;
};

inline CaseErrors compare_case(const nlohmann::json& out, const nlohmann::json& c, const std::vector<float>& data,
                               size_t nodes, double diag) {
  CaseErrors e;
  EXPECT_EQ(out.at("nodes").size(), nodes);
  if (out.at("nodes").size() != nodes) return {1e30, 1e30, 1e30, 1e30};
  const float* world = record(data, c.at("node_world"), nodes * 16);
  for (size_t n = 0; n < nodes; ++n) {
    const nlohmann::json& m = out["nodes"][n]["world"];
    const float* w = world + n * 16;
    double scale = 0.0;
    for (size_t col = 0; col < 3; ++col) {
      scale = std::max(scale, std::sqrt(double(w[4 * col]) * w[4 * col] + double(w[4 * col + 1]) * w[4 * col + 1] +
                                        double(w[4 * col + 2]) * w[4 * col + 2]));
    }
    double d3 = 0.0, dt = 0.0;
    for (size_t k = 0; k < 16; ++k) {
      const double d = std::abs(m[k].get<double>() - w[k]);
      if (k < 12 && k % 4 < 3) {
        d3 = std::max(d3, d);
      } else {
        dt = std::max(dt, d);
      }
    }
    e.matrix = std::max(e.matrix, d3 / std::max(scale, 1e-30));
    e.translation = std::max(e.translation, dt / diag);
  }
  const nlohmann::json& prims = out.at("primitives");
  EXPECT_EQ(prims.size(), c.at("positions").size());
  for (size_t p = 0; p < std::min(prims.size(), c.at("positions").size()); ++p) {
    const size_t count = prims[p].at("positions").size();
    const float* pos = record(data, c.at("positions")[p], count);
    for (size_t v = 0; v < count / 3; ++v) {
      double d2 = 0.0;
      for (size_t k = 0; k < 3; ++k) {
        const double d = prims[p]["positions"][3 * v + k].get<double>() - pos[3 * v + k];
        d2 += d * d;
      }
      e.position = std::max(e.position, std::sqrt(d2) / diag);
    }
    if (c.at("normals")[p].is_null()) {
      EXPECT_TRUE(prims[p].at("normals").is_null());
    } else {
      const float* nrm = record(data, c.at("normals")[p], count);
      for (size_t k = 0; k < count; ++k) {
        e.normal = std::max(e.normal, std::abs(prims[p]["normals"][k].get<double>() - nrm[k]));
      }
    }
  }
  return e;
}

}  // namespace vkskin::cli_test
