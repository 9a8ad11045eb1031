// SPDX-License-Identifier: MIT
// The `vkskin-scene/1` parser: what it accepts (the data/scenes files, defaults, the crowd
// generator) and one test per class of bad input, each checking the message.
#include "vkskin/scene/crowd.hpp"
#include "vkskin/scene/evaluate.hpp"
#include "test_util.hpp"

#include <cmath>
#include <regex>

using namespace vkskin;
using namespace vkskin::scene;
using namespace vkskin::scene_test;

namespace {

// A valid scene with one replaceable part: `agent` is the text of agents[0].
std::string scene_with_agent(const std::string& agent, const std::string& character_extra = "") {
  return R"({ "format": "vkskin-scene/1", "fps": 30,
    "characters": { "fox": { "model": "Fox.glb", "scale": 0.02,
        "locomotion": [ {"clip": "Walk", "speed": 1.0}, {"clip": "Run", "speed": 2.2} ])" +
         character_extra + R"( } },
    "agents": [ )" + agent + R"( ] })";
}

const std::string kPath = R"("path": { "type": "polyline", "points": [[0, 0, 0], [4, 0, 0]] })";
const std::string kSpeed = R"("speed": { "cruise": 1.5 })";
std::string agent(const std::string& extra = "") {
  return "{ \"character\": \"fox\", " + kPath + ", " + kSpeed + extra + " }";
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

TEST(SceneParse, ExampleScenesLoadAndRun) {
  for (const char* name : {"fox_paths.json", "plaza.json"}) {
    SCOPED_TRACE(name);
    const Scene s = load_scene(scenes_dir() / name);  // model "../models/Fox.glb": `..` is allowed
    EXPECT_FALSE(s.agents.empty());
    SceneCursor c = start_scene(s);
    for (int f = 0; f < 90; ++f) step_scene(s, c);
    for (size_t i = 0; i < s.agents.size(); i += std::max<size_t>(1, s.agents.size() / 7)) {
      const AgentFrame af = agent_frame(s, i, 90, c.phase[i]);
      const AgentPose pose = evaluate_agent_pose(s, af);
      for (const glm::dvec3& p : pose.primitives.at(0).positions) ASSERT_TRUE(std::isfinite(p.x + p.y + p.z));
      // The fox stands on its path: the root node's world origin is the path point.
      EXPECT_LT(glm::length(glm::dvec3(pose.node_world[0][3]) - af.position), 1e-9);
    }
  }
  const Scene plaza = load_scene(scenes_dir() / "plaza.json");
  EXPECT_EQ(plaza.agents.size(), 2000u);
  EXPECT_EQ(plaza.crowd_first, 0u);
}

TEST(SceneParse, DefaultsAndFields) {
  const Scene s = parse(scene_with_agent(agent()));
  ASSERT_EQ(s.agents.size(), 1u);
  const Agent& a = s.agents[0];
  EXPECT_EQ(a.start, 0.0);
  EXPECT_EQ(a.phase, 0.0);
  EXPECT_EQ(a.end, EndMode::Stop);
  EXPECT_EQ(a.speed.ease_in, 0.0);
  EXPECT_EQ(a.speed.ease_out, 0.0);
  EXPECT_EQ(a.speed.ramp, Ramp::Linear);
  EXPECT_EQ(a.path.spec.closed, false);
  EXPECT_EQ(s.characters[0].forward, glm::dvec3(0, 0, 1));
  EXPECT_FALSE(s.characters[0].locomotion.idle);
  EXPECT_FALSE(s.camera);
  // A clip may be given by index; the model path is resolved and loaded once for two characters.
  const Scene two = parse(R"({ "format": "vkskin-scene/1", "fps": 24,
    "characters": { "a": { "model": "Fox.glb", "locomotion": [ {"clip": 1, "speed": 1} ], "idle": 0 },
                    "b": { "model": "./Fox.glb", "locomotion": [ {"clip": "Run", "speed": 2} ] } },
    "agents": [ { "character": "b", )" + kPath + ", " + kSpeed + R"( } ],
    "camera": { "eye": [0, 1, 2], "target": [0, 0, 0] } })");
  EXPECT_EQ(two.models.size(), 1u);
  EXPECT_EQ(two.characters[0].locomotion.clips[0].clip, 1u);
  EXPECT_EQ(two.characters[0].locomotion.idle->clip, 0u);
  EXPECT_EQ(two.agents[0].character, 1u);
  EXPECT_EQ(two.camera->fov_y_deg, 40.0);
}

