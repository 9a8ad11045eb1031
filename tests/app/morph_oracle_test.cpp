// SPDX-License-Identifier: MIT
// `vkskin eval` on morph-target files (SPEC 14) against the independent float64 results in
// data/oracle/morph (its README): AnimatedMorphCube (a LINEAR weights channel, 6 times) and
// MorphPrimitivesTest (two primitives, mesh weights, no animation). Node worlds, positions,
// normals and morph_weights, with the oracle's tolerances (SPEC 6). Built twice: MorphOracle runs
// --backend cpu (no device, label cpu), MorphOracleGpu (VKSKIN_MORPH_GPU) --backend gpu.
#include "oracle_data.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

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

// The skinned and morphed sample (data/models/CesiumManMorph.glb, tools/make_morph_character.py):
// its LINEAR weights channel at the walk's keys (t_i ~ (i + 1) / 24 s) holds
// f(t) = (0.5 - 0.5 cos p, 0.5 + 0.5 sin 2p, 0.4 (0.5 - 0.5 cos(p + 1)), 0.5 + 0.5 sin p), p = pi t;
// eval gives f before the first key (clamped), the mean of two keys' values halfway between
// them, and f at the last key (t = 2), within 1e-5 (the key times are float).
TEST(MORPH_ORACLE, SkinnedAndMorphedCharacterWeightsChannel) {
  const double pi = 3.14159265358979323846;
  const auto f = [&](double t) {
    const double p = pi * t;
    return std::vector<double>{0.5 - 0.5 * std::cos(p), 0.5 + 0.5 * std::sin(2.0 * p),
                               0.4 * (0.5 - 0.5 * std::cos(p + 1.0)), 0.5 + 0.5 * std::sin(p)};
  };
  struct Case {
    const char* time;
    std::vector<double> want;
  };
  const std::vector<double> a = f(11.0 / 24.0), b = f(12.0 / 24.0);
  const Case cases[] = {{"0", f(1.0 / 24.0)},
                        {"0.47916666666666669", {(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2, (a[3] + b[3]) / 2}},
                        {"2", f(2.0)}};
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string("t = ") + c.time);
    const CliRun run = run_vkskin("eval " + model("CesiumManMorph.glb") + kBackend + " --clip 0 --time " + c.time);
    ASSERT_EQ(run.status, 0) << run.err;
    const nlohmann::json j = nlohmann::json::parse(run.out);
    ASSERT_EQ(j.at("primitives").size(), 1u);
    const nlohmann::json& got = j["primitives"][0].at("morph_weights");
    ASSERT_EQ(got.size(), 4u);
    for (size_t k = 0; k < 4; ++k) EXPECT_NEAR(got[k].get<double>(), c.want[k], 1e-5) << "weight " << k;
  }
}

// Scenes morph (SPEC 14 with SPEC 9 / 10). AnimatedMorphCube agents standing before their start
// (speed 0, no idle: the clip alone at phase * duration) with phase = t_A / duration sample the
// clip at the oracle's t_A; agent 1 adds an additive layer of weight 0.5 at t_B against a reference
// at t_C, agent 2 a normal layer of weight 0.5 at t_B (joining the locomotion weight 1, then
// normalized). Expected weights from the oracle's cases alone: w_A, w_A + 0.5 (w_B - w_C),
// (w_A + 0.5 w_B) / 1.5; agent 0's vertices are the oracle's at t_A (its agent world is the
// identity). Agent 3 walks (its weights follow its phase); `cpu` is the other backend's run.
struct MorphScene {
  std::filesystem::path file;
  nlohmann::json manifest;
  std::vector<float> data;
};

constexpr double kCubeDuration = 4.199997425079346;  // Square's last key (float), the clip's duration
constexpr uint64_t kSceneFrame = 3;                    // t = 0.1 s at 30 fps

