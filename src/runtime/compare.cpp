// SPDX-License-Identifier: MIT
#include "vkskin/runtime/compare.hpp"

#include "vkskin/model/mesh.hpp"

namespace vkskin {
namespace {

struct Quantity {
  const char* name;
  const char* item;  // what worst_item counts
  const gpu::QuantityError ConformanceReport::*error;
};
constexpr Quantity kQuantities[] = {
    {"joint world matrices (max element)", "node", &ConformanceReport::joints},
    {"skinned positions (max component)", "vertex", &ConformanceReport::positions},
    {"skinned normals (max component)", "vertex", &ConformanceReport::normals},
};

}  // namespace

void compare_pose(const io::Asset& asset, const AssetPose& gpu, const AssetPose& cpu, const std::string& label,
                  ConformanceReport& report, double position_scale) {
  ++report.cases;
  const uint32_t pose_label = uint32_t(report.labels.size());
  report.labels.push_back(label);
  gpu::compare_joints(report.joints, cpu.node_world, gpu.node_world, pose_label);
  for (size_t p = 0; p < cpu.primitives.size(); ++p) {
    const uint32_t primitive_label = uint32_t(report.labels.size());
    report.labels.push_back(label + " primitive " + std::to_string(p));
    const PrimitiveResult& c = cpu.primitives[p];
    const PrimitiveResult empty;
    const PrimitiveResult& g = p < gpu.primitives.size() ? gpu.primitives[p] : empty;
    gpu::compare_positions(report.positions, c.positions, g.positions, position_scale * gpu::position_tolerance(asset.meshes[p]),
                         primitive_label);
    if (!c.normals.empty() || !g.normals.empty()) {
      gpu::compare_vectors(report.normals, c.normals, g.normals, gpu::kNormalTolerance, primitive_label);
    }
  }
}

std::string ConformanceReport::worst_item(const gpu::QuantityError& q) const {
  const char* item = &q == &joints ? "node" : "vertex";
  const std::string where = q.worst_instance < labels.size() ? labels[q.worst_instance] : "?";
  return where + " " + item + " " + std::to_string(q.worst_item);
}

std::string ConformanceReport::non_finite_problem() const {
  for (const Quantity& k : kQuantities) {
    const gpu::QuantityError& q = this->*k.error;
    if (q.finite()) continue;
    return worst_item(q) + ": " + k.name + ": not finite (GPU result or CPU reference holds NaN or Inf; " +
           std::to_string(q.non_finite) + " items)";
  }
  return {};
}

void ConformanceReport::print(std::FILE* out) const {
  std::fprintf(out, "GPU vs CPU reference (%zu cases, SPEC section 6 tolerances):\n", cases);
  for (const Quantity& k : kQuantities) {
    const gpu::QuantityError& q = this->*k.error;
    if (q.count == 0) {
      std::fprintf(out, "  %-36s none\n", k.name);
    } else if (!q.finite()) {
      // Never a number: inf or nan in the table would read as a value.
      std::fprintf(out, "  %-36s %s, first at %s  FAIL\n", k.name, gpu::describe_max_mean(q).c_str(),
                   worst_item(q).c_str());
    } else {
      std::fprintf(out, "  %-36s %s  worst %.2f x limit %.3g at %s  %s\n", k.name, gpu::describe_max_mean(q).c_str(),
                   q.worst_ratio, q.worst_tolerance, worst_item(q).c_str(), q.pass() ? "ok" : "FAIL");
    }
  }
  std::fprintf(out, "  result: %s\n", pass() ? "PASS" : "FAIL");
}

nlohmann::ordered_json ConformanceReport::to_json() const {
  nlohmann::ordered_json j;
  j["cases"] = cases;
  j["pass"] = pass();
  for (const Quantity& k : kQuantities) {
    const gpu::QuantityError& q = this->*k.error;
    j["quantities"].push_back({{"name", k.name},
                               {"items", q.count},
                               {"max", q.max},
                               {"mean", q.mean},
                               {"worst_ratio_to_limit", q.worst_ratio},
                               {"worst_limit", q.worst_tolerance},
                               {"worst_item", q.count ? worst_item(q) : std::string()},
                               {"pass", q.pass()}});
  }
  return j;
}

}  // namespace vkskin