TEST(SceneParse, ErrorFormNamesFileItemAndProblem) {
  // SPEC 8 / issue 11's example, exactly.
  std::string agents;
  for (int i = 0; i < 12; ++i) agents += agent() + ", ";
  agents += R"({ "character": "fox", "path": { "type": "polyline", "points": [[0, 0, 0]] }, )" + kSpeed + " }";
  EXPECT_EQ(parse_error(scene_with_agent(agents), "plaza.json"),
            "plaza.json: agents[12].path.points: needs at least 2 points, got 1");
}

TEST(SceneParse, UnknownKeysAreErrors) {
  EXPECT_EQ(parse_error(replace(scene_with_agent(agent()), "\"fps\"", "\"fsp\": 1, \"fps\"")),
            "test.json: unknown key 'fsp'");
  EXPECT_EQ(parse_error(scene_with_agent(agent(", \"colour\": 1"))), "test.json: agents[0]: unknown key 'colour'");
  EXPECT_EQ(parse_error(scene_with_agent(replace(agent(), "\"type\"", "\"closd\": true, \"type\""))),
            "test.json: agents[0].path: unknown key 'closd'");
  EXPECT_EQ(parse_error(scene_with_agent(agent(), ", \"hat\": 1")), "test.json: characters.fox: unknown key 'hat'");
  // Keys appear once.
  EXPECT_EQ(parse_error(replace(scene_with_agent(agent()), "\"fps\": 30", "\"fps\": 30, \"fps\": 60")),
            "test.json: key 'fps' appears twice in one object");
}

TEST(SceneParse, MissingFieldsAreErrors) {
  EXPECT_EQ(parse_error(scene_with_agent("{ \"character\": \"fox\", " + kPath + " }")),
            "test.json: agents[0]: missing required key 'speed'");
  EXPECT_EQ(parse_error(scene_with_agent("{ \"character\": \"fox\", " + kPath + ", \"speed\": {} }")),
            "test.json: agents[0].speed: missing required key 'cruise'");
  EXPECT_EQ(parse_error(replace(scene_with_agent(agent()), "\"model\": \"Fox.glb\",", "")),
            "test.json: characters.fox: missing required key 'model'");
  EXPECT_EQ(parse_error(replace(scene_with_agent(agent()), "\"fps\": 30,", "")), "test.json: missing required key 'fps'");
  EXPECT_EQ(parse_error(R"({ "format": "vkskin-scene/1", "fps": 30, "characters": {} })"),
            "test.json: characters: must be an object with at least one character");
  EXPECT_EQ(parse_error(replace(scene_with_agent(agent()), "vkskin-scene/1", "vkskin-scene/2")),
            "test.json: format: expected \"vkskin-scene/1\", got 'vkskin-scene/2'");
}