MorphScene write_morph_scene(bool walker) {
  MorphScene m;
  m.manifest = nlohmann::json::parse(read_text(oracle("morph/AnimatedMorphCube/manifest.json")));
  m.data = read_floats(oracle("morph/AnimatedMorphCube/data.bin"));
  const nlohmann::json& cases = m.manifest.at("cases");
  const double ta = cases[1].at("time"), tb = cases[2].at("time"), tc = cases[3].at("time");
  const std::filesystem::path dir = scratch_dir();
  std::filesystem::copy_file(std::string(VKSKIN_MODELS_DIR) + "/AnimatedMorphCube.glb", dir / "AnimatedMorphCube.glb");
  const double layer_speed = tb / (double(kSceneFrame) / 30.0);
  nlohmann::json standing = {{"character", "cube"}, {"start", 100.0}, {"phase", ta / kCubeDuration},
                             {"path", {{"type", "polyline"}, {"points", {{0, 0, 0}, {0, 0, 5}}}}},
                             {"speed", {{"cruise", 1.0}, {"ease_in", 0.5}, {"ease_out", 0.5}}}};
  nlohmann::json additive = standing, normal = standing;  // side by side for the pictures
  additive["path"]["points"] = {{3, 0, 0}, {3, 0, 5}};
  normal["path"]["points"] = {{-3, 0, 0}, {-3, 0, 5}};
  additive["layers"] = {{{"clip", "Square"}, {"weight", 0.5}, {"mode", "additive"}, {"speed", layer_speed},
                         {"reference", {{"clip", "Square"}, {"time", tc}}}}};
  normal["layers"] = {{{"clip", "Square"}, {"weight", 0.5}, {"speed", layer_speed}}};
  nlohmann::json agents = {standing, additive, normal};
  if (walker) {
    agents.push_back({{"character", "cube"}, {"start", 0.0}, {"phase", 0.3},
                      {"path", {{"type", "polyline"}, {"points", {{7, 0, 0}, {7, 0, 9}}}}},
                      {"speed", {{"cruise", 1.0}, {"ease_in", 0.05}, {"ease_out", 0.5}}}});
  }
  const nlohmann::json scene = {
      {"format", "vkskin-scene/1"}, {"fps", 30},
      {"characters", {{"cube", {{"model", "AnimatedMorphCube.glb"}, {"forward", {0, 0, 1}},
                                {"locomotion", {{{"clip", "Square"}, {"speed", 1.0}}}}}}}},
      {"agents", agents},
      {"camera", {{"eye", {0, 4, -10}}, {"target", {0, 0, 0}}, {"fov_y_deg", 50}}}};
  m.file = dir / "cube_scene.json";
  std::ofstream(m.file) << scene.dump();
  return m;
}

std::vector<double> oracle_weights(const nlohmann::json& manifest, size_t c) {
  return manifest.at("cases")[c].at("morph_weights")[0].get<std::vector<double>>();
}

