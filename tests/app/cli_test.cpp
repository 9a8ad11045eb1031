// SPDX-License-Identifier: MIT
// The command line as a user meets it: help, errors (SPEC section 8), eval's JSON shape
// (SPEC section 4), crowd's summary and output file.
#include "cli.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <vector>

using namespace vkskin::cli_test;
namespace fs = std::filesystem;

namespace {

TEST(Cli, HelpOnEveryCommand) {
  for (const char* command : {"", "info", "eval", "crowd", "conform", "bench", "scene", "snapshot", "bake", "merge"}) {
    const CliRun run = run_vkskin(std::string(command) + " --help");
    EXPECT_EQ(run.status, 0) << command;
    EXPECT_NE(run.out.find("Usage"), std::string::npos) << command;
    // Plain text: no NUL or other control byte but the newline (bench's once had both).
    for (unsigned char c : run.out) {
      EXPECT_TRUE(c >= 0x20 || c == '\n') << command << ": byte " << int(c);
      if (!(c >= 0x20 || c == '\n')) break;
    }
  }
  // --layer works on both backends now.
  const CliRun eval = run_vkskin("eval --help");
  EXPECT_EQ(eval.out.find("only in this version"), std::string::npos);
  EXPECT_EQ(eval.out.find("comes later"), std::string::npos);
}

fs::path write_text_file(const std::string& name, const std::string& text) {
  const fs::path path = scratch_dir() / name;
  std::ofstream(path) << text;
  return path;
}

// SPEC 8: info validates as eval does: a rest pose whose world translation overflows float32
// (root scale 10 over a child translation of 3e38) is refused by both (issue 20, class 9).
TEST(Cli, InfoRefusesWhatEvalRefuses) {
  const fs::path file = write_text_file("overflow.gltf", R"({"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}],
      "nodes": [{"scale": [10, 10, 10], "children": [1]}, {"translation": [3e38, 0, 0]}]})");
  expect_one_error(run_vkskin("eval " + quote(file) + " --time 0 --backend cpu"), "overflow.gltf: ");
  expect_one_error(run_vkskin("info " + quote(file)), "overflow.gltf: ");
}

// A clip of 3e38 s is valid; conform's times past its end stay within float32 (issue 20, class 9).
TEST(Cli, ConformOnAClipOfThreeE38Seconds) {
  const fs::path file = write_text_file("long.gltf", R"({"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}],
      "nodes": [{"children": [1]}, {}],
      "buffers": [{"byteLength": 32, "uri": "data:application/octet-stream;base64,AAAAAOaxYX8AAAAAAAAAAAAAAAAAAAAAAACAPwAAAAA="}],
      "bufferViews": [{"buffer": 0, "byteLength": 8}, {"buffer": 0, "byteOffset": 8, "byteLength": 24}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR"},
                    {"bufferView": 1, "componentType": 5126, "count": 2, "type": "VEC3"}],
      "animations": [{"samplers": [{"input": 0, "output": 1}], "channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}}]}]})");
  const CliRun info = run_vkskin("info " + quote(file));
  ASSERT_EQ(info.status, 0) << info.err;
  const CliRun run = run_vkskin("conform " + quote(file));
  EXPECT_EQ(run.status, 0) << run.err;
  EXPECT_EQ(run.err.find("not finite"), std::string::npos) << run.err;
}

TEST(Cli, EvalJsonHasTheSpecShape) {
  const CliRun run = run_vkskin("eval " + model("Fox.glb") + " --clip Walk --time 0.25 --backend cpu");
  ASSERT_EQ(run.status, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j["model"], "Fox.glb");
  EXPECT_EQ(j["clip"], 1);
  EXPECT_EQ(j["clip_name"], "Walk");
  EXPECT_EQ(j["time"], 0.25);
  EXPECT_EQ(j["backend"], "cpu");
  ASSERT_EQ(j["nodes"].size(), 26u);
  EXPECT_EQ(j["nodes"][3]["index"], 3);
  EXPECT_EQ(j["nodes"][3]["world"].size(), 16u);
  ASSERT_EQ(j["primitives"].size(), 1u);
  const nlohmann::json& p = j["primitives"][0];
  EXPECT_EQ(p["vertex_count"], 1728);
  EXPECT_EQ(p["positions"].size(), 3u * 1728u);
  EXPECT_TRUE(p["normals"].is_null());  // Fox has no NORMAL
  for (const char* key : {"node", "mesh", "primitive", "skin"}) EXPECT_TRUE(p[key].is_number_integer()) << key;
}