TEST(SceneParse, NonFiniteAndNegativeNumbersAreErrors) {
  // JSON has no NaN: a literal is a syntax error, an overflowing number is not finite.
  const std::string nan = parse_error(scene_with_agent(replace(agent(), "1.5", "NaN")));
  EXPECT_EQ(nan.rfind("test.json: parse error at line 4, column ", 0), 0u) << nan;
  EXPECT_NE(nan.find("invalid literal; last read: '"), std::string::npos) << nan;
  const std::string big = scene_with_agent(replace(agent(), "1.5", "1e999"));
  EXPECT_EQ(parse_error(big), "test.json: number overflow parsing '1e999' (at byte " +
                                  std::to_string(big.find("1e999") + 5) + ")");
  EXPECT_EQ(parse_error(scene_with_agent(replace(agent(), "1.5", "-1.5"))),
            "test.json: agents[0].speed.cruise: must be in [0.001, 1000], got -1.5");
  EXPECT_EQ(parse_error(scene_with_agent(replace(agent(), "\"cruise\": 1.5", "\"cruise\": 1.5, \"ease_in\": -1"))),
            "test.json: agents[0].speed.ease_in: must be in [0, 10000], got -1");
  EXPECT_EQ(parse_error(scene_with_agent(replace(agent(), "\"cruise\": 1.5", "\"cruise\": 1.5, \"ease_out\": \"2\""))),
            "test.json: agents[0].speed.ease_out: must be a number");
  EXPECT_EQ(parse_error(scene_with_agent(agent(", \"start\": -0.5"))),
            "test.json: agents[0].start: must be in [0, 10000], got -0.5");
  EXPECT_EQ(parse_error(scene_with_agent(agent(", \"phase\": 1"))), "test.json: agents[0].phase: must be in [0, 1), got 1");
  EXPECT_EQ(parse_error(replace(scene_with_agent(agent()), "\"scale\": 0.02", "\"scale\": 0")),
            "test.json: characters.fox.scale: must be > 0, got 0");
  EXPECT_EQ(parse_error(replace(scene_with_agent(agent()), "\"speed\": 2.2", "\"speed\": -2.2")),
            "test.json: characters.fox.locomotion[1].speed: must be > 0, got -2.2");
  EXPECT_EQ(parse_error(replace(scene_with_agent(agent()), "\"speed\": 2.2", "\"speed\": \"fast\"")),
            "test.json: characters.fox.locomotion[1].speed: must be a number > 0 or \"auto\"");
  EXPECT_EQ(parse_error(replace(scene_with_agent(agent()), "\"speed\": 2.2", "\"speed\": 1.0")),
            "test.json: characters.fox.locomotion: two clips have the same speed 1 m/s; a blend space needs distinct "
            "speeds");
  EXPECT_EQ(parse_error(replace(scene_with_agent(agent()), "\"fps\": 30", "\"fps\": 0")),
            "test.json: fps: must be in [1, 1000], got 0");
}

TEST(SceneParse, BadPathsAreErrors) {
  auto with_path = [](const std::string& path) {
    return scene_with_agent("{ \"character\": \"fox\", \"path\": " + path + ", " + kSpeed + " }");
  };
  EXPECT_EQ(parse_error(with_path(R"({ "type": "polyline", "points": [[0, 0, 0]] })")),
            "test.json: agents[0].path.points: needs at least 2 points, got 1");
  EXPECT_EQ(parse_error(with_path(R"({ "type": "bezier", "points": [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0], [4, 0, 0]] })")),
            "test.json: agents[0].path.points: a bezier path needs 3n + 1 control points, got 5");
  EXPECT_EQ(parse_error(with_path(R"({ "type": "bezier", "closed": true, "points": [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]] })")),
            "test.json: agents[0].path.closed: a bezier path cannot be closed");
  EXPECT_EQ(parse_error(with_path(R"({ "type": "spline", "points": [[0, 0, 0], [1, 0, 0]] })")),
            "test.json: agents[0].path.type: unknown value 'spline' (expected \"polyline\", \"catmull-rom\", \"bezier\")");
  EXPECT_EQ(parse_error(with_path(R"({ "type": "polyline", "points": [[0, 0, 0], [1, 0]] })")),
            "test.json: agents[0].path.points[1]: must be an array of 3 numbers");
  EXPECT_EQ(parse_error(with_path(R"({ "type": "polyline", "points": [[0, 0, 0], [0, 0, 0]] })")),
            "test.json: agents[0].path.points: the path has zero length");
}

