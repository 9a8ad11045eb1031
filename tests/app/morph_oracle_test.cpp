// SPDX-License-Identifier: MIT
// `vkskin eval` on morph-target files (SPEC 14) against the independent float64 results in
// data/oracle/morph (its README): AnimatedMorphCube (a LINEAR weights channel, 6 times) and
// MorphPrimitivesTest (two primitives, mesh weights, no animation). Node worlds, positions,
// normals and morph_weights, with the oracle's tolerances (SPEC 6). Built twice: MorphOracle runs
// --backend cpu (no device, label cpu), MorphOracleGpu (VKSKIN_MORPH_GPU) --backend gpu.
#include "oracle_data.hpp"

#include <cmath>
#include <cstdio>

using namespace vkskin::cli_test;

namespace {

#ifdef VKSKIN_MORPH_GPU
#define MORPH_ORACLE MorphOracleGpu
constexpr const char* kBackend = " --backend gpu --validate";
#else
#define MORPH_ORACLE MorphOracle
constexpr const char* kBackend = " --backend cpu";
#endif

double len(const float* p) { return std::sqrt(double(p[0]) * p[0] + double(p[1]) * p[1] + double(p[2]) * p[2]); }

void check_model(const std::string& name, size_t expected_cases) {
  const nlohmann::json manifest = nlohmann::json::parse(read_text(oracle("morph/" + name + "/manifest.json")));
  const std::vector<float> data = read_floats(oracle("morph/" + name + "/data.bin"));
  const size_t nodes = manifest.at("node_count");
  const nlohmann::json& prims = manifest.at("primitives");
  ASSERT_EQ(manifest.at("cases").size(), expected_cases);
  for (const nlohmann::json& c : manifest.at("cases")) {
    char time[64];
    std::snprintf(time, sizeof time, "%.17g", c.at("time").get<double>());
    SCOPED_TRACE(name + " t=" + time);
    std::string args = "eval " + model(name + ".glb") + kBackend + " --time " + time;
    if (!c.at("animation").is_null()) args += " --clip " + std::to_string(c.at("animation").get<int>());
    const CliRun run = run_vkskin(args);
    ASSERT_EQ(run.status, 0) << run.err;
    const nlohmann::json j = nlohmann::json::parse(run.out);

    ASSERT_EQ(j.at("nodes").size(), nodes);
    const float* world = record(data, c.at("node_world"), nodes * 16);
    const double node_limit = 1e-5 * (1.0 + c.at("largest_translation").get<double>());
    for (size_t n = 0; n < nodes; ++n) {
      for (size_t e = 0; e < 16; ++e) {
        EXPECT_NEAR(j["nodes"][n]["world"][e].get<double>(), world[n * 16 + e], node_limit) << "node " << n << " element " << e;
      }
    }

    ASSERT_EQ(j.at("primitives").size(), prims.size());
    for (size_t p = 0; p < prims.size(); ++p) {
      const nlohmann::json& got = j["primitives"][p];
      const nlohmann::json& want = prims[p];
      EXPECT_EQ(got.at("node"), want.at("node"));
      EXPECT_EQ(got.at("mesh"), want.at("mesh"));
      EXPECT_EQ(got.at("primitive"), want.at("primitive"));
      EXPECT_EQ(got.at("skin"), want.at("skin"));  // null: morph-only
      const size_t count = want.at("vertex_count");
      ASSERT_EQ(got.at("vertex_count").get<size_t>(), count);
      const nlohmann::json& weights = c.at("morph_weights")[p];
      ASSERT_EQ(got.at("morph_weights").size(), weights.size());
      for (size_t k = 0; k < weights.size(); ++k) {
        EXPECT_NEAR(got["morph_weights"][k].get<double>(), weights[k].get<double>(), 1e-5) << "weight " << k;
      }
      const double diag = want.at("size_bbox_diag");
      const float* pos = record(data, c.at("positions")[p], count * 3);
      const float* nrm = record(data, c.at("normals")[p], count * 3);
      double worst = 0.0;
      for (size_t v = 0; v < count; ++v) {
        const double limit = 2e-5 * diag + 4e-7 * len(pos + 3 * v);
        for (size_t a = 0; a < 3; ++a) {
          const double e = std::abs(got["positions"][3 * v + a].get<double>() - pos[3 * v + a]);
          EXPECT_LE(e, limit) << "primitive " << p << " vertex " << v;  // fails on NaN too
          worst = std::max(worst, e / diag);
          EXPECT_NEAR(got["normals"][3 * v + a].get<double>(), nrm[3 * v + a], 1e-4) << "primitive " << p << " vertex " << v;
        }
      }
      std::printf("%s t=%s primitive %zu: worst position error %.3g x size\n", name.c_str(), time, p, worst);
    }
  }
}

TEST(MORPH_ORACLE, AnimatedMorphCubeWeightsChannel) { check_model("AnimatedMorphCube", 6); }

TEST(MORPH_ORACLE, MorphPrimitivesTestMeshWeights) { check_model("MorphPrimitivesTest", 1); }

// eval --layer (SPEC 14 with SPEC 9): weights blend like translations. A normal layer of weight
// 0.5 at t = 0.5 (the defaults, 0, fill the rest) plus an additive layer of weight 0.25 at t = 3
// against the clip's first key: w = 0.5 w(0.5) + 0.25 (w(3) - w(first)), the single-clip weights
// from eval itself; both backends' positions within SPEC 6 of each other.
TEST(MORPH_ORACLE, LayeredWeightsBlendLikeTranslations) {
  const auto eval = [](const std::string& args) {
    const CliRun run = run_vkskin("eval " + model("AnimatedMorphCube.glb") + kBackend + " " + args);
    EXPECT_EQ(run.status, 0) << run.err;
    return nlohmann::json::parse(run.out.empty() ? "{}" : run.out);
  };
  const auto weights = [](const nlohmann::json& j) { return j.at("primitives")[0].at("morph_weights"); };
  const nlohmann::json w05 = weights(eval("--time 0.5")), w3 = weights(eval("--time 3")), w0 = weights(eval("--time -1"));
  const nlohmann::json layered = eval("--time 0 --layer '0@0.5*0.5' --layer '0@3*0.25+additive'");
  const nlohmann::json got = weights(layered);
  ASSERT_EQ(got.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    const double want = 0.5 * w05[k].get<double>() + 0.25 * (w3[k].get<double>() - w0[k].get<double>());
    EXPECT_NEAR(got[k].get<double>(), want, 1e-6) << "weight " << k;
  }
  EXPECT_GT(got[0].get<double>(), 0.1);
  const CliRun cpu = run_vkskin("eval " + model("AnimatedMorphCube.glb") +
                                " --backend cpu --time 0 --layer '0@0.5*0.5' --layer '0@3*0.25+additive'");
  ASSERT_EQ(cpu.status, 0) << cpu.err;
  const nlohmann::json reference = nlohmann::json::parse(cpu.out);
  const nlohmann::json& a = reference["primitives"][0]["positions"];
  const nlohmann::json& b = layered["primitives"][0]["positions"];
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i].get<double>(), b[i].get<double>(), 1e-5) << i;
}

#ifdef VKSKIN_MORPH_GPU
// snapshot draws the morphed mesh: AnimatedMorphCube animates its weights only (no node moves),
// so its pictures at t = 0 (weights 0) and t = 2 (0.81, 0.19) differ by the morph alone; two
// pictures at t = 0 are the same bytes.
TEST(MORPH_ORACLE, SnapshotDrawsTheMorphedMesh) {
  const std::filesystem::path dir = scratch_dir();
  std::string pictures[3];
  const char* times[3] = {"0", "0", "2"};
  for (int k = 0; k < 3; ++k) {
    const std::filesystem::path png = dir / ("cube" + std::to_string(k) + ".png");
    const CliRun run = run_vkskin("snapshot " + model("AnimatedMorphCube.glb") + " --size 160x90 --validate --time " +
                                  times[k] + " --out " + quote(png));
    ASSERT_EQ(run.status, 0) << run.err;
    pictures[k] = read_text(png);
    ASSERT_GT(pictures[k].size(), 100u);
  }
  EXPECT_EQ(pictures[0], pictures[1]);
  EXPECT_NE(pictures[0], pictures[2]);
}
#endif

}  // namespace