TEST(Cli, EvalWithoutAnimationGivesRestPoseAndNullClip) {
  const CliRun run = run_vkskin("eval " + model("quad_skin.glb") + " --time 0 --backend cpu");
  ASSERT_EQ(run.status, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_TRUE(j["clip"].is_null());
  EXPECT_TRUE(j["clip_name"].is_null());
  expect_one_error(run_vkskin("eval " + model("quad_skin.glb") + " --clip 0 --time 0 --backend cpu"),
                   "quad_skin.glb");
}

TEST(Cli, EvalAcceptsNegativeTimeAndClampsIt) {
  const CliRun before = run_vkskin("eval " + model("CesiumMan.glb") + " --time -0.2 --backend cpu");
  const CliRun start = run_vkskin("eval " + model("CesiumMan.glb") + " --time 0 --backend cpu");
  ASSERT_EQ(before.status, 0) << before.err;
  ASSERT_EQ(start.status, 0) << start.err;
  const nlohmann::json a = nlohmann::json::parse(before.out), b = nlohmann::json::parse(start.out);
  EXPECT_EQ(a["time"], -0.2);
  EXPECT_EQ(a["nodes"], b["nodes"]);  // CesiumMan's keys start at 0.0417 s: both clamp to the first key
}

// eval streams its JSON piece by piece (no DOM): the text must be exactly what nlohmann's dump()
// prints for the same document (shortest round-trip numbers, "1.0" for integral doubles, dump()'s
// string escaping, keys in SPEC 4 order, one final newline), on both backends, to stdout and --out.
TEST(Cli, EvalStreamsExactlyWhatNlohmannPrints) {
  const fs::path dir = scratch_dir();
  // Names that need escaping, an animation name with a NUL, and a mesh shared by two nodes.
  nlohmann::json d = nlohmann::json::parse(read_text(fs::path(VKSKIN_MODELS_DIR) / "SimpleSkin.gltf"));
  d["nodes"][2]["name"] = std::string("b\"o\\ne\n\t\b\f\r\x01\x1f\x7f \xc3\xa9 \xe2\x80\xa8 \xf0\x9f\x98\x80", 33);
  d["animations"][0]["name"] = std::string("an\0im", 6);
  d["nodes"].push_back({{"mesh", 0}, {"skin", 0}, {"translation", {5.0, -0.0, 1e-7}}});
  d["scenes"][0]["nodes"].push_back(3);
  const fs::path names = dir / "names.gltf";
  std::ofstream(names) << d.dump();
  const std::vector<std::string> cases = {
      model("Fox.glb") + " --clip Walk --time 0.25", model("CesiumMan.glb") + " --time 0.5",
      model("RiggedFigure.glb") + " --time 0.3",     model("SimpleSkin.gltf") + " --time 1.7",
      model("01_01.bvh") + " --time 0.37",           model("quad_skin.glb") + " --time 0",
      quote(names) + " --time 0.5"};
  for (const std::string& c : cases) {
    for (const char* backend : {"cpu", "gpu"}) {
      SCOPED_TRACE(c + " " + backend);
      const CliRun run = run_vkskin("eval " + c + " --backend " + backend);
      ASSERT_EQ(run.status, 0) << run.err;
      const nlohmann::ordered_json j = nlohmann::ordered_json::parse(run.out);
      const std::string reference = j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::strict) + "\n";
      EXPECT_EQ(nlohmann::ordered_json::parse(reference), j);
      EXPECT_TRUE(run.out == reference) << "first difference at byte "
                                        << std::mismatch(run.out.begin(), run.out.end(), reference.begin(),
                                                         reference.end()).first - run.out.begin();
      std::vector<std::string> keys;
      for (const auto& item : j.items()) keys.push_back(item.key());
      EXPECT_EQ(keys, (std::vector<std::string>{"model", "clip", "clip_name", "time", "backend", "nodes", "primitives"}));
      for (const nlohmann::ordered_json& p : j["primitives"]) {
        EXPECT_EQ(p["positions"].size(), 3 * p["vertex_count"].get<size_t>());
      }
      const fs::path out = dir / "pose.json";
      const CliRun to_file = run_vkskin("eval " + c + " --backend " + backend + " --out " + quote(out));
      ASSERT_EQ(to_file.status, 0) << to_file.err;
      EXPECT_TRUE(to_file.out.empty());
      EXPECT_TRUE(read_text(out) == run.out);
    }
  }
  const CliRun run = run_vkskin("eval " + quote(names) + " --time 0.5 --backend cpu");
  const nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j["nodes"][2]["name"], d["nodes"][2]["name"]);
  EXPECT_EQ(j["clip_name"], d["animations"][0]["name"]);
  ASSERT_EQ(j["primitives"].size(), 2u);
  EXPECT_EQ(j["primitives"][0]["positions"], j["primitives"][1]["positions"]);
}