TEST(SceneParse, UnknownClipJointAndCharacterAreErrors) {
  EXPECT_EQ(parse_error(replace(scene_with_agent(agent()), "\"Run\"", "\"Trot\"")),
            "test.json: characters.fox.locomotion[1].clip: unknown clip 'Trot' in Fox.glb");
  EXPECT_EQ(parse_error(scene_with_agent(agent(), ", \"idle\": 7")),
            "test.json: characters.fox.idle: must be an integer in 0..2, got 7");
  EXPECT_EQ(parse_error(scene_with_agent(agent(), ", \"feet\": [\"b_LeftFoot02_018\", \"paw\"]")),
            "test.json: characters.fox.feet[1]: unknown joint 'paw' in Fox.glb");
  EXPECT_EQ(parse_error(scene_with_agent(replace(agent(), "\"fox\"", "\"cat\""))),
            "test.json: agents[0].character: unknown character 'cat'");
  EXPECT_EQ(parse_error(scene_with_agent(agent(", \"layers\": [ { \"clip\": \"Survey\", \"mask\": \"tail\" } ]"))),
            "test.json: agents[0].layers[0].mask: unknown joint 'tail' in Fox.glb");
  EXPECT_EQ(parse_error(scene_with_agent(agent(", \"layers\": [ { \"clip\": \"Sit\" } ]"))),
            "test.json: agents[0].layers[0].clip: unknown clip 'Sit' in Fox.glb");
  // `auto` needs feet.
  EXPECT_EQ(parse_error(replace(scene_with_agent(agent()), "\"speed\": 2.2", "\"speed\": \"auto\"")),
            "test.json: characters.fox.feet: needed by an \"auto\" locomotion speed (missing)");
}

TEST(SceneParse, BadLayersAreErrors) {
  EXPECT_EQ(parse_error(scene_with_agent(agent(", \"layers\": [ { \"clip\": \"Survey\", \"weight\": 1.5 } ]"))),
            "test.json: agents[0].layers[0].weight: must be in [0, 1], got 1.5");
  EXPECT_EQ(parse_error(scene_with_agent(
                agent(", \"layers\": [ { \"clip\": \"Survey\", \"reference\": {\"clip\": \"Walk\", \"time\": 0} } ]"))),
            "test.json: agents[0].layers[0].reference: only an additive layer has a reference");
  std::string seven;
  for (int k = 0; k < 7; ++k) seven += std::string(k ? ", " : "") + "{ \"clip\": \"Survey\", \"weight\": 0.1 }";
  EXPECT_EQ(parse_error(scene_with_agent(agent(", \"layers\": [ " + seven + " ]"))),
            "test.json: agents[0].layers: more than 6 layers (SPEC 9's 8, less the 2 locomotion layers)");
  // Masks: a joint name, or {joint: weight}; layers asking for the same mask share it.
  const Scene s = parse(scene_with_agent(
      agent(", \"layers\": [ { \"clip\": \"Survey\", \"mode\": \"additive\", \"mask\": \"b_Neck_04\" }, "
            "{ \"clip\": \"Survey\", \"weight\": 0.2, \"mask\": {\"b_Neck_04\": 1} }, "
            "{ \"clip\": \"Survey\", \"weight\": 0.2, \"mask\": {\"b_Neck_04\": 0.5, \"b_Head_05\": 1} } ]")));
  ASSERT_EQ(s.agents[0].layers.size(), 3u);
  EXPECT_EQ(s.characters[0].masks.size(), 2u);
  EXPECT_EQ(s.agents[0].layers[0].mask, s.agents[0].layers[1].mask);
  EXPECT_NE(s.agents[0].layers[0].mask, kNoMask);
}

