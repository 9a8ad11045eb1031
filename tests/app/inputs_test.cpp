// SPDX-License-Identifier: MIT
// Every file a command reads is an input that --out may not replace (SPEC 8, docs/formats.md "Output
// files"): the models a scene loads, a .gltf's external buffers and images, the scene itself,
// however the path is spelled (../, ./, hard links). `--out -` is stdout for every command.
// (No device needed: each refusal comes before any evaluation.)
#include "cli.hpp"
#include "gltf_fixture.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

namespace vkskin::cli_test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// dir/scenes/one.json: one fox agent whose model is dir/models/Fox.glb.
fs::path write_scene(const fs::path& dir) {
  fs::create_directories(dir / "models");
  fs::create_directories(dir / "scenes");
  fs::copy_file(fs::path(VKSKIN_MODELS_DIR) / "Fox.glb", dir / "models" / "Fox.glb");
  const json scene = {
      {"format", "vkskin-scene/1"},
      {"fps", 30},
      {"characters", {{"fox", {{"model", "../models/Fox.glb"}, {"scale", 0.02}, {"locomotion", {{{"clip", "Walk"}, {"speed", 1.0}}}}}}}},
      {"agents", {{{"character", "fox"}, {"path", {{"type", "polyline"}, {"points", {{0, 0, 0}, {3, 0, 0}}}}}, {"speed", {{"cruise", 1.0}}}}}}};
  std::ofstream(dir / "scenes" / "one.json") << scene.dump(1);
  return dir / "scenes" / "one.json";
}

TEST(Inputs, OutRefusesEveryFileAModelReads) {
  const fs::path dir = scratch_dir();
  const fs::path gltf = write_external_gltf(dir);
  const std::string bin = read_text(dir / "m" / "ext.bin");
  ASSERT_EQ(run_vkskin("eval " + quote(gltf) + " --time 0.5 --backend cpu").status, 0);
  for (const char* out : {"m/ext.bin", "m/ext1.bin", "m/./ext.bin", "m/../m/ext.bin", "m/tex.png"}) {
    SCOPED_TRACE(out);
    expect_one_error(run_vkskin("eval " + quote(gltf) + " --time 0.5 --backend cpu --out " + quote(dir / out)),
                     "is the input file");
    expect_one_error(run_vkskin("crowd " + quote(gltf) + " --instances 1 --frames 1 --backend cpu --out " + quote(dir / out)),
                     "is the input file");
  }
  EXPECT_EQ(read_text(dir / "m" / "ext.bin"), bin);
  EXPECT_EQ(read_text(dir / "m" / "tex.png"), "not really a png");
  // A hard link to a buffer is the same file.
  fs::create_hard_link(dir / "m" / "ext.bin", dir / "hard.bin");
  expect_one_error(run_vkskin("eval " + quote(gltf) + " --time 0 --backend cpu --out " + quote(dir / "hard.bin")),
                   "is the input file");
  EXPECT_EQ(read_text(dir / "m" / "ext.bin"), bin);
}

TEST(Inputs, OutRefusesTheModelsAndFileOfAScene) {
  const fs::path dir = scratch_dir();
  const fs::path scene = write_scene(dir);
  const std::string fox = read_text(dir / "models" / "Fox.glb");
  const std::string text = read_text(scene);
  for (const std::string out : {"models/Fox.glb", "scenes/../models/./Fox.glb", "scenes/one.json"}) {
    SCOPED_TRACE(out);
    const std::string o = " --out " + quote(dir / out);
    expect_one_error(run_vkskin("eval " + quote(scene) + " --frame 3 --backend cpu" + o), "is the input file");
    expect_one_error(run_vkskin("scene " + quote(scene) + " --frames 2 --backend cpu --check 0" + o), "is the input file");
    expect_one_error(run_vkskin("bake " + quote(scene) + " --frames 0:2" + o), "is the input file");
    expect_one_error(run_vkskin("snapshot " + quote(scene) + " --frame 3 --size 8x8" + o), "is the input file");
  }
  EXPECT_EQ(read_text(dir / "models" / "Fox.glb"), fox);
  EXPECT_EQ(read_text(scene), text);
}