TEST(Cli, EvalOutWritesTheFileAndNothingOnStdout) {
  const fs::path out = scratch_dir() / "pose.json";
  const CliRun run = run_vkskin("eval " + model("RiggedSimple.glb") + " --time 1 --backend cpu --out '" + out.string() + "'");
  ASSERT_EQ(run.status, 0) << run.err;
  EXPECT_TRUE(run.out.empty());
  EXPECT_EQ(nlohmann::json::parse(read_text(out))["nodes"].size(), 5u);
  EXPECT_EQ(std::distance(fs::directory_iterator(out.parent_path()), fs::directory_iterator{}), 1);  // no temp left
}

TEST(Cli, FailuresLeaveNoOutputFile) {
  const fs::path dir = scratch_dir();
  const fs::path bad = dir / "broken.glb";
  std::ofstream(bad, std::ios::binary) << "glTF\x02\0\0\0garbage";
  const fs::path out = dir / "pose.json";
  expect_one_error(run_vkskin("eval '" + bad.string() + "' --time 0 --backend cpu --out '" + out.string() + "'"),
                   "broken.glb");
  expect_one_error(run_vkskin("eval " + model("CesiumMan.glb") + " --clip 3 --time 0 --backend cpu --out '" +
                              out.string() + "'"),
                   "--clip 3");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}), 1);  // only broken.glb
  expect_one_error(run_vkskin("eval " + model("CesiumMan.glb") + " --time 0 --backend cpu --out '" +
                              (dir / "missing" / "pose.json").string() + "'"),
                   "missing/pose.json");
}

TEST(Cli, ErrorsAreOneLineNamingTheFile) {
  expect_one_error(run_vkskin("info /nonexistent/model.glb"), "model.glb");
  expect_one_error(run_vkskin("info " + model("../SOURCES.md")), "SOURCES.md");
  expect_one_error(run_vkskin("eval " + model("CesiumMan.glb") + " --clip nosuch --time 0 --backend cpu"), "nosuch");
  expect_one_error(run_vkskin("eval " + model("CesiumMan.glb") + " --backend cpu"), "--time");
  expect_one_error(run_vkskin("eval " + model("CesiumMan.glb") + " --time 0 --backend metal"), "metal");
  expect_one_error(run_vkskin("crowd --instances 0"), "instances");
  expect_one_error(run_vkskin("frobnicate"), "frobnicate");
  for (const fs::directory_entry& entry : fs::directory_iterator(VKSKIN_CORPUS_DIR)) {
    const CliRun run = run_vkskin("info '" + entry.path().string() + "'");
    if (run.status == 0) continue;  // the corpus also keeps valid regression inputs
    SCOPED_TRACE(entry.path().filename().string());
    expect_one_error(run, entry.path().filename().string());
  }
}

