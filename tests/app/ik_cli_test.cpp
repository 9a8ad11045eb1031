// SPDX-License-Identifier: MIT
// `vkskin eval --ik FILE.json` (SPEC 13): the output's "ik" array, joints by name and by node
// index, and one error line per bad request file.
#include "cli.hpp"

#include <cmath>

using namespace vkskin::cli_test;
namespace fs = std::filesystem;

namespace {

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// Three nodes in a straight line up +y, 1 apart, no animation: a, b (1), c (2).
fs::path line_model(const fs::path& dir) {
  const fs::path p = dir / "line.gltf";
  write_text(p, R"({"asset": {"version": "2.0"}, "nodes": [
    {"name": "a", "children": [1]}, {"name": "b", "translation": [0, 1, 0], "children": [2]},
    {"name": "c", "translation": [0, 1, 0]}]})");
  return p;
}

CliRun eval_ik(const fs::path& model_file, const fs::path& dir, const std::string& requests,
               const std::string& backend = "cpu") {
  write_text(dir / "req.json", requests);
  return run_vkskin("eval " + quote(model_file) + " --time 0 --backend " + backend + " --ik " + quote(dir / "req.json"));
}

TEST(IkCli, ReachedFlagsFollowThePrimitives) {
  const fs::path dir = scratch_dir();
  // A hinge about +z bends the line; (1, 1, 0) is sqrt(2) from a: reached. Node 2 by index.
  // The aim then turns c's +y to (1, 5, 0), and a target 10 away cannot be reached by the chain.
  const CliRun run = eval_ik(line_model(dir), dir, R"({"ik": [
    {"type": "two_bone", "start": "a", "mid": "b", "end": 2, "target": [1, 1, 0], "pole": [1, 0, 0], "mid_axis": [0, 0, 1]},
    {"type": "aim", "joint": "c", "target": [1, 5, 0], "forward": [0, 1, 0], "up": [1, 0, 0]},
    {"type": "two_bone", "start": 0, "mid": 1, "end": 2, "target": [0, -10, 0], "mid_axis": [0, 0, 1], "weight": 0}]})");
  ASSERT_EQ(run.status, 0) << run.err;
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(run.out);
  std::vector<std::string> keys;
  for (const auto& [key, value] : j.items()) keys.push_back(key);
  EXPECT_EQ(keys, (std::vector<std::string>{"model", "clip", "clip_name", "time", "backend", "nodes", "primitives", "ik"}));
  EXPECT_EQ(j["ik"], nlohmann::ordered_json::parse(R"([{"reached": true}, {"reached": true}, {"reached": false}])"));
  const auto& c = j["nodes"][2]["world"];
  EXPECT_NEAR(c[12].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(c[13].get<double>(), 1.0, 1e-12);
  // c's +y (column 1) points from (1, 1, 0) to (1, 5, 0).
  EXPECT_NEAR(c[4].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(c[5].get<double>(), 1.0, 1e-12);
  // b stays 1 from a and from c.
  const auto& b = j["nodes"][1]["world"];
  EXPECT_NEAR(std::hypot(b[12].get<double>(), b[13].get<double>()), 1.0, 1e-12);
}

TEST(IkCli, EachBadRequestIsOneErrorLine) {
  const fs::path dir = scratch_dir();
  const fs::path line = line_model(dir);
  const std::string chain = R"("type": "two_bone", "start": "a", "mid": "b", "end": "c", "target": [1, 1, 0])";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"ik": [{"type": "two_bone", "start": "hip", "mid": "b", "end": "c", "target": [1, 1, 0]}]})",
       "req.json: ik request 0: start: no joint is named 'hip'"},
      {R"({"ik": [{"type": "two_bone", "start": "a", "mid": "b", "end": 7, "target": [1, 1, 0]}]})",
       "req.json: ik request 0: end: node 7 does not exist"},
      {R"({"ik": [{"type": "two_bone", "start": "b", "mid": "a", "end": "c", "target": [1, 1, 0]}]})",
       "req.json: ik request 0: mid: joint 'a' is not a descendant of start 'b'"},
      {R"({"ik": [{)" + chain + R"(, "mid_axis": [0, 0, 2]}]})", "req.json: ik request 0: mid_axis: [0, 0, 2] has length 2"},
      {R"({"ik": [{)" + chain + R"(, "pole": [0, 0, 0]}]})", "req.json: ik request 0: pole: is the zero vector"},
      {R"({"ik": [{)" + chain + R"(, "weight": 1.5}]})", "req.json: ik request 0: weight: 1.5 is not a finite number in [0, 1]"},
      {R"({"ik": [{)" + chain + R"(, "wieght": 1}]})", "req.json: ik request 0: wieght: is not a field of a two_bone request"},
      {R"({"ik": [{)" + chain + R"(, "mid_axis": [0, 0, 1]}, {"type": "aim", "joint": "c"}]})",
       "req.json: ik request 1: target: is missing"},
      {R"({"ik": [{"type": "aim", "joint": "c", "target": [1, "2", 3]}]})",
       "req.json: ik request 0: target: is not an array of 3 numbers"},
      {R"({"ik": [{"type": "aim", "joint": "c", "target": [1, 2, 3], "forward": [0, 0.5, 0]}]})",
       "req.json: ik request 0: forward: [0, 0.5, 0] has length 0.5"},
      {R"({"ik": [{"type": "look", "joint": "c"}]})", "req.json: ik request 0: type: is not \"two_bone\" or \"aim\""},
      // The line is straight: without mid_axis there is no bend to take the hinge from.
      {R"({"ik": [{)" + chain + R"(}]})", "req.json: ik request 0: mid_axis: omitted, and the chain is straight"},
      // Beyond 1e9: the GPU's float32 solver turned such targets into wrong poses without an error.
      {R"({"ik": [{"type": "aim", "joint": "c", "target": [1e30, 1e30, 1e30]}]})",
       "req.json: ik request 0: target: [1e+30, 1e+30, 1e+30] has a coordinate beyond 1e9"},
      {R"({"ik": [{)" + chain + R"(, "pole": [0, 1e300, 0], "mid_axis": [0, 0, 1]}]})",
       "req.json: ik request 0: pole: [0, 1e+300, 0] has a coordinate beyond 1e9"},
      {R"({"ik": [)", "req.json: "},
      {R"({"ik": {}})", "req.json: ik: is missing or not an array"},
  };
  for (const auto& [text, message] : cases) {
    SCOPED_TRACE(text);
    const CliRun run = eval_ik(line, dir, text);
    EXPECT_NE(run.status, 0);
    EXPECT_LT(run.status, 128);
    EXPECT_TRUE(run.out.empty());
    EXPECT_EQ(run.err.rfind("error: " + message, 0), 0u) << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  }
}

}  // namespace