TEST(SceneParse, ModelPathsFollowTheRules) {
  auto with_model = [](const std::string& model) {
    return replace(scene_with_agent(agent()), "\"Fox.glb\"", "\"" + model + "\"");
  };
  EXPECT_EQ(parse_error(with_model("/work/Fox.glb")),
            "test.json: characters.fox.model: '/work/Fox.glb' is an absolute path; model paths are relative to the "
            "scene's folder");
  EXPECT_EQ(parse_error(with_model("file:Fox.glb")),
            "test.json: characters.fox.model: 'file:Fox.glb' has a URI scheme; model paths are relative file paths");
  EXPECT_EQ(parse_error(with_model("https://example.com/Fox.glb")),
            "test.json: characters.fox.model: 'https://example.com/Fox.glb' has a URI scheme; model paths are relative "
            "file paths");
  EXPECT_EQ(parse_error(with_model("Fox.png")), "test.json: characters.fox.model: 'Fox.png' is not a .glb, .gltf or .bvh file");
  EXPECT_EQ(parse_error(with_model("Wolf.glb")), "test.json: characters.fox.model: 'Wolf.glb': no such file");
  EXPECT_EQ(parse_error(with_model("")), "test.json: characters.fox.model: is empty");
  // `..` may reach a sibling folder (a scene is written with its project).
  EXPECT_EQ(parse_error(with_model("../models/Fox.glb")), "");
  // The target must be a regular file: a folder named like a model is refused.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "vkskin_scene_tests";
  std::filesystem::create_directories(dir / "folder.glb");
  try {
    parse_scene(with_model("folder.glb"), "test.json", dir);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "test.json: characters.fox.model: 'folder.glb' is not a regular file");
  }
  // Errors inside the model name the model file.
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "broken.glb") << "glTF nonsense"; }
  try {
    parse_scene(with_model("broken.glb"), "test.json", dir);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("broken.glb: ", 0), 0u) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(SceneParse, MalformedJsonIsAnError) {
  EXPECT_EQ(parse_error("{ \"format\": "), "test.json: parse error at line 1, column 13: syntax error while parsing value - unexpected end of input; expected '[', '{', or a literal");
  EXPECT_EQ(parse_error("[1, 2]"), "test.json: must be an object");
  std::string deep = std::string(40, '[') + std::string(40, ']');
  EXPECT_EQ(parse_error(deep), "test.json: nesting deeper than 16 levels");
}

const std::string kCrowd = R"({ "format": "vkskin-scene/1", "fps": 30,
  "characters": { "fox": { "model": "Fox.glb", "scale": 0.02,
      "locomotion": [ {"clip": "Walk", "speed": 1.0}, {"clip": "Run", "speed": 2.2} ] } },
  "crowd": { "character": "fox", "count": 50, "seed": 7, "area": [200, 100], "path_points": 6, "cruise": [0.8, 3.5] } })";

TEST(SceneParse, CrowdIsTheDocumentedGenerator) {
  const Scene a = parse(kCrowd), b = parse(kCrowd);
  ASSERT_EQ(a.agents.size(), 50u);
  // Same seed, same crowd; the draws as documented (SplitMix64; phase, cruise, then x, z per point).
  SplitMix64 rng{7};
  for (size_t i = 0; i < a.agents.size(); ++i) {
    const Agent& g = a.agents[i];
    EXPECT_EQ(g.phase, b.agents[i].phase);
    EXPECT_EQ(g.path.spec.points, b.agents[i].path.spec.points);
    EXPECT_EQ(g.phase, rng.uniform());
    EXPECT_EQ(g.speed.cruise, 0.8 + (3.5 - 0.8) * rng.uniform());
    ASSERT_EQ(g.path.spec.points.size(), 6u);
    for (const glm::dvec3& p : g.path.spec.points) {
      EXPECT_EQ(p.x, (rng.uniform() - 0.5) * 200.0);
      EXPECT_EQ(p.z, (rng.uniform() - 0.5) * 100.0);
      EXPECT_EQ(p.y, 0.0);
      EXPECT_LE(std::abs(p.x), 100.0);
      EXPECT_LE(std::abs(p.z), 50.0);
    }
    EXPECT_GE(g.speed.cruise, 0.8);
    EXPECT_LE(g.speed.cruise, 3.5);
    EXPECT_EQ(g.path.spec.type, PathType::CatmullRom);
    EXPECT_EQ(g.speed.ramp, Ramp::Sine);
  }
  // SplitMix64's first output for seed 0 (the published reference value).
  SplitMix64 zero{0};
  EXPECT_EQ(zero.next(), 0xE220A8397B1DCDAFull);
  // Another seed, another crowd.
  const Scene c = parse(replace(kCrowd, "\"seed\": 7", "\"seed\": 8"));
  EXPECT_NE(c.agents[0].path.spec.points, a.agents[0].path.spec.points);
}