TEST(Cli, MissingVulkanDeviceSuggestsTheCpuBackend) {
  expect_one_error(run_vkskin("eval " + model("CesiumMan.glb") + " --time 0 --device no-such-device-xyz"),
                   "--backend cpu");
}

TEST(Cli, CrowdJsonReportsThroughputAndAPassingCheck) {
  const CliRun run = run_vkskin("crowd --instances 20 --frames 3 --json --validate");
  ASSERT_EQ(run.status, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j["instances"], 20);
  EXPECT_EQ(j["joints_per_instance"], 64);
  EXPECT_EQ(j["vertices_per_instance"], 5000);
  EXPECT_GT(j["frame_ms"]["median"].get<double>(), 0.0);
  EXPECT_GT(j["skinned_vertices_per_s"]["median"].get<double>(), 0.0);
  EXPECT_EQ(j["check"]["cases"], 8);
  EXPECT_EQ(j["check"]["pass"], true);
}

TEST(Cli, CrowdOutWritesTheDocumentedLayout) {
  const fs::path out = scratch_dir() / "crowd.bin";
  for (const char* backend : {"gpu", "cpu"}) {
    const CliRun run = run_vkskin(std::string("crowd --instances 3 --frames 2 --backend ") + backend + " --out '" +
                               out.string() + "'");
    ASSERT_EQ(run.status, 0) << run.err;
    const std::string bytes = read_text(out);
    ASSERT_GE(bytes.size(), 24u);
    EXPECT_EQ(bytes.substr(0, 8), "VKSKVTX1");
    uint32_t header[4];
    std::memcpy(header, bytes.data() + 8, sizeof header);
    EXPECT_EQ(header[0], 3u);
    EXPECT_EQ(header[1], 5000u);
    EXPECT_EQ(header[2], 1u);
    EXPECT_EQ(bytes.size(), 24u + 3u * 5000u * 24u);
  }
}

// A model with morph targets (SPEC 14): the GPU crowd morphs with the weights the CPU reference
// samples (its check passes), and the CPU crowd morphs too (its vertices equal the GPU's).
TEST(Cli, CrowdOfAMorphedModelOnBothBackends) {
  std::string bytes[2];
  const char* backends[2] = {"gpu", "cpu"};
  for (int b = 0; b < 2; ++b) {
    const fs::path out = scratch_dir() / (std::string("morph_crowd_") + backends[b] + ".bin");
    const CliRun run = run_vkskin("crowd " + model("AnimatedMorphCube.glb") + " --instances 5 --frames 2 --validate --backend " +
                                  backends[b] + " --out '" + out.string() + "'");
    ASSERT_EQ(run.status, 0) << run.err;
    if (b == 0) EXPECT_NE(run.out.find("result: PASS"), std::string::npos) << run.out;
    bytes[b] = read_text(out);
  }
  ASSERT_EQ(bytes[0].size(), bytes[1].size());
  ASSERT_GT(bytes[0].size(), 24u);
  const size_t floats = (bytes[0].size() - 24) / 4;
  std::vector<float> gpu(floats), cpu(floats);
  std::memcpy(gpu.data(), bytes[0].data() + 24, 4 * floats);
  std::memcpy(cpu.data(), bytes[1].data() + 24, 4 * floats);
  double worst = 0.0;
  for (size_t k = 0; k < floats; ++k) worst = std::max(worst, std::abs(double(gpu[k]) - double(cpu[k])) / (1.0 + std::abs(double(cpu[k]))));
  EXPECT_LT(worst, 1e-5) << "GPU and CPU crowd vertices of a morphed model differ";
}

TEST(Cli, CrowdOnAFileAndOnTheCpu) {
  const CliRun gpu = run_vkskin("crowd " + model("CesiumMan.glb") + " --instances 8 --frames 2 --dqs --validate");
  ASSERT_EQ(gpu.status, 0) << gpu.err;
  EXPECT_NE(gpu.out.find("result: PASS"), std::string::npos) << gpu.out;
  const CliRun cpu = run_vkskin("crowd --instances 2 --frames 2 --backend cpu");
  ASSERT_EQ(cpu.status, 0) << cpu.err;
  EXPECT_NE(cpu.out.find("skinned vertices/s"), std::string::npos);
}

