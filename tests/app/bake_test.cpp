// SPDX-License-Identifier: MIT
// `vkskin bake` (SPEC 11) end to end: a baked scene read back by `vkskin eval FILE.glb --time k /
// fps` gives, for every agent, the scene library's double reference of frame k (node worlds =
// agent world x joint worlds, skinned positions) within SPEC 6; the Khronos validator finds no
// error; shards for N = 1, 2, 3, 7 over 5 agents merge into the unsharded bytes; bad --shard /
// --frames are one error line and leave no file.
#include "cli.hpp"

#include "vkskin/io/asset.hpp"
#include "vkskin/model/mesh.hpp"
#include "vkskin/scene/foot_lock.hpp"
#include "vkskin/scene/evaluate.hpp"
#include "vkskin/scene/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

namespace vkskin::cli_test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// data/scenes/fox_paths.json (4 hand-made agents: every path type, stop / loop / pingpong, an
// additive layer) plus a crowd of 1: 5 agents, a count no N of 2, 3 or 7 divides.
fs::path write_test_scene(const fs::path& dir) {
  json scene = json::parse(read_text(fs::path(VKSKIN_SCENES_DIR) / "fox_paths.json"));
  const fs::path fox = fs::path(VKSKIN_MODELS_DIR) / "Fox.glb";
  scene["characters"]["fox"]["model"] = fs::relative(fox, dir).string();
  scene["crowd"] = {{"character", "fox"}, {"count", 1},          {"seed", 11},
                    {"area", {8, 8}},      {"path_points", 4}, {"cruise", {1.0, 3.0}}};
  const fs::path path = dir / "five.json";
  std::ofstream(path) << scene.dump(1);
  return path;
}

std::string time_text(double t) {
  char s[40];
  std::snprintf(s, sizeof s, "%.17g", t);
  return s;
}

double largest_translation(const std::vector<glm::dmat4>& worlds) {
  double m = 0.0;
  for (const glm::dmat4& w : worlds) m = std::max({m, std::abs(w[3][0]), std::abs(w[3][1]), std::abs(w[3][2])});
  return m;
}

TEST(Bake, EvalOfTheBakedFileEqualsTheSceneReference) {
  const fs::path dir = scratch_dir();
  const fs::path scene_path = write_test_scene(dir);
  const fs::path baked = dir / "baked.glb";
  // Frames 5..16: key times are absolute, and every agent's phase is replayed to frame 5.
  const CliRun bake = run_vkskin("bake " + quote(scene_path) + " --frames 5:17 --out " + quote(baked));
  ASSERT_EQ(bake.status, 0) << bake.err;

  const scene::Scene scene = scene::load_scene(scene_path);
  ASSERT_EQ(scene.agents.size(), 5u);
  const io::Asset& fox = scene.models[0];
  const size_t nodes_per_agent = 1 + fox.node_count();
  const double scale = scene.characters[0].scale;
  double worst_node = 0.0, worst_position = 0.0;
  for (uint64_t k : {5u, 6u, 11u, 16u}) {
    const CliRun eval =
        run_vkskin("eval " + quote(baked) + " --backend cpu --time " + time_text(double(k) / scene.fps));
    ASSERT_EQ(eval.status, 0) << eval.err;
    const json got = json::parse(eval.out);
    ASSERT_EQ(got["nodes"].size(), scene.agents.size() * nodes_per_agent);
    ASSERT_EQ(got["primitives"].size(), scene.agents.size() * fox.primitives.size());
    for (size_t a = 0; a < scene.agents.size(); ++a) {
      SCOPED_TRACE("agent " + std::to_string(a) + ", frame " + std::to_string(k));
      const scene::AgentFrame frame = scene::agent_frame(scene, a, k, scene::agent_phase_at(scene, a, k));
      std::vector<scene::FootLockState> locks = scene::foot_locks_before(scene, a, k);  // SPEC 13's locks are baked
      const scene::AgentPose pose = scene::evaluate_agent_pose_ik(scene, frame, locks, true);
      const double node_tol = 1e-5 * (1.0 + largest_translation(pose.node_world));
      // The agent node carries the agent's world; its copy of node n follows at 1 + joint(n).
      auto node_error = [&](size_t baked_node, const glm::dmat4& expected) {
        const json& w = got["nodes"][baked_node]["world"];
        double e = 0.0;
        for (int c = 0; c < 4; ++c) {
          for (int r = 0; r < 4; ++r) e = std::max(e, std::abs(w[size_t(4 * c + r)].get<double>() - expected[c][r]));
        }
        return e;
      };
      const size_t first = a * nodes_per_agent;
      double e = node_error(first, frame.world);
      for (size_t n = 0; n < fox.node_count(); ++n) {
        e = std::max(e, node_error(first + 1 + size_t(fox.joint_of_node[n]), pose.node_world[n]));
      }
      EXPECT_LE(e, node_tol);
      worst_node = std::max(worst_node, e / node_tol);
      for (size_t p = 0; p < fox.primitives.size(); ++p) {
        const json& positions = got["primitives"][a * fox.primitives.size() + p]["positions"];
        const auto& expected = pose.primitives[p].positions;
        ASSERT_EQ(positions.size(), 3 * expected.size());
        const double tol = 2e-5 * bbox_diagonal(fox.meshes[fox.primitives[p].mesh]) * scale;
        double pe = 0.0;
        for (size_t v = 0; v < expected.size(); ++v) {
          for (int c = 0; c < 3; ++c) pe = std::max(pe, std::abs(positions[3 * v + size_t(c)].get<double>() - expected[v][c]));
        }
        EXPECT_LE(pe, tol);
        worst_position = std::max(worst_position, pe / tol);
      }
    }
  }
  std::printf("bake round trip: worst node error %.3g, position error %.3g of the SPEC 6 tolerance\n", worst_node,
              worst_position);
}

