// SPDX-License-Identifier: MIT
// `vkskin eval --layer ...` (SPEC 9) against the independent float64 results in
// data/oracle/layers (see data/oracle/README.md): node world matrices and skinned positions of
// Fox.glb for 15 layer stacks, and the "layers" echo of each. Built twice: LayersOracle runs
// --backend cpu (no device, label cpu), LayersOracleGpu (VKSKIN_LAYERS_GPU) --backend gpu.
#include "oracle_data.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

using namespace vkskin::cli_test;
namespace fs = std::filesystem;

namespace {

// Measured with this test's own report (docs/layers.md, "Layered poses"): the worst case over the 15 stacks
// was 6.3e-8 relative (3x3 parts, single_full_weight), 2.1e-8 x model size (translations,
// additive_masked_spine) and 2.8e-8 x model size (positions, additive_masked_spine): the float32
// rounding of the expected data. The limits are about 10x that, far inside the oracle's tolerances
// (1e-4 for each).
// The GPU (float32) is held to SPEC 6's scale instead: 1e-5 for matrices, 2e-5 x model size for
// positions.
#ifdef VKSKIN_LAYERS_GPU
#define LAYERS_ORACLE LayersOracleGpu
constexpr const char* kBackend = " --backend gpu";
constexpr double kMatrixLimit = 1e-5;
constexpr double kTranslationLimit = 1e-5;
constexpr double kPositionLimit = 2e-5;
#else
#define LAYERS_ORACLE LayersOracle
constexpr const char* kBackend = " --backend cpu";
constexpr double kMatrixLimit = 7e-7;       // 3x3 part, relative to the node's own scale
constexpr double kTranslationLimit = 2e-7;  // x model size
constexpr double kPositionLimit = 3e-7;     // x model size
#endif

TEST(LAYERS_ORACLE, FoxStacksMatchTheIndependentReference) {
  const nlohmann::json manifest = nlohmann::json::parse(read_text(oracle("layers/Fox/manifest.json")));
  const std::vector<float> data = read_floats(oracle("layers/Fox/data.bin"));
  const size_t nodes = manifest.at("node_count");
  const double diag = manifest.at("model_size_bbox_diag");
  ASSERT_EQ(manifest.at("cases").size(), 15u);
  double worst_matrix = 0.0, worst_translation = 0.0, worst_position = 0.0;
  for (const nlohmann::json& c : manifest.at("cases")) {
    const std::string name = c.at("name");
    SCOPED_TRACE(name);
    std::string args = "eval " + model("Fox.glb") + kBackend;
    for (const nlohmann::json& a : c.at("args")) {
      args += ' ';  // not " " + string: g++ 12 warns falsely (-Wrestrict) on that form
      args += quote(a.get<std::string>());
    }
    const CliRun run = run_vkskin(args);
    ASSERT_EQ(run.status, 0) << run.err;
    const nlohmann::json j = nlohmann::json::parse(run.out);
    EXPECT_FALSE(j.contains("clip"));
    EXPECT_FALSE(j.contains("clip_name"));
    EXPECT_EQ(j.at("time").get<double>(), c.at("time").get<double>());
    // The echo of the stack.
    const nlohmann::json& layers = j.at("layers");
    ASSERT_EQ(layers.size(), c.at("layers").size());
    for (size_t k = 0; k < layers.size(); ++k) {
      const nlohmann::json& want = c["layers"][k];
      EXPECT_EQ(layers[k].at("clip"), want.at("clip"));
      EXPECT_EQ(layers[k].at("clip_name"), want.at("clip_name"));
      EXPECT_EQ(layers[k].at("time").get<double>(), want.at("time").get<double>());
      EXPECT_EQ(layers[k].at("weight").get<double>(), want.at("weight").get<double>());
      EXPECT_EQ(layers[k].at("mode"), want.at("mode"));
      EXPECT_EQ(layers[k].at("mask"), want.at("mask_joint"));
    }

    const CaseErrors e = compare_case(j, c, data, nodes, diag);
    const double matrix_error = e.matrix, translation_error = e.translation, position_error = e.position;
    EXPECT_LE(e.normal, 1e-4);
    std::printf("[ layers ] %-28s 3x3 %.2e  translation %.2e  positions %.2e (relative)\n", name.c_str(), matrix_error,
                translation_error, position_error);
    EXPECT_LE(matrix_error, kMatrixLimit);
    EXPECT_LE(translation_error, kTranslationLimit);
    EXPECT_LE(position_error, kPositionLimit);
    worst_matrix = std::max(worst_matrix, matrix_error);
    worst_translation = std::max(worst_translation, translation_error);
    worst_position = std::max(worst_position, position_error);
  }
  std::printf("[ layers ] worst: 3x3 %.2e  translation %.2e  positions %.2e\n", worst_matrix, worst_translation,
              worst_position);
}

// A one-layer stack (weight 1, no mask) is --clip, bit for bit (SPEC 9): the same printed numbers.
TEST(LAYERS_ORACLE, OneLayerIsTheClipBitForBit) {
  for (const char* clip : {"0", "Walk", "Run"}) {
    for (const char* time : {"-0.2", "0.3", "0.77", "9"}) {
      SCOPED_TRACE(std::string(clip) + " " + time);
      const std::string tail = std::string(" --time ") + time + kBackend;
      const CliRun layered = run_vkskin("eval " + model("Fox.glb") + " --layer " + clip + tail);
      const CliRun single = run_vkskin("eval " + model("Fox.glb") + " --clip " + clip + tail);
      ASSERT_EQ(layered.status, 0) << layered.err;
      ASSERT_EQ(single.status, 0) << single.err;
      nlohmann::ordered_json a = nlohmann::ordered_json::parse(layered.out);
      nlohmann::ordered_json b = nlohmann::ordered_json::parse(single.out);
      EXPECT_EQ(a.at("nodes").dump(), b.at("nodes").dump());
      EXPECT_EQ(a.at("primitives").dump(), b.at("primitives").dump());
    }
  }
}

#ifdef VKSKIN_LAYERS_GPU
// The GPU backend against the CPU backend on a BVH (rest T(OFFSET), no mesh) and on Fox with
// DQS: world matrices within SPEC 6, the same "layers" echo.
TEST(LayersOracleGpu, GpuMatchesTheCpuBackend) {
  const std::vector<std::string> runs = {
      "eval " + model("test_mocapbank.bvh") + " --layer 0@1.5*0.4 --layer '0@0.2*0.5+additive' --time 0",
      "eval " + model("Fox.glb") + " --layer Walk@0.3*0.6~b_Spine01_02 --layer 'Run@0.5*0.5' --layer "
          "'Survey@1.1*0.8+additive~b_Neck_04' --time 0.3 --dqs"};
  for (const std::string& args : runs) {
    SCOPED_TRACE(args);
    const CliRun gpu = run_vkskin(args + " --backend gpu");
    const CliRun cpu = run_vkskin(args + " --backend cpu");
    ASSERT_EQ(gpu.status, 0) << gpu.err;
    ASSERT_EQ(cpu.status, 0) << cpu.err;
    const nlohmann::json g = nlohmann::json::parse(gpu.out), c = nlohmann::json::parse(cpu.out);
    EXPECT_EQ(g.at("layers"), c.at("layers"));
    EXPECT_EQ(g.at("backend"), "gpu");
    ASSERT_EQ(g.at("nodes").size(), c.at("nodes").size());
    double largest = 0.0, error = 0.0;
    for (size_t n = 0; n < c["nodes"].size(); ++n) {
      for (size_t k = 12; k < 15; ++k) largest = std::max(largest, std::abs(c["nodes"][n]["world"][k].get<double>()));
    }
    for (size_t n = 0; n < c["nodes"].size(); ++n) {
      for (size_t k = 0; k < 16; ++k) {
        error = std::max(error, std::abs(g["nodes"][n]["world"][k].get<double>() - c["nodes"][n]["world"][k].get<double>()));
      }
    }
    EXPECT_LE(error, 1e-5 * (1.0 + largest));
    EXPECT_GT(error, 0.0);  // float32 against double: equal bits would mean the GPU did not run
  }
}
#endif

}  // namespace