// Chain a -> b -> c (b at b_translation from a, c at c_translation from b), no animation; then
// `eval --ik` of one two_bone request on a, b, c with `fields` added, its nodes' JSON.
fs::path chain_model(const fs::path& dir, const std::string& b_translation, const std::string& c_translation) {
  const fs::path model = dir / "chain.gltf";
  std::ofstream(model) << R"({"asset": {"version": "2.0"}, "nodes": [
    {"name": "a", "children": [1]}, {"name": "b", "translation": )" + b_translation + R"(, "children": [2]},
    {"name": "c", "translation": )" + c_translation + "}]}";
  return model;
}

// `eval MODEL --time 0 --ik REQUEST` on one backend: its nodes' JSON.
nlohmann::json eval_ik_nodes(const fs::path& model, const fs::path& request, const char* backend) {
  const CliRun run = run_vkskin("eval " + quote(model) + " --time 0 --validate --backend " + backend + " --ik " + quote(request));
  EXPECT_EQ(run.status, 0) << run.err;
  return nlohmann::json::parse(run.out.empty() ? "{}" : run.out)["nodes"];
}

nlohmann::json chain_ik_nodes(const fs::path& model, const std::string& fields, const char* backend) {
  const fs::path request = model.parent_path() / "req.json";
  std::ofstream(request) << R"({"ik": [{"type": "two_bone", "start": "a", "mid": "b", "end": "c", "mid_axis": [0, 0, 1], )" +
                                fields + "}]}";
  return eval_ik_nodes(model, request, backend);
}

// Every element of the GPU's world matrices within `bound` of the CPU's, node by node.
void expect_worlds_near(const nlohmann::json& gpu, const nlohmann::json& cpu, double bound) {
  ASSERT_EQ(gpu.size(), cpu.size());
  for (size_t n = 0; n < cpu.size(); ++n) {
    for (size_t i = 0; i < 16; ++i) {
      EXPECT_NEAR(gpu[n]["world"][i].get<double>(), cpu[n]["world"][i].get<double>(), bound) << n << " " << i;
    }
  }
}

// A pole's length does not matter (SPEC 13 uses its direction); the GPU once took a tiny one as
// given, its float32 cross product underflowed to zero and the pole's turn (R2) was skipped.
TEST(Cli, IkPoleOfAnyLengthGivesTheCpuPoseOnTheGpu) {
  const fs::path model = chain_model(scratch_dir(), "[0, 1, 0]", "[0, 1, 0]");
  const auto world_of = [&](const std::string& pole, const char* backend) {
    return chain_ik_nodes(model, R"("target": [1, 1, 0], "pole": )" + pole, backend)[1]["world"];
  };
  const nlohmann::json unit = world_of("[0, 0, 1]", "cpu");
  ASSERT_EQ(unit.size(), 16u);
  // The pole +z turns the elbow off the xy plane.
  EXPECT_GT(std::abs(unit[14].get<double>()), 0.5);
  for (const char* pole : {"[0, 0, 1e-30]", "[0, 0, 1e6]"}) {
    for (const char* backend : {"cpu", "gpu"}) {
      SCOPED_TRACE(std::string(pole) + " " + backend);
      const nlohmann::json w = world_of(pole, backend);
      ASSERT_EQ(w.size(), 16u);
      for (size_t i = 0; i < 16; ++i) EXPECT_NEAR(w[i].get<double>(), unit[i].get<double>(), 1e-5) << i;
    }
  }
}