TEST(MORPH_ORACLE, SceneAgentsMorphWithTheirLayerBlend) {
  const MorphScene m = write_morph_scene(true);
  const CliRun run = run_vkskin("eval " + quote(m.file) + kBackend + " --frame " + std::to_string(kSceneFrame));
  ASSERT_EQ(run.status, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  ASSERT_EQ(j.at("agents").size(), 4u);
  const std::vector<double> wa = oracle_weights(m.manifest, 1), wb = oracle_weights(m.manifest, 2),
                            wc = oracle_weights(m.manifest, 3);
  ASSERT_GT(wb[1], 0.5);  // the cases differ enough that a wrong blend shows
  for (size_t a = 0; a < 3; ++a) {
    const nlohmann::json& got = j["agents"][a]["primitives"][0].at("morph_weights");
    ASSERT_EQ(got.size(), 2u);
    for (size_t k = 0; k < 2; ++k) {
      const double want = a == 0 ? wa[k] : a == 1 ? wa[k] + 0.5 * (wb[k] - wc[k]) : (wa[k] + 0.5 * wb[k]) / 1.5;
      EXPECT_NEAR(got[k].get<double>(), want, 1e-5) << "agent " << a << " weight " << k;
    }
  }
  // Agent 0's vertices: the oracle's at t_A (positions SPEC 6, normals 1e-4).
  const nlohmann::json& prim = m.manifest.at("primitives")[0];
  const nlohmann::json& c1 = m.manifest.at("cases")[1];
  const size_t count = prim.at("vertex_count");
  const double diag = prim.at("size_bbox_diag");
  const float* pos = record(m.data, c1.at("positions")[0], count * 3);
  const float* nrm = record(m.data, c1.at("normals")[0], count * 3);
  const nlohmann::json& got = j["agents"][0]["primitives"][0];
  ASSERT_EQ(got.at("positions").size(), 3 * count);
  for (size_t v = 0; v < count; ++v) {
    for (size_t a = 0; a < 3; ++a) {
      EXPECT_LE(std::abs(got["positions"][3 * v + a].get<double>() - pos[3 * v + a]), 2e-5 * diag + 4e-7 * len(pos + 3 * v))
          << "vertex " << v;
      EXPECT_NEAR(got["normals"][3 * v + a].get<double>(), nrm[3 * v + a], 1e-4) << "vertex " << v;
    }
  }
  // The walker's weights are non-zero and differ from the standing agents' (its own phase).
  const nlohmann::json& walker = j["agents"][3]["primitives"][0].at("morph_weights");
  EXPECT_GT(std::abs(walker[0].get<double>()) + std::abs(walker[1].get<double>()), 0.05);
#ifdef VKSKIN_MORPH_GPU
  // GPU against the CPU reference: every agent's weights and vertices (SPEC 6).
  const CliRun cpu = run_vkskin("eval " + quote(m.file) + " --backend cpu --frame " + std::to_string(kSceneFrame));
  ASSERT_EQ(cpu.status, 0) << cpu.err;
  const nlohmann::json r = nlohmann::json::parse(cpu.out);
  for (size_t a = 0; a < 4; ++a) {
    const nlohmann::json& g = j["agents"][a]["primitives"][0];
    const nlohmann::json& c = r["agents"][a]["primitives"][0];
    for (size_t k = 0; k < 2; ++k) EXPECT_NEAR(g["morph_weights"][k].get<double>(), c["morph_weights"][k].get<double>(), 1e-6);
    ASSERT_EQ(g.at("positions").size(), c.at("positions").size());
    for (size_t i = 0; i < c["positions"].size(); ++i) {
      const size_t v = i - i % 3;
      const float p[3] = {c["positions"][v].get<float>(), c["positions"][v + 1].get<float>(), c["positions"][v + 2].get<float>()};
      EXPECT_LE(std::abs(g["positions"][i].get<double>() - c["positions"][i].get<double>()), 2e-5 * diag + 4e-7 * len(p))
          << "agent " << a << " " << i;
      EXPECT_NEAR(g["normals"][i].get<double>(), c["normals"][i].get<double>(), 1e-4) << "agent " << a << " " << i;
    }
  }
#endif
}

// A morph model without clips (MorphPrimitivesTest) cannot be a scene character: one error line.
TEST(MORPH_ORACLE, SceneOfAMorphModelWithoutClipsIsOneErrorLine) {
  const std::filesystem::path dir = scratch_dir();
  std::filesystem::copy_file(std::string(VKSKIN_MODELS_DIR) + "/MorphPrimitivesTest.glb", dir / "m.glb");
  const nlohmann::json scene = {
      {"format", "vkskin-scene/1"}, {"fps", 30},
      {"characters", {{"m", {{"model", "m.glb"}, {"locomotion", {{{"clip", 0}, {"speed", 1.0}}}}}}}},
      {"agents", {{{"character", "m"}, {"path", {{"type", "polyline"}, {"points", {{0, 0, 0}, {0, 0, 5}}}}},
                   {"speed", {{"cruise", 1.0}}}}}}};
  std::ofstream(dir / "s.json") << scene.dump();
  const CliRun bad = run_vkskin("eval " + quote(dir / "s.json") + kBackend + " --frame 0");
  EXPECT_NE(bad.status, 0);
  EXPECT_LT(bad.status, 128);
  const std::vector<std::string> lines = error_lines(bad.err);
  ASSERT_EQ(lines.size(), 1u) << bad.err;
  EXPECT_EQ(lines[0].rfind("error: ", 0), 0u) << lines[0];
  EXPECT_NE(lines[0].find("has no clips"), std::string::npos) << lines[0];
  EXPECT_TRUE(bad.out.empty());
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

// snapshot SCENE draws morphed agents: the three standing agents move nothing but their weights
// (agents 1 and 2 through their layers' times), so frames 3 and 40 differ by the morph alone.
TEST(MORPH_ORACLE, SceneSnapshotDrawsMorphedAgents) {
  const MorphScene m = write_morph_scene(false);
  std::string pictures[3];
  const char* frames[3] = {"3", "3", "40"};
  for (int k = 0; k < 3; ++k) {
    const std::filesystem::path png = m.file.parent_path() / ("scene" + std::to_string(k) + ".png");
    const CliRun run = run_vkskin("snapshot " + quote(m.file) + " --size 160x90 --validate --frame " + frames[k] +
                                  " --out " + quote(png));
    ASSERT_EQ(run.status, 0) << run.err;
    pictures[k] = read_text(png);
    ASSERT_GT(pictures[k].size(), 100u);
  }
  EXPECT_TRUE(pictures[0] == pictures[1]);
  EXPECT_TRUE(pictures[0] != pictures[2]);
}
#endif

}  // namespace
