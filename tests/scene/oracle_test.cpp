// SPDX-License-Identifier: MIT
// The CPU reference of a scene against the independent float64 results in data/oracle/scenes
// (SPEC 10; see data/oracle/README.md): 4 Fox agents over every path type and ramp, stop and
// loop, locomotion below / between / above the clip speeds; per sampled frame and agent the agent
// world, distance, speed, phase, weights, node worlds and skinned positions.
#include "vkskin/scene/evaluate.hpp"
#include "test_util.hpp"

#include <cmath>
#include <cstdio>

using namespace vkskin;
using namespace vkskin::scene_test;

namespace {

// The oracle README's tolerances: positions 1e-4 x model size x agent scale, 3x3 parts 1e-4
// relative to the node's own scale. What this reference achieves is printed (docs/scenes.md, "Scenes"):
// the limits below are about 10x the worst measured error, still far inside the oracle's.
constexpr double kOracleTolerance = 1e-4;
constexpr double kMatrixLimit = 1e-6;       // 3x3 part, relative to the node's own scale
constexpr double kTranslationLimit = 1e-6;  // x size (model size x scale)
constexpr double kPositionLimit = 1e-6;     // x size
constexpr double kScalarLimit = 1e-12;      // distance (m), speed (m/s), phase, weights

struct Worst {
  double matrix = 0, translation = 0, position = 0, distance = 0, speed = 0, phase = 0, weight = 0;
};

// Largest errors of 4x4 matrices: 3x3 part relative to the expected matrix's largest column, the
// translation relative to size.
void compare_matrix(const glm::dmat4& got, const float* want, double size, double& matrix, double& translation) {
  double scale = 0.0;
  for (int col = 0; col < 3; ++col) {
    double len2 = 0.0;
    for (int row = 0; row < 3; ++row) len2 += double(want[4 * col + row]) * want[4 * col + row];
    scale = std::max(scale, std::sqrt(len2));
  }
  double d3 = 0.0, dt = 0.0;
  for (int col = 0; col < 4; ++col) {
    for (int row = 0; row < 4; ++row) {
      const double d = std::abs(got[col][row] - double(want[4 * col + row]));
      if (col < 3 && row < 3) {
        d3 = std::max(d3, d);
      } else {
        dt = std::max(dt, d);
      }
    }
  }
  EXPECT_TRUE(std::isfinite(d3) && std::isfinite(dt));
  matrix = std::max(matrix, d3 / std::max(scale, 1e-30));
  translation = std::max(translation, dt / size);
}

TEST(SceneOracle, PathsFoxMatchesTheIndependentReference) {
  const nlohmann::json manifest = nlohmann::json::parse(read_text(oracle("scenes/expected_paths_fox/manifest.json")));
  const std::vector<float> data = read_floats(oracle("scenes/expected_paths_fox/data.bin"));
  const scene::Scene sc = scene::load_scene(oracle("scenes/paths_fox.json"));
  ASSERT_EQ(sc.agents.size(), manifest.at("agents").size());
  ASSERT_EQ(sc.fps, manifest.at("fps").get<double>());
  const scene::Character& fox = sc.characters.at(0);
  // The blend space sorted by speed (Run is listed first in the file).
  const nlohmann::json& sorted = manifest["characters"]["fox"]["locomotion_sorted"];
  ASSERT_EQ(fox.locomotion.clips.size(), sorted.size());
  for (size_t k = 0; k < sorted.size(); ++k) {
    const io::Asset& asset = sc.models[fox.model];
    EXPECT_EQ(asset.clips[fox.locomotion.clips[k].clip].name, sorted[k].at("clip").get<std::string>());
    EXPECT_EQ(fox.locomotion.clips[k].speed, sorted[k].at("speed").get<double>());
  }
  for (size_t i = 0; i < sc.agents.size(); ++i) {
    const nlohmann::json& a = manifest["agents"][i];
    EXPECT_NEAR(sc.agents[i].path.length, a.at("path_length").get<double>(), 1e-9 * sc.agents[i].path.length) << i;
    EXPECT_EQ(sc.agents[i].motion.cruise_lowered, a.at("cruise_lowered").get<bool>());
    if (!a.at("t_end").is_null()) {
      EXPECT_NEAR(sc.agents[i].motion.end_time, a.at("t_end").get<double>(), 1e-9) << i;
    }
  }

  scene::SceneCursor cursor = scene::start_scene(sc);
  Worst worst;
  size_t checked = 0;
  for (const nlohmann::json& fr : manifest.at("frames")) {
    const uint64_t frame = fr.at("frame").get<uint64_t>();
    while (cursor.frame < frame) scene::step_scene(sc, cursor);
    EXPECT_DOUBLE_EQ(scene::frame_time(sc, frame), fr.at("time").get<double>());
    for (const nlohmann::json& ea : fr.at("agents")) {
      const size_t i = ea.at("agent").get<size_t>();
      SCOPED_TRACE("frame " + std::to_string(frame) + " agent " + std::to_string(i));
      const scene::AgentFrame af = scene::agent_frame(sc, i, frame, cursor.phase[i]);
      const double size = ea.at("size").get<double>();
      double m3 = 0.0, mt = 0.0;
      std::vector<float> world(16);
      for (int k = 0; k < 16; ++k) world[size_t(k)] = float(ea["world"][size_t(k)].get<double>());
      compare_matrix(af.world, world.data(), size, m3, mt);
      worst.matrix = std::max(worst.matrix, m3);
      worst.translation = std::max(worst.translation, mt);
      EXPECT_LE(m3, kMatrixLimit);
      EXPECT_LE(mt, kTranslationLimit);

      const double dd = std::abs(af.motion.distance - ea.at("distance").get<double>());
      const double td = std::abs(af.motion.travelled - ea.at("total_distance").get<double>());
      const double sd = std::abs(af.motion.speed - ea.at("speed").get<double>());
      double pd = std::abs(af.phase - ea.at("phase").get<double>());
      pd = std::min(pd, 1.0 - pd);  // the phase is circular
      EXPECT_LE(dd, kScalarLimit);
      EXPECT_LE(td, kScalarLimit);
      EXPECT_LE(sd, kScalarLimit);
      EXPECT_LE(pd, kScalarLimit);
      worst.distance = std::max({worst.distance, dd, td});
      worst.speed = std::max(worst.speed, sd);
      worst.phase = std::max(worst.phase, pd);

      std::vector<double> weights(scene::weight_count(fox));
      scene::agent_weights(sc, af, weights);
      const nlohmann::json& ew = ea.at("weights");
      ASSERT_EQ(ew.size(), weights.size());
      for (size_t k = 0; k < weights.size(); ++k) {
        const std::string& name = sc.models[fox.model].clips[scene::weight_clip(fox, k)].name;
        const double wd = std::abs(weights[k] - ew.at(name).get<double>());
        EXPECT_LE(wd, kScalarLimit) << name;
        worst.weight = std::max(worst.weight, wd);
      }

      const scene::AgentPose pose = scene::evaluate_agent_pose(sc, af);
      const size_t nodes = pose.node_world.size();
      ASSERT_EQ(nodes, manifest["characters"]["fox"].at("node_count").get<size_t>());
      const float* nw = record(data, ea.at("node_world"), nodes * 16);
      double n3 = 0.0, nt = 0.0;
      for (size_t n = 0; n < nodes; ++n) compare_matrix(pose.node_world[n], nw + 16 * n, size, n3, nt);
      EXPECT_LE(n3, kMatrixLimit);
      EXPECT_LE(nt, kTranslationLimit);
      worst.matrix = std::max(worst.matrix, n3);
      worst.translation = std::max(worst.translation, nt);

      ASSERT_EQ(pose.primitives.size(), ea.at("positions").size());
      for (size_t p = 0; p < pose.primitives.size(); ++p) {
        const std::vector<glm::dvec3>& got = pose.primitives[p].positions;
        const float* want = record(data, ea["positions"][p], got.size() * 3);
        double pe = 0.0;
        for (size_t v = 0; v < got.size(); ++v) {
          const glm::dvec3 w(want[3 * v], want[3 * v + 1], want[3 * v + 2]);
          pe = std::max(pe, glm::length(got[v] - w) / size);
        }
        EXPECT_TRUE(std::isfinite(pe));
        EXPECT_LE(pe, kPositionLimit);
        worst.position = std::max(worst.position, pe);
        // Fox has no NORMAL: the oracle records null; so does the reference (no normals).
        if (ea["normals"][p].is_null()) {
          EXPECT_TRUE(pose.primitives[p].normals.empty());
        } else {
          const std::vector<glm::dvec3>& gn = pose.primitives[p].normals;
          const float* wn = record(data, ea["normals"][p], gn.size() * 3);
          for (size_t v = 0; v < gn.size(); ++v) {
            EXPECT_LE(glm::length(gn[v] - glm::dvec3(wn[3 * v], wn[3 * v + 1], wn[3 * v + 2])), kOracleTolerance);
          }
        }
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 36u);
  std::printf("[ scene oracle ] %zu agent frames; worst: world/node 3x3 %.2e, translation %.2e x size, positions "
              "%.2e x size, distance %.2e m, speed %.2e m/s, phase %.2e, weights %.2e\n",
              checked, worst.matrix, worst.translation, worst.position, worst.distance, worst.speed, worst.phase,
              worst.weight);
  EXPECT_LE(kMatrixLimit, kOracleTolerance);
}

}  // namespace