// A target far beyond reach with soften in [0.9, 1) leaves the softened chain straight to within
// ~1e-10 (L - d' = ds 81 / (a + 3)^4). A float cos_new = (l1^2 + l2^2 - d'^2) / (2 l1 l2) keeps
// 1 + cos_new only to ~1e-7, and the half angle sqrt(0.5 (1 + c)) turned that into ~5e-4 rad at
// the knee (3.9e-4 in the mid's world matrix, 30x SPEC 6); shaders/ik.glsl now takes 1 + cos_new
// from the gap itself.
TEST(Cli, IkSoftenedTargetFarBeyondReachGivesTheCpuPoseOnTheGpu) {
  const fs::path model = chain_model(scratch_dir(), "[0, 0.41, 0]", "[0.37, 0, 0]");
  for (const char* soften : {"0.99", "0.9975"}) {
    SCOPED_TRACE(soften);
    const std::string fields = R"("target": [0.3, 3.0, 0.2], "soften": )" + std::string(soften);
    const nlohmann::json cpu = chain_ik_nodes(model, fields, "cpu"), gpu = chain_ik_nodes(model, fields, "gpu");
    ASSERT_EQ(gpu.size(), 3u);
    // SPEC 6: 1e-5 (1 + largest |translation|), the chain reaching towards (0.3, 3, 0.2).
    expect_worlds_near(gpu, cpu, 1.8e-5);
  }
}

// A leg animated nearly straight (its bones 8e-4 rad from a line): the law of cosines' 1 + cos of
// the pose's knee (~3e-7) is lost to float rounding, whose square root turned the knee's old angle
// by ~1e-4 rad on the GPU (conform --ik random on the Fox, W1 and BrainStem); shaders/ik.glsl now
// takes that angle from the bones' cross and dot products.
TEST(Cli, IkOnANearlyStraightPoseGivesTheCpuPoseOnTheGpu) {
  const fs::path model = chain_model(scratch_dir(), "[0, 0.41, 0]", "[0.0003, 0.37, 0]");
  for (const char* fields : {R"("target": [0.3, 0.5, 0.2], "soften": 0.5)", R"("target": [0.5, 0.4, -0.1])"}) {
    SCOPED_TRACE(fields);
    const nlohmann::json cpu = chain_ik_nodes(model, fields, "cpu"), gpu = chain_ik_nodes(model, fields, "gpu");
    ASSERT_EQ(gpu.size(), 3u);
    // SPEC 6: 1e-5 (1 + largest |translation|).
    expect_worlds_near(gpu, cpu, 1.5e-5);
  }
}


// A chain 1.5 m from the origin with bones of 2.0 and 1.5 mm, its start turned 30 degrees about
// z, and targets 2.4 mm from its start. Every joint position is a float exactly (the first bone
// lies on the start's rotation axis, the mid turns back), so the float pose is the exact one. The
// kernel took a target (and the bones) into the start's space as R^-1 p + the inverse's
// translation, two terms of 1.5 m cancelling to 2.4 mm, which left ~1e-7 m of rounding: ~4e-5
// rad in the direction to the target. shaders/ik.glsl now rotates p - t (exact here).
TEST(Cli, IkTargetNearAJointFarFromTheOriginGivesTheCpuPoseOnTheGpu) {
  const fs::path dir = scratch_dir();
  const fs::path model = dir / "far_chain.gltf";
  std::ofstream(model) << R"({"asset": {"version": "2.0"}, "nodes": [
    {"name": "a", "translation": [1.5, 0.25, 0], "rotation": [0, 0, 0.25881904510252076, 0.96592582628906829], "children": [1]},
    {"name": "b", "translation": [0, 0, 0.001953125], "rotation": [0, 0, -0.25881904510252076, 0.96592582628906829],
     "children": [2]}, {"name": "c", "translation": [0.00146484375, 0, 0]}]})";
  const char* requests[] = {
      R"({"type": "two_bone", "start": "a", "mid": "b", "end": "c", "mid_axis": [0, -1, 0],
          "target": [1.4990234375, 0.2509765625, 0.001953125], "pole": [0, 0, 1]})",
      R"({"type": "aim", "joint": "a", "target": [1.5009765625, 0.251953125, -0.0009765625], "up": [0, 0, 1]})"};
  const CliRun plain = run_vkskin("eval " + quote(model) + " --time 0 --backend cpu");
  ASSERT_EQ(plain.status, 0) << plain.err;
  const nlohmann::json rest = nlohmann::json::parse(plain.out)["nodes"];
  for (const char* r : requests) {
    SCOPED_TRACE(r);
    const fs::path request = dir / "far_req.json";
    std::ofstream(request) << R"({"ik": [)" << r << "]}";
    const nlohmann::json cpu = eval_ik_nodes(model, request, "cpu"), gpu = eval_ik_nodes(model, request, "gpu");
    ASSERT_EQ(cpu.size(), 3u);
    // The request turns the start.
    double turned = 0.0;
    for (size_t i = 0; i < 9; ++i) turned = std::max(turned, std::abs(cpu[0]["world"][i].get<double>() - rest[0]["world"][i].get<double>()));
    EXPECT_GT(turned, 0.1);
    // SPEC 6: 1e-5 (1 + largest |translation|) = 2.5e-5.
    expect_worlds_near(gpu, cpu, 2.5e-5);
  }
}

