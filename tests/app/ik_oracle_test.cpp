// SPDX-License-Identifier: MIT
// `vkskin eval --ik FILE.json` (SPEC 13) against the independent float64 results in data/oracle/ik
// (see data/oracle/README.md): node world matrices, skinned positions and `reached` of Fox.glb for
// 14 request files (15 requests). Built twice: IkOracle runs --backend cpu (no device, label cpu),
// IkOracleGpu (VKSKIN_IK_GPU) --backend gpu.
#include "oracle_data.hpp"

#include <cstdio>
#include <fstream>

using namespace vkskin::cli_test;

namespace {

#ifdef VKSKIN_IK_GPU
#define IK_ORACLE IkOracleGpu
constexpr const char* kBackend = " --backend gpu --validate";  // any validation message fails
// SPEC 6's scale for float32: 1e-5 for matrices, 2e-5 x model size for positions.
constexpr double kMatrixLimit = 1e-5;
constexpr double kTranslationLimit = 1e-5;
constexpr double kPositionLimit = 2e-5;
#else
#define IK_ORACLE IkOracle
constexpr const char* kBackend = " --backend cpu";
// About 10x the worst case this test measured over the 14 cases (docs/ik.md): 5.6e-8 (3x3),
// 1.9e-8 and 3.0e-8 x model size (translations, positions), the float32 rounding of the data.
constexpr double kMatrixLimit = 6e-7;
constexpr double kTranslationLimit = 2e-7;
constexpr double kPositionLimit = 3e-7;
#endif

TEST(IK_ORACLE, FoxRequestsMatchTheIndependentReference) {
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

#ifdef VKSKIN_IK_GPU
// conform --ik random (SPEC 13): random reachable and unreachable two_bone targets and aims on a
// glTF and a BVH, GPU within SPEC 6 of the CPU reference and the same `reached` everywhere.
TEST(IkOracleGpu, ConformIkRandom) {
  for (const char* args : {"Fox.glb --clip Walk --ik random --seed 3 --validate", "test_mocapbank.bvh --ik random --seed 4 --validate"}) {
    SCOPED_TRACE(args);
    const std::string text = args;
    const size_t space = text.find(' ');
    const CliRun run = run_vkskin("conform " + model(text.substr(0, space)) + text.substr(space));
    EXPECT_EQ(run.status, 0) << run.out << run.err;
    EXPECT_NE(run.out.find("reached differs in 0\n"), std::string::npos) << run.out;
    // Both kinds drawn, some two_bone reached and some not.
    unsigned long long requests = 0, two_bone = 0, aims = 0, reached = 0;
    const size_t line = run.out.find("ik: ");
    ASSERT_NE(line, std::string::npos) << run.out;
    ASSERT_EQ(std::sscanf(run.out.c_str() + line, "ik: %llu requests (%llu two_bone, %llu aim; %llu reached)", &requests,
                          &two_bone, &aims, &reached),
              4)
        << run.out;
    EXPECT_EQ(requests, two_bone + aims);
    EXPECT_GT(two_bone, 0u);
    EXPECT_GT(aims, 0u);
    EXPECT_GT(reached, 0u);
    EXPECT_LT(reached, requests);
  }
  // W1 (no file): seeds 6 and 26 drew targets 5.3 and 3.1 mm from the start of a 5 cm chain 1.6 m
  // out (2.45x and 1.65x SPEC 6, the float pose's limit); the generator now draws conditioned ones.
  for (const char* seed : {"6", "26"}) {
    const CliRun run = run_vkskin(std::string("conform --ik random --validate --seed ") + seed);
    EXPECT_EQ(run.status, 0) << seed << run.out << run.err;
  }
}

// The GPU reports a straight chain without mid_axis as the CPU does.
TEST(IkOracleGpu, StraightChainIsTheSameError) {
  const std::filesystem::path dir = scratch_dir();
  {
    std::ofstream(dir / "line.gltf") << R"({"asset": {"version": "2.0"}, "nodes": [
      {"name": "a", "children": [1]}, {"name": "b", "translation": [0, 1, 0], "children": [2]},
      {"name": "c", "translation": [0, 1, 0]}]})";
    std::ofstream(dir / "req.json") << R"({"ik": [{"type": "two_bone", "start": "a", "mid": "b", "end": "c", "target": [1, 1, 0]}]})";
  }
  for (const char* backend : {" --backend gpu --validate", " --backend cpu"}) {
    const CliRun run = run_vkskin("eval " + quote(dir / "line.gltf") + " --time 0 --ik " + quote(dir / "req.json") + backend);
    EXPECT_NE(run.status, 0);
    EXPECT_EQ(run.err, "error: req.json: ik request 0: mid_axis: omitted, and the chain is straight in this pose (no bend "
                       "to take the hinge from)\n");
  }
}
#endif

}  // namespace