TEST(SceneParse, CrowdBoundsAreErrors) {
  EXPECT_EQ(parse_error(replace(kCrowd, "\"count\": 50", "\"count\": 100000000")),
            "test.json: crowd.count: must be an integer in 1..1000000, got 100000000");
  EXPECT_EQ(parse_error(replace(kCrowd, "\"count\": 50", "\"count\": 0")),
            "test.json: crowd.count: must be an integer in 1..1000000, got 0");
  EXPECT_EQ(parse_error(replace(kCrowd, "\"count\": 50", "\"count\": 5.5")),
            "test.json: crowd.count: must be an integer in 1..1000000");
  EXPECT_EQ(parse_error(replace(kCrowd, "\"path_points\": 6", "\"path_points\": 1")),
            "test.json: crowd.path_points: must be an integer in 2..256, got 1");
  EXPECT_EQ(parse_error(replace(kCrowd, "[0.8, 3.5]", "[3.5, 0.8]")),
            "test.json: crowd.cruise: must be [lo, hi] with 0.001 <= lo <= hi <= 1000 m/s (SPEC 10's limits)");
  EXPECT_EQ(parse_error(replace(kCrowd, "[200, 100]", "[200, -1]")), "test.json: crowd.area: both sides must be in (0, 1e7] m, got [200, -1]");
  EXPECT_EQ(parse_error(replace(kCrowd, "\"seed\": 7", "\"seed\": -7")),
            "test.json: crowd.seed: must be an integer in 0..18446744073709551615");
}

}  // namespace

namespace {

// Every truncation of a valid scene is an Error with the file's name in front, never a crash or
// another exception (the sanitizer run makes this a memory check too).
TEST(SceneParse, EveryTruncationIsAnError) {
  const std::string text = read_text(oracle("scenes/paths_fox.json"));
  const std::filesystem::path dir = oracle("scenes");
  size_t errors = 0;
  for (size_t n = 0; n < text.size(); n += 7) {
    try {
      parse_scene(text.substr(0, n), "cut.json", dir);
      ADD_FAILURE() << "a scene cut at " << n << " bytes parsed";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("cut.json: ", 0), 0u) << e.what();
      ++errors;
    }
  }
  EXPECT_EQ(errors, (text.size() + 6) / 7);
  // And the whole text parses.
  EXPECT_EQ(parse_scene(text, "whole.json", dir).agents.size(), 4u);
}

}  // namespace

namespace {

TEST(SceneParse, PathMemoryIsBoundedByTheFile) {
  // Crowd: SPEC 10's budget, 64 MiB + 4 KiB per agent + 64 bytes per path point; a 256-point
  // Catmull-Rom path holds about 150 KB of tables, so 100,000 of them are refused early.
  const std::string crowd = R"({ "format": "vkskin-scene/1", "fps": 30,
    "characters": { "fox": { "model": "Fox.glb", "locomotion": [ {"clip": "Walk", "speed": 1.0} ] } },
    "crowd": { "character": "fox", "count": 100000, "seed": 7, "area": [200, 100], "path_points": 256, "cruise": [1, 2] } })";
  const std::string e = parse_error(crowd);
  EXPECT_EQ(e.rfind("test.json: crowd: 100000 agents of 256 path points need about ", 0), 0u) << e;
  EXPECT_NE(e.find(" MiB, more than SPEC 10's budget of 2017 MiB (64 MiB + 4 KiB per agent + 64 bytes per path point; "
                   "seen after 16 agents): lower crowd.count or crowd.path_points"),
            std::string::npos)
      << e;
  // The same crowd with 6-point paths fits it.
  EXPECT_EQ(parse(replace(replace(crowd, "\"path_points\": 256", "\"path_points\": 6"), "100000", "2000")).agents.size(),
            2000u);
  // The tables of explicit paths count against 16 x the file + 64 MiB: a path's table is far
  // larger than its text for a curve, so a file of nothing but short curved paths is refused.
  Path p = build_path({PathType::CatmullRom, {{0, 0, 0}, {30, 0, 1}, {0, 0, 7}, {9, 0, -40}}, false});
  EXPECT_GT(path_bytes(p), 16 * std::string("[[0,0,0],[30,0,1],[0,0,7],[9,0,-40]]").size());
}

}  // namespace
