#include "app/compare.hpp"

#include "model/mesh.hpp"

#include <algorithm>
#include <cmath>

namespace vkskin::app {

void QuantityError::add(double error, double limit, const std::string& item) {
  max = std::max(max, error);
  sum += error;
  ++count;
  const double ratio = limit > 0.0 ? error / limit : (error > 0.0 ? INFINITY : 0.0);
  if (ratio > worst_ratio || worst_item.empty()) {
    worst_ratio = ratio;
    worst_limit = limit;
    worst_item = item;
  }
}

void compare_pose(const io::Asset& asset, const AssetPose& gpu, const AssetPose& cpu, const std::string& label,
                  ConformanceReport& report) {
  ++report.cases;
  // SPEC 6: joint world matrices within 1e-5 * (1 + the largest |translation| in the pose).
  double largest_translation = 0.0;
  for (const glm::dmat4& m : cpu.node_world) {
    for (int r = 0; r < 3; ++r) largest_translation = std::max(largest_translation, std::abs(m[3][r]));
  }
  const double joint_limit = 1e-5 * (1.0 + largest_translation);
  for (size_t n = 0; n < cpu.node_world.size(); ++n) {
    double error = 0.0;
    for (int c = 0; c < 4; ++c) {
      for (int r = 0; r < 4; ++r) error = std::max(error, std::abs(gpu.node_world[n][c][r] - cpu.node_world[n][c][r]));
    }
    report.joints.add(error, joint_limit, label + " node " + std::to_string(n));
  }
  for (size_t p = 0; p < cpu.primitives.size(); ++p) {
    // SPEC 6: positions within 2e-5 * the mesh's bind-pose bounding-box diagonal; normals 1e-4.
    const double position_limit = 2e-5 * bbox_diagonal(asset.meshes[p]);
    const PrimitiveResult& g = gpu.primitives[p];
    const PrimitiveResult& c = cpu.primitives[p];
    for (size_t v = 0; v < c.positions.size(); ++v) {
      const std::string item = label + " primitive " + std::to_string(p) + " vertex " + std::to_string(v);
      report.positions.add(glm::length(g.positions[v] - c.positions[v]), position_limit, item);
      if (!c.normals.empty()) {
        const glm::dvec3 d = glm::abs(g.normals[v] - c.normals[v]);
        report.normals.add(std::max({d.x, d.y, d.z}), 1e-4, item);
      }
    }
  }
}

void ConformanceReport::print(std::FILE* out) const {
  std::fprintf(out, "GPU vs CPU reference (%zu cases, SPEC section 6 tolerances):\n", cases);
  for (const QuantityError* q : {&joints, &positions, &normals}) {
    if (q->count == 0) {
      std::fprintf(out, "  %-36s none\n", q->name);
      continue;
    }
    std::fprintf(out, "  %-36s max %.3g  mean %.3g  worst %.2f x limit %.3g at %s  %s\n", q->name, q->max, q->mean(),
                 q->worst_ratio, q->worst_limit, q->worst_item.c_str(), q->pass() ? "ok" : "FAIL");
  }
  std::fprintf(out, "  result: %s\n", pass() ? "PASS" : "FAIL");
}

nlohmann::ordered_json ConformanceReport::to_json() const {
  nlohmann::ordered_json j;
  j["cases"] = cases;
  j["pass"] = pass();
  for (const QuantityError* q : {&joints, &positions, &normals}) {
    j["quantities"].push_back({{"name", q->name},
                               {"items", q->count},
                               {"max", q->max},
                               {"mean", q->mean()},
                               {"worst_ratio_to_limit", q->worst_ratio},
                               {"worst_limit", q->worst_limit},
                               {"worst_item", q->worst_item},
                               {"pass", q->pass()}});
  }
  return j;
}

}  // namespace vkskin::app
