// SPDX-License-Identifier: MIT
// `vkskin eval` on both backends against the independent three.js results in data/oracle
// (see its README): node world matrices, skinned positions and normals, BVH joint positions.
#include "oracle_data.hpp"

#include <cmath>
#include <cstring>

using namespace vkskin::cli_test;
namespace fs = std::filesystem;

namespace {

nlohmann::json eval(const std::string& file, int clip, double time, const std::string& backend) {
  char args[512];
  std::snprintf(args, sizeof args, "eval %s --clip %d --time %.9g --backend %s%s", model(file).c_str(), clip, time,
                backend.c_str(), backend == "gpu" ? " --validate" : "");
  const CliRun run = run_vkskin(args);
  EXPECT_EQ(run.status, 0) << run.err;
  return run.status == 0 ? nlohmann::json::parse(run.out) : nlohmann::json();
}

class GltfOracle : public testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(GltfOracle, EvalMatchesThreeJs) {
  const auto& [name, backend] = GetParam();
  const nlohmann::json manifest = nlohmann::json::parse(read_text(oracle(name + "/manifest.json")));
  const std::vector<float> data = read_floats(oracle(name + "/data.bin"));
  const size_t nodes = manifest.at("node_count");
  const double diag = manifest.at("model_size_bbox_diag");
  for (const nlohmann::json& c : manifest.at("cases")) {
    const int anim = c.at("animation");
    const double t = c.at("time");
    SCOPED_TRACE(name + " " + backend + " t=" + std::to_string(t));
    const nlohmann::json j = eval(manifest.at("model"), anim, t, backend);
    ASSERT_EQ(j.at("nodes").size(), nodes);
    const float* world = record(data, c.at("node_world"), nodes * 16);
    double node_error = 0.0;
    for (size_t n = 0; n < nodes; ++n) {
      for (size_t e = 0; e < 16; ++e) {
        node_error = std::max(node_error, std::abs(j["nodes"][n]["world"][e].get<double>() - world[n * 16 + e]));
      }
    }
    // Holding matrices to the positions' bound (README of the oracle): 1e-4 x the model's size.
    EXPECT_LE(node_error, 1e-4 * std::max(1.0, diag));
    const nlohmann::json& prims = j.at("primitives");
    ASSERT_EQ(prims.size(), c.at("positions").size());
    for (size_t p = 0; p < prims.size(); ++p) {
      const size_t count = prims[p].at("positions").size();
      const float* pos = record(data, c.at("positions")[p], count);
      const float* nrm = record(data, c.at("normals")[p], count);
      double pos_error = 0.0, normal_error = 0.0;
      for (size_t v = 0; v < count / 3; ++v) {
        double d2 = 0.0;
        for (size_t k = 0; k < 3; ++k) {
          const double d = prims[p]["positions"][3 * v + k].get<double>() - pos[3 * v + k];
          d2 += d * d;
          normal_error =
              std::max(normal_error, std::abs(prims[p]["normals"][3 * v + k].get<double>() - nrm[3 * v + k]));
        }
        pos_error = std::max(pos_error, std::sqrt(d2));
      }
      EXPECT_LE(pos_error, 1e-4 * diag) << "primitive " << p;
      EXPECT_LE(normal_error, 1e-4) << "primitive " << p;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Models, GltfOracle,
                         testing::Combine(testing::Values("CesiumMan", "RiggedFigure"), testing::Values("cpu", "gpu")),
                         [](const auto& info) { return std::get<0>(info.param) + "_" + std::get<1>(info.param); });

class BvhOracle : public testing::TestWithParam<std::string> {};

TEST_P(BvhOracle, JointPositionsMatchThreeJs) {
  const std::string backend = GetParam();
  const nlohmann::json manifest = nlohmann::json::parse(read_text(oracle("bvh/test_mocapbank/manifest.json")));
  const std::vector<float> frames = read_floats(oracle("bvh/test_mocapbank/frames.bin"));
  const nlohmann::json& joints = manifest.at("joints");
  const double diag = manifest.at("check_vs_spec_reference").at("first_frame_bbox_diag");
  const double frame_time = manifest.at("frame_time");
  // (time, expected positions of every file joint incl. End Sites)
  std::vector<std::pair<double, std::vector<double>>> cases;
  for (const nlohmann::json& s : manifest.at("samples")) cases.emplace_back(s.at("time"), s.at("positions"));
  for (size_t frame : {size_t(1), size_t(200), size_t(454)}) {
    const float* f = frames.data() + frame * joints.size() * 3;
    cases.emplace_back(frame * frame_time, std::vector<double>(f, f + joints.size() * 3));
  }
  for (const auto& [time, expected] : cases) {
    SCOPED_TRACE(backend + " t=" + std::to_string(time));
    const nlohmann::json j = eval("test_mocapbank.bvh", 0, time, backend);
    ASSERT_TRUE(j.at("primitives").empty());
    size_t node = 0;
    double error = 0.0;
    for (size_t k = 0; k < joints.size(); ++k) {
      if (joints[k].at("end_site").get<bool>()) continue;
      ASSERT_LT(node, j.at("nodes").size());
      EXPECT_EQ(j["nodes"][node]["name"], joints[k]["name"]);
      for (size_t c = 0; c < 3; ++c) {
        error = std::max(error, std::abs(j["nodes"][node]["world"][12 + c].get<double>() - expected[3 * k + c]));
      }
      ++node;
    }
    EXPECT_EQ(node, j.at("nodes").size());  // End Sites excluded, every joint reported
    EXPECT_LE(error, 1e-4 * diag);
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, BvhOracle, testing::Values("cpu", "gpu"));

}  // namespace