// SPEC 14 in bake: a skinned and morphed character (CesiumManMorph: 4 targets, a weights channel)
// bakes its agents' weights as `weights` channels (and the mesh's defaults); vkskin's own importer
// reads the file back, and its weights and vertices at frames 2, 5 and 8 are the scene
// reference's (the walker's weights follow its phase, the other agent's an additive layer too);
// the file has no validator error and two shards merge into its bytes.
fs::path write_morph_scene(const fs::path& dir) {
  const json scene = {
      {"format", "vkskin-scene/1"}, {"fps", 30},
      {"characters", {{"man", {{"model", fs::relative(fs::path(VKSKIN_MODELS_DIR) / "CesiumManMorph.glb", dir).string()},
                               {"forward", {0, 0, 1}}, {"locomotion", {{{"clip", 0}, {"speed", 1.2}}}}}}}},
      {"agents", {{{"character", "man"}, {"phase", 0.2},
                   {"path", {{"type", "polyline"}, {"points", {{0, 0, 0}, {0, 0, 6}}}}},
                   {"speed", {{"cruise", 1.2}, {"ease_in", 0.1}, {"ease_out", 0.5}}}},
                  {{"character", "man"}, {"phase", 0.7}, {"start", 0.1},
                   {"path", {{"type", "polyline"}, {"points", {{2, 0, 0}, {2, 0, 6}}}}},
                   {"speed", {{"cruise", 0.6}, {"ease_in", 0.2}, {"ease_out", 0.5}}},
                   {"layers", {{{"clip", 0}, {"weight", 0.5}, {"mode", "additive"}, {"speed", 1.5}, {"wrap", "loop"}}}}}}}};
  const fs::path path = dir / "morph.json";
  std::ofstream(path) << scene.dump(1);
  return path;
}