// The README's request file (examples/ik/fox_leg_and_head.json) on the Fox: the left hind ankle
// lands on its target and the head's forward (+X) points at its own.
TEST(IkCli, ReadmeExampleReachesOnTheFox) {
  const std::string file = std::string(VKSKIN_EXAMPLES_DIR) + "/ik/fox_leg_and_head.json";
  const CliRun run = run_vkskin("eval " + model("Fox.glb") + " --clip Walk --time 0.25 --backend cpu --ik '" + file + "'");
  ASSERT_EQ(run.status, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j["ik"], nlohmann::json::parse(R"([{"reached": true}, {"reached": true}])"));
  const nlohmann::json requests = nlohmann::json::parse(read_text(file))["ik"];
  const auto& ankle = j["nodes"][20];
  ASSERT_EQ(ankle["name"], "b_LeftFoot01_017");
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(ankle["world"][12 + k].get<double>(), requests[0]["target"][k].get<double>(), 1e-9);
  const auto& head = j["nodes"][8]["world"];
  ASSERT_EQ(j["nodes"][8]["name"], "b_Head_05");
  double to[3], forward[3], to_len = 0, forward_len = 0, dot = 0;
  for (int k = 0; k < 3; ++k) {
    to[k] = requests[1]["target"][k].get<double>() - head[12 + k].get<double>();
    forward[k] = head[k].get<double>();
    to_len += to[k] * to[k];
    forward_len += forward[k] * forward[k];
    dot += to[k] * forward[k];
  }
  EXPECT_NEAR(dot / std::sqrt(to_len * forward_len), 1.0, 1e-12);
}