TEST(Inputs, OutDashIsStdout) {
  const fs::path dir = scratch_dir();
  const fs::path scene = write_scene(dir);
  const fs::path baked = dir / "b.glb";
  ASSERT_EQ(run_vkskin("bake " + quote(scene) + " --frames 0:3 --out " + quote(baked)).status, 0);
  const CliRun bake = run_vkskin("bake " + quote(scene) + " --frames 0:3 --out -");
  ASSERT_EQ(bake.status, 0) << bake.err;
  EXPECT_EQ(bake.out, read_text(baked));
  const CliRun merge = run_vkskin("merge " + quote(baked) + " --out -");
  ASSERT_EQ(merge.status, 0) << merge.err;
  EXPECT_EQ(merge.out, read_text(baked));
  const CliRun to_file = run_vkskin("eval " + quote(scene) + " --frame 1 --backend cpu --out " + quote(dir / "e.json"));
  ASSERT_EQ(to_file.status, 0) << to_file.err;
  const CliRun eval = run_vkskin("eval " + quote(scene) + " --frame 1 --backend cpu --out -");
  ASSERT_EQ(eval.status, 0) << eval.err;
  EXPECT_EQ(eval.out, read_text(dir / "e.json"));
  // No file named "-" anywhere.
  EXPECT_FALSE(fs::exists("-"));
  EXPECT_FALSE(fs::exists(dir / "-"));
}


// SPEC 3 (issue 20, class 8): weights summing to 0.9992 (inside the old 1e-3 slack, so they were
// kept) pulled every vertex (1 - 0.9992) x its distance from the origin: 0.8 m for a character 1 km
// out, while the baked file (weights renormalized for the validator) stayed put. Now the importer
// normalizes every vertex, so `eval SCENE` and eval of the baked file agree within SPEC 6 with its
// 4e-7 |p| term.
TEST(Inputs, WeightsOffOneAgreeBakedAndEvaluatedOneKilometreOut) {
  const fs::path dir = scratch_dir();
  const fs::path gltf = write_external_gltf(dir);
  scale_weights(gltf, 0.9992f);
  const json scene_json = {
      {"format", "vkskin-scene/1"},
      {"fps", 30},
      {"characters", {{"skin", {{"model", "m/ext.gltf"}, {"locomotion", {{{"clip", 0}, {"speed", 1.0}}}}}}}},
      {"agents", {{{"character", "skin"}, {"path", {{"type", "polyline"}, {"points", {{1000, 0, 0}, {1000, 0, 5}}}}},
                   {"speed", {{"cruise", 1.0}}}}}}};
  const fs::path scene = dir / "far.json";
  std::ofstream(scene) << scene_json.dump();
  const CliRun warn = run_vkskin("info " + quote(gltf));
  ASSERT_EQ(warn.status, 0) << warn.err;
  EXPECT_EQ(warn.err, "");  // 1e-3 off: normalized without a warning
  const CliRun evaluated = run_vkskin("eval " + quote(scene) + " --frame 2 --backend cpu");
  ASSERT_EQ(evaluated.status, 0) << evaluated.err;
  ASSERT_EQ(run_vkskin("bake " + quote(scene) + " --frames 0:3 --out " + quote(dir / "far.glb")).status, 0);
  const CliRun baked = run_vkskin("eval " + quote(dir / "far.glb") + " --time 0.0666666666666666657 --backend cpu");
  ASSERT_EQ(baked.status, 0) << baked.err;
  const json e = json::parse(evaluated.out)["agents"][0]["primitives"][0]["positions"];
  const json b = json::parse(baked.out)["primitives"][0]["positions"];
  ASSERT_EQ(e.size(), 30u);
  ASSERT_EQ(b.size(), e.size());
  double worst = 0.0, worst_allowed = 0.0;
  for (size_t v = 0; v < e.size(); v += 3) {
    const double px = e[v].get<double>(), py = e[v + 1].get<double>(), pz = e[v + 2].get<double>();
    EXPECT_GT(px, 999.0);
    double err = 0.0;
    for (size_t c = 0; c < 3; ++c) err = std::max(err, std::abs(e[v + c].get<double>() - b[v + c].get<double>()));
    // SPEC 6: 2e-5 x the bind-pose diagonal (SimpleSkin: 1 x 2 m) + 4e-7 |p|.
    const double allowed = 2e-5 * std::sqrt(5.0) + 4e-7 * std::sqrt(px * px + py * py + pz * pz);
    worst = std::max(worst, err / allowed);
    worst_allowed = allowed;
  }
  EXPECT_LE(worst, 1.0) << "worst error " << worst * worst_allowed << " m";
}

}  // namespace
}  // namespace vkskin::cli_test