TEST(Bake, MorphWeightsAreBakedAsWeightsChannels) {
  const fs::path dir = scratch_dir();
  const fs::path scene_path = write_morph_scene(dir);
  const fs::path baked = dir / "baked.glb";
  const CliRun bake = run_vkskin("bake " + quote(scene_path) + " --frames 2:9 --out " + quote(baked));
  ASSERT_EQ(bake.status, 0) << bake.err;
  const scene::Scene scene = scene::load_scene(scene_path);
  const io::Asset& man = scene.models[0];
  ASSERT_EQ(man.primitives.size(), 1u);
  ASSERT_EQ(man.meshes[0].morph_targets.size(), 4u);
  // The file itself: vkskin's importer finds the targets, the defaults and a weights channel.
  const io::Asset reread = io::load_model(baked);
  ASSERT_EQ(reread.primitives.size(), 2u);
  for (const SkinnedMesh& m : reread.meshes) {
    EXPECT_EQ(m.morph_targets.size(), 4u);
    EXPECT_GE(m.morph_joint, 0);
  }
  double worst_weight = 0.0, worst_position = 0.0;
  for (uint64_t k : {2u, 5u, 8u}) {
    const CliRun eval = run_vkskin("eval " + quote(baked) + " --backend cpu --clip 0 --time " + time_text(double(k) / scene.fps));
    ASSERT_EQ(eval.status, 0) << eval.err;
    const json got = json::parse(eval.out);
    ASSERT_EQ(got["primitives"].size(), 2u);
    for (size_t a = 0; a < 2; ++a) {
      SCOPED_TRACE("agent " + std::to_string(a) + ", frame " + std::to_string(k));
      const scene::AgentFrame frame = scene::agent_frame(scene, a, k, scene::agent_phase_at(scene, a, k));
      const scene::AgentPose pose = scene::evaluate_agent_pose(scene, frame, true);
      const std::vector<double>& want = pose.morph_weights.at(0);
      const json& weights = got["primitives"][a]["morph_weights"];
      ASSERT_EQ(weights.size(), want.size());
      for (size_t t = 0; t < want.size(); ++t) {
        const double e = std::abs(weights[t].get<double>() - want[t]);  // float rounding once
        EXPECT_LE(e, 1e-6) << "weight " << t;
        worst_weight = std::max(worst_weight, e);
      }
      const json& positions = got["primitives"][a]["positions"];
      const auto& expected = pose.primitives[0].positions;
      ASSERT_EQ(positions.size(), 3 * expected.size());
      const double tol = 2e-5 * bbox_diagonal(man.meshes[0]);
      for (size_t v = 0; v < expected.size(); ++v) {
        for (int c = 0; c < 3; ++c) {
          const double e = std::abs(positions[3 * v + size_t(c)].get<double>() - expected[v][c]);
          EXPECT_LE(e, tol + 4e-7 * glm::length(expected[v])) << "vertex " << v;
          worst_position = std::max(worst_position, e / tol);
        }
      }
    }
    // The frames differ in their weights (a test of frames that all had the defaults would pass).
    if (k == 8u) {
      const scene::AgentFrame f2 = scene::agent_frame(scene, 0, 2, scene::agent_phase_at(scene, 0, 2));
      const scene::AgentFrame f8 = scene::agent_frame(scene, 0, 8, scene::agent_phase_at(scene, 0, 8));
      EXPECT_NE(scene::evaluate_agent_pose(scene, f2, true).morph_weights[0],
                scene::evaluate_agent_pose(scene, f8, true).morph_weights[0]);
    }
  }
  std::printf("morph bake round trip: worst weight error %.3g, position error %.3g of the SPEC 6 tolerance\n",
              worst_weight, worst_position);
  // Shards merge into the same bytes.
  std::string shards;
  for (int i = 1; i >= 0; --i) {
    const fs::path shard = dir / ("shard_" + std::to_string(i) + ".glb");
    ASSERT_EQ(run_vkskin("bake " + quote(scene_path) + " --frames 2:9 --shard " + std::to_string(i) + "/2 --out " + quote(shard)).status, 0);
    shards += ' ';
    shards += quote(shard);
  }
  const CliRun merge = run_vkskin("merge" + shards + " --out " + quote(dir / "merged.glb"));
  ASSERT_EQ(merge.status, 0) << merge.err;
  EXPECT_TRUE(read_text(dir / "merged.glb") == read_text(baked));
  if (fs::exists(VKSKIN_TOOLS_DIR "/node_modules/gltf-validator/package.json")) {
    const int raw = std::system(("node '" VKSKIN_TOOLS_DIR "/validate_gltf.mjs' " + quote(baked) + " > /dev/null").c_str());
    EXPECT_EQ(WIFEXITED(raw) ? WEXITSTATUS(raw) : 128, 0);
  }
}

TEST(Bake, ShardsMergeIntoTheUnshardedBytes) {
  const fs::path dir = scratch_dir();
  const fs::path scene_path = write_test_scene(dir);
  const fs::path whole = dir / "whole.glb";
  ASSERT_EQ(run_vkskin("bake " + quote(scene_path) + " --frames 0:8 --out " + quote(whole)).status, 0);
  const std::string expected = read_text(whole);
  ASSERT_GT(expected.size(), 1000u);
  for (int n : {1, 2, 3, 7}) {
    SCOPED_TRACE("N = " + std::to_string(n));
    std::string shards;
    for (int i = n - 1; i >= 0; --i) {  // merge takes any order
      const fs::path shard = dir / ("shard_" + std::to_string(i) + "_of_" + std::to_string(n) + ".glb");
      const CliRun run = run_vkskin("bake " + quote(scene_path) + " --frames 0:8 --shard " + std::to_string(i) + "/" +
                                    std::to_string(n) + " --out " + quote(shard));
      ASSERT_EQ(run.status, 0) << run.err;
      shards += ' ';  // not " " + quote(): g++ 12 warns falsely (-Wrestrict) on that form
      shards += quote(shard);
    }
    const fs::path merged = dir / ("merged_" + std::to_string(n) + ".glb");
    const CliRun merge = run_vkskin("merge" + shards + " --out " + quote(merged));
    ASSERT_EQ(merge.status, 0) << merge.err;
    EXPECT_TRUE(read_text(merged) == expected);
  }
  // A different frame range is another bake: merge refuses the mix.
  const fs::path other = dir / "other.glb";
  ASSERT_EQ(run_vkskin("bake " + quote(scene_path) + " --frames 0:9 --shard 1/2 --out " + quote(other)).status, 0);
  const CliRun mixed =
      run_vkskin("merge " + quote(dir / "shard_0_of_2.glb") + " " + quote(other) + " --out " + quote(dir / "mix.glb"));
  expect_one_error(mixed, "error: ");
  EXPECT_FALSE(fs::exists(dir / "mix.glb"));
}

