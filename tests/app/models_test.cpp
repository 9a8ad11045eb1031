// SPDX-License-Identifier: MIT
// Every sample model and BVH file goes through info, eval on both backends and conform.
#include "cli.hpp"

#include <cmath>

using namespace vkskin::cli_test;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> sample_files() {
  std::vector<std::string> files;
  for (const fs::directory_entry& e : fs::directory_iterator(VKSKIN_MODELS_DIR)) {
    const std::string ext = e.path().extension().string();
    if (ext == ".glb" || ext == ".gltf" || ext == ".bvh") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  // BrainStem may not be copied into the project (Poser EULA): used from ../shared when present.
  files.push_back(std::string(VKSKIN_SHARED_MODELS_DIR) + "/BrainStem.glb");
  return files;
}

class EveryModel : public testing::TestWithParam<std::string> {};

TEST_P(EveryModel, InfoEvalOnBothBackendsAndConform) {
  const std::string path = GetParam();
  if (!fs::exists(path)) GTEST_SKIP() << path << " is absent (not redistributable; read from ../shared)";
  const std::string quoted = "'" + path + "'";
  const CliRun info = run_vkskin("info " + quoted);
  ASSERT_EQ(info.status, 0) << info.err;
  EXPECT_NE(info.out.find("hierarchy: "), std::string::npos);

  const CliRun cpu = run_vkskin("eval " + quoted + " --time 0.37 --backend cpu");
  const CliRun gpu = run_vkskin("eval " + quoted + " --time 0.37 --backend gpu --validate");
  ASSERT_EQ(cpu.status, 0) << cpu.err;
  ASSERT_EQ(gpu.status, 0) << gpu.err;
  const nlohmann::json c = nlohmann::json::parse(cpu.out), g = nlohmann::json::parse(gpu.out);
  ASSERT_EQ(c["nodes"].size(), g["nodes"].size());
  ASSERT_GT(c["nodes"].size(), 0u);
  ASSERT_EQ(c["primitives"].size(), g["primitives"].size());
  EXPECT_EQ(c["backend"], "cpu");
  EXPECT_EQ(g["backend"], "gpu");
  double largest_translation = 0.0, node_error = 0.0;
  for (size_t n = 0; n < c["nodes"].size(); ++n) {
    for (size_t e = 0; e < 16; ++e) {
      const double a = c["nodes"][n]["world"][e], b = g["nodes"][n]["world"][e];
      if (e >= 12 && e < 15) largest_translation = std::max(largest_translation, std::abs(a));
      node_error = std::max(node_error, std::abs(a - b));
    }
  }
  EXPECT_LE(node_error, 1e-5 * (1.0 + largest_translation));  // SPEC section 6
  // Both backends print the same effective morph weights (SPEC 14; [] without targets).
  for (size_t p = 0; p < c["primitives"].size(); ++p) EXPECT_EQ(c["primitives"][p]["morph_weights"], g["primitives"][p]["morph_weights"]);

  const CliRun conform = run_vkskin("conform " + quoted + " --validate");
  EXPECT_EQ(conform.status, 0) << conform.out << conform.err;
  EXPECT_NE(conform.out.find("result: PASS"), std::string::npos) << conform.out;
}

INSTANTIATE_TEST_SUITE_P(Samples, EveryModel, testing::ValuesIn(sample_files()), [](const auto& info) {
  std::string name = fs::path(info.param).filename().string();
  for (char& ch : name) {
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  }
  return name;
});

}  // namespace