// An aim whose target lies 0.16 degrees from straight behind `forward` (sin 2.8e-3): the shortest
// arc's 1 + cos (4e-6) and its axis, the cross product of nearly opposite vectors, were both
// float sums that cancel, off by ~1e-7 absolute: 7e-5 rad in the turn on the GPU, 2.3x SPEC 6
// (conform Animation_Skin_06.glb --ik random --seed 18). shaders/ik.glsl now takes them from
// h = u/|u| + v/|v| (exact where u and v nearly cancel): cross(u/|u|, h) and |h|^2 / 2.
TEST(Cli, IkAimAtATargetNearlyBehindGivesTheCpuPoseOnTheGpu) {
  const fs::path dir = scratch_dir();
  const fs::path model = chain_model(dir, "[0, 0.3, 0]", "[0, 0.3, 0]");
  const fs::path request = dir / "behind_req.json";
  for (const char* target : {"[0.0028, 0.0012, -1.07]", "[-0.0009, 0.0025, -0.6]"}) {
    SCOPED_TRACE(target);
    std::ofstream(request) << R"({"ik": [{"type": "aim", "joint": "a", "forward": [0, 0, 1], "up": [0, 1, 0],
                                "pole": [0.3, 1, 0.2], "target": )" << target << "}]}";
    const nlohmann::json cpu = eval_ik_nodes(model, request, "cpu"), gpu = eval_ik_nodes(model, request, "gpu");
    ASSERT_EQ(cpu.size(), 3u);
    // The aim turns a about half a turn: its z axis (world[8..10]) points along the target.
    EXPECT_LT(cpu[0]["world"][10].get<double>(), -0.99);
    // SPEC 6: 1e-5 (1 + largest |translation|), translations within 0.6 of the origin.
    expect_worlds_near(gpu, cpu, 1.6e-5);
  }
}

}  // namespace

// Two nodes with the same mesh and skin: two primitives in SPEC 4 order, one decoded mesh, and
// identical skinned results (SPEC 3 ignores the node's own transform).
TEST(Cli, NodesSharingAMeshAndSkinAreTwoPrimitives) {
  const fs::path dir = scratch_dir();
  nlohmann::json d = nlohmann::json::parse(read_text(fs::path(VKSKIN_MODELS_DIR) / "SimpleSkin.gltf"));
  d["nodes"].push_back({{"mesh", 0}, {"skin", 0}, {"translation", {5.0, 0.0, 0.0}}});
  d["scenes"][0]["nodes"].push_back(3);
  const fs::path path = dir / "shared.gltf";
  std::ofstream(path) << d.dump();
  const CliRun info = run_vkskin("info " + quote(path));
  ASSERT_EQ(info.status, 0) << info.err;
  EXPECT_NE(info.out.find("skinned primitives: 2 (1 distinct meshes)"), std::string::npos) << info.out;
  for (const char* backend : {"cpu", "gpu"}) {
    const CliRun eval = run_vkskin("eval " + quote(path) + " --time 0.5 --backend " + backend);
    ASSERT_EQ(eval.status, 0) << eval.err;
    const nlohmann::json prims = nlohmann::json::parse(eval.out)["primitives"];
    ASSERT_EQ(prims.size(), 2u);
    EXPECT_EQ(prims[0]["node"], 0);
    EXPECT_EQ(prims[1]["node"], 3);
    EXPECT_EQ(prims[0]["positions"], prims[1]["positions"]) << backend;
  }
}

