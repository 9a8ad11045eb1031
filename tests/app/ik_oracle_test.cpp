// SPDX-License-Identifier: MIT
// `vkskin eval --ik FILE.json` (SPEC 13) against the independent float64 results in data/oracle/ik
// (see data/oracle/README.md): node world matrices, skinned positions and `reached` of Fox.glb for
// 14 request files (15 requests), on --backend cpu (no device, label cpu).
#include "oracle_data.hpp"

#include <cstdio>

using namespace vkskin::cli_test;

namespace {

constexpr const char* kBackend = " --backend cpu";
// About 10x the worst case this test measured over the 14 cases (docs/ik.md): 5.6e-8 (3x3),
// 1.9e-8 and 3.0e-8 x model size (translations, positions), the float32 rounding of the data.
constexpr double kMatrixLimit = 6e-7;
constexpr double kTranslationLimit = 2e-7;
constexpr double kPositionLimit = 3e-7;

TEST(IkOracle, FoxRequestsMatchTheIndependentReference) {
  const nlohmann::json manifest = nlohmann::json::parse(read_text(oracle("ik/Fox/manifest.json")));
  const std::vector<float> data = read_floats(oracle("ik/Fox/data.bin"));
  const size_t nodes = manifest.at("node_count");
  const double diag = manifest.at("size_bbox_diag");
  ASSERT_EQ(manifest.at("cases").size(), 14u);
  CaseErrors worst;
  for (const nlohmann::json& c : manifest.at("cases")) {
    const std::string name = c.at("name");
    SCOPED_TRACE(name);
    std::string args = "eval " + model("Fox.glb") + kBackend;
    for (const nlohmann::json& a : c.at("args")) {
      const std::string text = a.get<std::string>();
      args += ' ';
      args += quote(text.rfind("requests/", 0) == 0 ? oracle("ik/" + text) : std::filesystem::path(text));
    }
    const CliRun run = run_vkskin(args);
    ASSERT_EQ(run.status, 0) << run.err;
    const nlohmann::json j = nlohmann::json::parse(run.out);
    EXPECT_EQ(j.at("clip"), c.at("clip"));
    ASSERT_EQ(j.at("ik").size(), c.at("reached").size());
    for (size_t k = 0; k < j["ik"].size(); ++k) EXPECT_EQ(j["ik"][k].at("reached"), c["reached"][k]) << "request " << k;
    const CaseErrors e = compare_case(j, c, data, nodes, diag);
    std::printf("[ ik ] %-34s 3x3 %.2e  translation %.2e  positions %.2e (relative)\n", name.c_str(), e.matrix,
                e.translation, e.position);
    EXPECT_LE(e.matrix, kMatrixLimit);
    EXPECT_LE(e.translation, kTranslationLimit);
    EXPECT_LE(e.position, kPositionLimit);
    worst.matrix = std::max(worst.matrix, e.matrix);
    worst.translation = std::max(worst.translation, e.translation);
    worst.position = std::max(worst.position, e.position);
  }
  std::printf("[ ik ] worst: 3x3 %.2e  translation %.2e  positions %.2e\n", worst.matrix, worst.translation,
              worst.position);
}

}  // namespace
