// SPDX-License-Identifier: MIT
// `vkskin eval --layer SPEC` (SPEC 9): syntax, the echo, and one error line per bad input.
#include "cli.hpp"

#include <array>
#include <sstream>

using namespace vkskin::cli_test;

namespace {

CliRun eval_layers(const std::string& layers, const std::string& rest = " --time 0.3 --backend cpu") {
  return run_vkskin("eval " + model("Fox.glb") + " " + layers + rest);
}

TEST(LayersCli, EchoesTheParsedStackInsteadOfClip) {
  const CliRun run = eval_layers("--layer 'Walk@0.25*0.5' --layer '2*0.75+additive~b_Neck_04' --layer Survey");
  ASSERT_EQ(run.status, 0) << run.err;
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(run.out);
  EXPECT_FALSE(j.contains("clip"));
  EXPECT_FALSE(j.contains("clip_name"));
  const nlohmann::ordered_json want = nlohmann::ordered_json::parse(R"([
    {"clip": 1, "clip_name": "Walk", "time": 0.25, "weight": 0.5, "mode": "normal", "mask": null},
    {"clip": 2, "clip_name": "Run", "time": 0.3, "weight": 0.75, "mode": "additive", "mask": "b_Neck_04"},
    {"clip": 0, "clip_name": "Survey", "time": 0.3, "weight": 1.0, "mode": "normal", "mask": null}])");
  EXPECT_EQ(j.at("layers"), want);
  // Key order: "layers" where "clip" was (SPEC 4).
  std::vector<std::string> keys;
  for (const auto& [key, value] : j.items()) keys.push_back(key);
  EXPECT_EQ(keys, (std::vector<std::string>{"model", "layers", "time", "backend", "nodes", "primitives"}));
}

TEST(LayersCli, ExponentSignsAndNegativeTimes) {
  const CliRun run = eval_layers("--layer 'Walk@-2.5e-1*5e-1' --layer 'Run@1e+0'");
  ASSERT_EQ(run.status, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j["layers"][0]["time"].get<double>(), -0.25);
  EXPECT_EQ(j["layers"][0]["weight"].get<double>(), 0.5);
  EXPECT_EQ(j["layers"][1]["time"].get<double>(), 1.0);
}

TEST(LayersCli, BadSpecsAreOneErrorLine) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"'Walk*1.5'", "--layer 'Walk*1.5': weight: 1.5 is not a finite number in [0, 1]"},
      {"'Walk*-0.1'", "--layer 'Walk*-0.1': weight"},
      {"'Walk*nan'", "--layer 'Walk*nan': WEIGHT 'nan': not a finite number"},
      {"'Walk*inf'", "--layer 'Walk*inf': WEIGHT"},
      {"'Walk@0x1'", "--layer 'Walk@0x1': TIME '0x1': hexadecimal"},
      {"'Walk@'", "--layer 'Walk@': TIME '': empty"},
      {"'Walk@1s'", "--layer 'Walk@1s': TIME '1s': trailing characters"},
      {"'@1'", "--layer '@1': empty CLIP"},
      {"''", "--layer '': empty CLIP"},
      {"'Walk+add'", "--layer 'Walk+add': unknown mode '+add'"},
      {"'Walk~'", "--layer 'Walk~': empty MASKJOINT"},
      {"'Walk~b_Nope'", "--layer 'Walk~b_Nope': MASKJOINT 'b_Nope': no joint has that name"},
      {"'Walk*0.5@1'", "--layer 'Walk*0.5@1': @TIME repeated or out of order"},
      {"'Walk@1@2'", "--layer 'Walk@1@2': @TIME repeated or out of order"},
      {"'Walk+additive*0.5'", "--layer 'Walk+additive*0.5': unknown mode '+additive*0.5'"},
      {"Jump", "--layer 'Jump': CLIP 'Jump': no animation has that name"},
      {"3", "--layer '3': CLIP 3: no such animation (the file has 3 animations)"},
      {"01", "--layer '01': CLIP '01': leading zeros are not accepted"},
  };
  for (const auto& [spec, message] : cases) {
    SCOPED_TRACE(spec);
    expect_one_error(eval_layers("--layer " + spec), "error: Fox.glb: " + message);
  }
  std::string nine;
  for (int k = 0; k < 9; ++k) nine += " --layer Walk*0.1";
  expect_one_error(eval_layers(nine), "error: Fox.glb: --layer: 9 layers; at most 8 are supported");
  std::string eight;
  for (int k = 0; k < 8; ++k) eight += " --layer Walk*0.1";
  EXPECT_EQ(eval_layers(eight).status, 0);
  expect_one_error(eval_layers("--layer Walk --clip Walk"), "--clip excludes --layer");
}