// conform with layer stacks (SPEC 9): random stacks (same seed, same report), an explicit stack,
// and their command-line errors.
TEST(Cli, ConformLayerStacks) {
  const CliRun random = run_vkskin("conform " + model("Fox.glb") + " --layers random --seed 5 --validate");
  ASSERT_EQ(random.status, 0) << random.err;
  EXPECT_NE(random.out.find("24 layer stacks"), std::string::npos) << random.out;
  EXPECT_NE(random.out.find("result: PASS"), std::string::npos) << random.out;
  const CliRun again = run_vkskin("conform " + model("Fox.glb") + " --layers random --seed 5");
  const CliRun other = run_vkskin("conform " + model("Fox.glb") + " --layers random --seed 6");
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_EQ(random.out, again.out);
  EXPECT_NE(random.out, other.out);
  const CliRun stack = run_vkskin("conform --layer '0@0.3*0.6' --layer '0*0.5+additive~clavicle_l' --dqs");
  ASSERT_EQ(stack.status, 0) << stack.err;
  EXPECT_NE(stack.out.find("11 layer stacks"), std::string::npos) << stack.out;
  expect_one_error(run_vkskin("conform --layers shuffled"), "--layers");
  expect_one_error(run_vkskin("conform --layer 0 --clip 0"), "--clip");
  expect_one_error(run_vkskin("conform --layer '0*2'"), "error: W1: --layer '0*2': weight");
  expect_one_error(run_vkskin("conform --layers random --seed x"), "--seed");
}

// crowd --layer: one stack for every character with the crowd's time offsets. The GPU frame's
// check against cpu::sample_layer_stack passes, the GPU and CPU backends write the same vertices
// within SPEC 6, and the stack changes the pose.
TEST(Cli, CrowdWithALayerStack) {
  const std::string stack = " --layer '0*0.6' --layer '0@0.5*0.4' --layer '0@1+additive~clavicle_l'";
  const CliRun checked = run_vkskin("crowd --instances 16 --frames 2 --check 16 --json --validate" + stack);
  ASSERT_EQ(checked.status, 0) << checked.err;
  const nlohmann::json j = nlohmann::json::parse(checked.out);
  EXPECT_TRUE(j.at("check").at("pass").get<bool>()) << checked.out;
  auto vertices = [&](const std::string& args) {
    const fs::path out = scratch_dir() / "layered.bin";
    const CliRun run = run_vkskin("crowd --instances 3 --frames 2 --check 0 --out '" + out.string() + "'" + args);
    EXPECT_EQ(run.status, 0) << run.err;
    const std::string bytes = read_text(out);
    std::vector<float> v((bytes.size() - 24) / 4);
    if (bytes.size() >= 24) std::memcpy(v.data(), bytes.data() + 24, v.size() * 4);
    return v;
  };
  const std::vector<float> gpu = vertices(stack), cpu = vertices(stack + " --backend cpu"), plain = vertices("");
  ASSERT_EQ(gpu.size(), 3u * 5000u * 6u);
  ASSERT_EQ(cpu.size(), gpu.size());
  double error = 0.0, moved = 0.0;
  for (size_t k = 0; k < gpu.size(); ++k) {
    error = std::max(error, double(std::abs(gpu[k] - cpu[k])));
    moved = std::max(moved, double(std::abs(gpu[k] - plain[k])));
  }
  EXPECT_LE(error, 1e-4);  // normals' tolerance; positions are within a few 1e-6 of it
  EXPECT_GT(moved, 1e-2);
  expect_one_error(run_vkskin("crowd --layer 0 --clip 0"), "--clip");
  expect_one_error(run_vkskin("crowd --layer '0*1.5'"), "error: W1: --layer '0*1.5': weight");
}