TEST(Bake, TheBakedSceneHasNoValidatorError) {
  // scripts/setup.sh installs it: a missing validator fails the suite rather than skipping the check.
  ASSERT_TRUE(fs::exists(VKSKIN_TOOLS_DIR "/node_modules/gltf-validator/package.json") &&
              std::system("node --version > /dev/null 2>&1") == 0)
      << "glTF Validator not installed: run scripts/setup.sh";
  const fs::path dir = scratch_dir();
  const fs::path baked = dir / "fox_paths.glb";
  const CliRun bake =
      run_vkskin("bake " + quote(fs::path(VKSKIN_SCENES_DIR) / "fox_paths.json") + " --frames 0:30 --out " + quote(baked));
  ASSERT_EQ(bake.status, 0) << bake.err;
  const int raw = std::system(("node '" VKSKIN_TOOLS_DIR "/validate_gltf.mjs' " + quote(baked) + " > /dev/null").c_str());
  EXPECT_EQ(WIFEXITED(raw) ? WEXITSTATUS(raw) : 128, 0);
}

TEST(Bake, TheDefaultRangeEndsAfterTheLastArrival) {
  const fs::path dir = scratch_dir();
  const fs::path scene_path = dir / "stop.json";
  // One 3 m polyline at cruise 1.5 m/s with 1 s linear ramps: each ramp covers 0.75 m, the cruise
  // 1.5 m in 1 s, so it arrives at 3 s, frame 90: the bake holds frames 0..90.
  json scene = json::parse(read_text(fs::path(VKSKIN_SCENES_DIR) / "fox_paths.json"));
  scene["characters"]["fox"]["model"] = fs::relative(fs::path(VKSKIN_MODELS_DIR) / "Fox.glb", dir).string();
  scene["agents"] = json::array({{{"character", "fox"},
                                  {"path", {{"type", "polyline"}, {"points", {{0, 0, 0}, {3, 0, 0}}}}},
                                  {"speed", {{"cruise", 1.5}, {"ease_in", 1.0}, {"ease_out", 1.0}}}}});
  std::ofstream(scene_path) << scene.dump();
  const fs::path baked = dir / "stop.glb";
  ASSERT_EQ(run_vkskin("bake " + quote(scene_path) + " --out " + quote(baked)).status, 0);
  const io::Asset asset = io::load_gltf(baked);
  ASSERT_EQ(asset.clips.size(), 1u);
  EXPECT_EQ(asset.clips[0].duration, float(90 / 30.0));
}

TEST(Bake, BadShardsAndFramesAreOneErrorLineAndNoFile) {
  const fs::path dir = scratch_dir();
  const fs::path scene_path = write_test_scene(dir);
  const fs::path out = dir / "never.glb";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--shard 3/3", "--shard"},   {"--shard 0/0", "--shard"},   {"--shard 1", "--shard"},
      {"--shard -1/2", "--shard"},  {"--shard 0x1/2", "--shard"}, {"--frames 5:5", "--frames"},
      {"--frames 7:3", "--frames"}, {"--frames 5", "--frames"},   {"--frames a:9", "--frames"},
      {"--frames 0:9:1", "--frames"}, {"--frames :9", "--frames"}};
  for (const auto& [option, item] : cases) {
    SCOPED_TRACE(option);
    const CliRun run = run_vkskin("bake " + quote(scene_path) + " " + option + " --out " + quote(out));
    expect_one_error(run, item);
    EXPECT_FALSE(fs::exists(out));
  }
  // The plaza's default range (2,000 agents x 8,782 frames) is far beyond a GLB: refused up front.
  const CliRun huge = run_vkskin("bake " + quote(fs::path(VKSKIN_SCENES_DIR) / "plaza.json") + " --out " + quote(out));
  expect_one_error(huge, "use --shard");
  EXPECT_FALSE(fs::exists(out));
  // A scene that does not load: its error line, no file.
  const fs::path broken = dir / "broken.json";
  std::ofstream(broken) << R"({"format": "vkskin-scene/1", "fps": 30})";
  expect_one_error(run_vkskin("bake " + quote(broken) + " --out " + quote(out)), "broken.json");
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace vkskin::cli_test