// The stack is resolved and checked before a device is opened: the GPU backend reports the same
// one line (and needs no device for it).
TEST(LayersCli, BadStacksFailBeforeTheGpuBackendOpensADevice) {
  expect_one_error(eval_layers("--layer 'Walk*1.5'", " --time 0.3 --backend gpu"),
                   "error: Fox.glb: --layer 'Walk*1.5': weight: 1.5 is not a finite number in [0, 1]");
  expect_one_error(eval_layers("--layer Walk~b_Nope", " --time 0.3"),
                   "error: Fox.glb: --layer 'Walk~b_Nope': MASKJOINT 'b_Nope': no joint has that name");
}

// SPEC 9: a BVH skeleton's rest pose is T(OFFSET) with identity rotation. A stack of weight 0 is
// the rest alone: every joint's world matrix is the sum of the OFFSETs down to it, no rotation.
TEST(LayersCli, BvhRestIsOffsetsWithoutRotation) {
  // The file's joints (End Sites excluded) in order, with their parents and OFFSETs.
  std::istringstream bvh(read_text(std::string(VKSKIN_MODELS_DIR) + "/test_mocapbank.bvh"));
  std::vector<int> parents;
  std::vector<std::array<double, 3>> offsets;
  std::vector<int> open;  // the joint of each open brace, -1 for an End Site
  bool end_site = false;
  for (std::string word; bvh >> word && word != "MOTION";) {
    if (word == "ROOT" || word == "JOINT") {
      end_site = false;
      bvh >> word;
    } else if (word == "End") {
      end_site = true;
    } else if (word == "{") {
      open.push_back(end_site ? -1 : int(parents.size()));
      if (!end_site) {
        int parent = -1;
        for (size_t k = open.size() - 1; k-- > 0;) {
          if (open[k] >= 0) {
            parent = open[k];
            break;
          }
        }
        parents.push_back(parent);
        offsets.push_back({});
      }
    } else if (word == "}") {
      open.pop_back();
      end_site = false;
    } else if (word == "OFFSET") {
      std::array<double, 3> o{};
      bvh >> o[0] >> o[1] >> o[2];
      if (!end_site) offsets.back() = o;
    }
  }
  ASSERT_EQ(parents.size(), 19u);
  const CliRun run = run_vkskin("eval " + model("test_mocapbank.bvh") + " --layer 0@1.5*0 --time 0 --backend cpu");
  ASSERT_EQ(run.status, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  ASSERT_EQ(j.at("nodes").size(), parents.size());
  std::vector<std::array<double, 3>> world(parents.size());
  for (size_t n = 0; n < parents.size(); ++n) {
    const nlohmann::json& m = j["nodes"][n]["world"];
    for (int c = 0; c < 3; ++c) {
      world[n][c] = (parents[n] >= 0 ? world[parents[n]][c] : 0.0) + double(float(offsets[n][c]));
      EXPECT_NEAR(m[12 + c].get<double>(), world[n][c], 1e-9) << "node " << n;
      for (int r = 0; r < 3; ++r) EXPECT_EQ(m[4 * c + r].get<double>(), c == r ? 1.0 : 0.0) << "node " << n;
    }
  }
}

TEST(LayersCli, AFileWithoutAnimationHasNoClipToLayer) {
  expect_one_error(run_vkskin("eval " + model("quad_skin.glb") + " --layer 0 --time 0 --backend cpu"),
                   "--layer '0': CLIP 0: no such animation (the file has 0 animations)");
}

}  // namespace
