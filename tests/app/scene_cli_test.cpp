// SPDX-License-Identifier: MIT
// `vkskin eval SCENE.json --frame N` (SPEC 10) on both backends against the independent float64
// results in data/oracle/scenes (every sampled frame, every agent), and the command-line rules of
// `eval` on scenes and of `vkskin scene` (--agents ranges, --out, --json keys).
#include "oracle_data.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

using namespace vkskin::cli_test;
namespace fs = std::filesystem;

namespace {

// The oracle README: positions within 1e-4 x model size x agent scale, matrices' 3x3 parts 1e-4
// relative to the node's own scale; scalars (distance, speed, phase, weights) are held to 1e-4 too.
constexpr double kOracleTolerance = 1e-4;

std::string oracle_scene() { return quote(oracle("scenes/paths_fox.json")); }

struct Worst {
  double matrix = 0, translation = 0, position = 0, scalar = 0;
};

void compare_matrix(const nlohmann::ordered_json& got, const float* want, double size, Worst& w) {
  ASSERT_EQ(got.size(), 16u);
  double scale = 0.0;
  for (int col = 0; col < 3; ++col) {
    double len2 = 0.0;
    for (int row = 0; row < 3; ++row) len2 += double(want[4 * col + row]) * want[4 * col + row];
    scale = std::max(scale, std::sqrt(len2));
  }
  for (int k = 0; k < 16; ++k) {
    const double d = std::abs(got[size_t(k)].get<double>() - double(want[k]));
    const bool rotation = k % 4 < 3 && k / 4 < 3;
    EXPECT_TRUE(std::isfinite(d));
    if (rotation) {
      w.matrix = std::max(w.matrix, d / scale);
    } else {
      w.translation = std::max(w.translation, d / size);
    }
  }
}

Worst check_frame(const nlohmann::json& manifest, const std::vector<float>& data, const nlohmann::json& frame,
                  const std::string& backend) {
  Worst w;
  const uint64_t n = frame.at("frame").get<uint64_t>();
  SCOPED_TRACE(backend + " frame " + std::to_string(n));
  const CliRun run = run_vkskin("eval " + oracle_scene() + " --frame " + std::to_string(n) + " --backend " + backend);
  EXPECT_EQ(run.status, 0) << run.err;
  if (run.status != 0) return w;
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(run.out);
  // SPEC 10's keys, in its order.
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  EXPECT_EQ(keys, (std::vector<std::string>{"scene", "frame", "time", "agents"}));
  EXPECT_EQ(j.at("scene"), "paths_fox.json");
  EXPECT_EQ(j.at("frame").get<uint64_t>(), n);
  EXPECT_DOUBLE_EQ(j.at("time").get<double>(), frame.at("time").get<double>());
  const nlohmann::ordered_json& agents = j.at("agents");
  EXPECT_EQ(agents.size(), frame.at("agents").size());
  const size_t nodes = manifest["characters"]["fox"].at("node_count").get<size_t>();
  for (const nlohmann::json& ea : frame.at("agents")) {
    const size_t i = ea.at("agent").get<size_t>();
    if (i >= agents.size()) break;
    const nlohmann::ordered_json& a = agents[i];
    SCOPED_TRACE("agent " + std::to_string(i));
    std::vector<std::string> agent_keys;
    for (const auto& [k, v] : a.items()) agent_keys.push_back(k);
    EXPECT_EQ(agent_keys, (std::vector<std::string>{"agent", "world", "distance", "speed", "phase", "weights", "nodes",
                                                    "primitives"}));
    EXPECT_EQ(a.at("agent").get<size_t>(), i);
    const double size = ea.at("size").get<double>();
    std::vector<float> world(16);
    for (size_t k = 0; k < 16; ++k) world[k] = float(ea["world"][k].get<double>());
    compare_matrix(a.at("world"), world.data(), size, w);
    double phase = std::abs(a.at("phase").get<double>() - ea.at("phase").get<double>());
    phase = std::min(phase, 1.0 - phase);
    w.scalar = std::max({w.scalar, std::abs(a.at("distance").get<double>() - ea.at("distance").get<double>()),
                         std::abs(a.at("speed").get<double>() - ea.at("speed").get<double>()), phase});
    // Every locomotion clip (and idle) with its weight, zeros included.
    EXPECT_EQ(a.at("weights").size(), ea.at("weights").size());
    for (const auto& [name, value] : ea.at("weights").items()) {
      EXPECT_TRUE(a.at("weights").contains(name)) << name;
      if (!a.at("weights").contains(name)) continue;
      w.scalar = std::max(w.scalar, std::abs(a["weights"][name].get<double>() - value.get<double>()));
    }
    const nlohmann::ordered_json& got_nodes = a.at("nodes");
    EXPECT_EQ(got_nodes.size(), nodes);
    const float* nw = record(data, ea.at("node_world"), nodes * 16);
    for (size_t k = 0; k < nodes && k < got_nodes.size(); ++k) {
      EXPECT_EQ(got_nodes[k].at("index").get<size_t>(), k);
      compare_matrix(got_nodes[k].at("world"), nw + 16 * k, size, w);
    }
    const nlohmann::ordered_json& prims = a.at("primitives");
    EXPECT_EQ(prims.size(), ea.at("positions").size());
    for (size_t p = 0; p < prims.size() && p < ea.at("positions").size(); ++p) {
      const nlohmann::ordered_json& pos = prims[p].at("positions");
      const size_t count = prims[p].at("vertex_count").get<size_t>();
      EXPECT_EQ(pos.size(), 3 * count);
      const float* want = record(data, ea["positions"][p], 3 * count);
      for (size_t v = 0; v < count; ++v) {
        double d2 = 0.0;
        for (size_t c = 0; c < 3; ++c) {
          const double d = pos[3 * v + c].get<double>() - want[3 * v + c];
          d2 += d * d;
        }
        w.position = std::max(w.position, std::sqrt(d2) / size);
      }
      EXPECT_EQ(prims[p].at("normals").is_null(), ea["normals"][p].is_null());
    }
  }
  return w;
}

void check_backend(const std::string& backend) {
  const nlohmann::json manifest = nlohmann::json::parse(read_text(oracle("scenes/expected_paths_fox/manifest.json")));
  const std::vector<float> data = read_floats(oracle("scenes/expected_paths_fox/data.bin"));
  Worst worst;
  size_t frames = 0;
  for (const nlohmann::json& fr : manifest.at("frames")) {
    const Worst w = check_frame(manifest, data, fr, backend);
    worst.matrix = std::max(worst.matrix, w.matrix);
    worst.translation = std::max(worst.translation, w.translation);
    worst.position = std::max(worst.position, w.position);
    worst.scalar = std::max(worst.scalar, w.scalar);
    ++frames;
  }
  EXPECT_GE(frames, 9u);
  EXPECT_LE(worst.matrix, kOracleTolerance);
  EXPECT_LE(worst.translation, kOracleTolerance);
  EXPECT_LE(worst.position, kOracleTolerance);
  EXPECT_LE(worst.scalar, kOracleTolerance);
  std::printf("[ scene oracle, eval --backend %s ] %zu frames x 4 agents; worst: 3x3 %.2e, translation %.2e x size, "
              "positions %.2e x size, distance/speed/phase/weights %.2e\n",
              backend.c_str(), frames, worst.matrix, worst.translation, worst.position, worst.scalar);
}

TEST(SceneEval, OracleOnTheCpuBackend) { check_backend("cpu"); }
TEST(SceneEval, OracleOnTheGpuBackend) { check_backend("gpu"); }

TEST(SceneEval, AgentsRangeIsHalfOpen) {
  const CliRun run = run_vkskin("eval " + oracle_scene() + " --frame 30 --backend cpu --agents 1:3");
  ASSERT_EQ(run.status, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  ASSERT_EQ(j.at("agents").size(), 2u);
  EXPECT_EQ(j["agents"][0].at("agent").get<int>(), 1);
  EXPECT_EQ(j["agents"][1].at("agent").get<int>(), 2);
  const CliRun all = run_vkskin("eval " + oracle_scene() + " --frame 30 --backend cpu --agents 0:4");
  ASSERT_EQ(all.status, 0) << all.err;
  EXPECT_EQ(nlohmann::json::parse(all.out).at("agents").size(), 4u);
}

TEST(SceneEval, AgentsRangeErrors) {
  const std::string base = "eval " + oracle_scene() + " --frame 3 --backend cpu --agents ";
  expect_one_error(run_vkskin(base + "2:2"), "--agents '2:2': A must be below B");
  expect_one_error(run_vkskin(base + "3:1"), "A must be below B");
  expect_one_error(run_vkskin(base + "0:5"), "B is past the last agent: the scene has 4 agents");
  expect_one_error(run_vkskin(base + "4:5"), "B is past the last agent");
  expect_one_error(run_vkskin(base + "1"), "expected A:B");
  expect_one_error(run_vkskin(base + "-1:2"), "decimal integers");
  expect_one_error(run_vkskin(base + "0x1:2"), "decimal integers");
  expect_one_error(run_vkskin(base + "1:"), "decimal integers");
  expect_one_error(run_vkskin(base + "01:2"), "decimal integers");
  // The message names the scene file.
  const CliRun run = run_vkskin(base + "9:10");
  EXPECT_NE(run.err.find("paths_fox.json: --agents"), std::string::npos) << run.err;
  EXPECT_TRUE(run.out.empty());
}

TEST(SceneEval, FrameAndTimeRules) {
  expect_one_error(run_vkskin("eval " + oracle_scene() + " --backend cpu"), "--frame: is required for a scene");
  expect_one_error(run_vkskin("eval " + oracle_scene() + " --time 1 --frame 3 --backend cpu"), "--time");
  expect_one_error(run_vkskin("eval " + oracle_scene() + " --frame 1.5 --backend cpu"), "--frame");
  expect_one_error(run_vkskin("eval " + oracle_scene() + " --frame -1 --backend cpu"), "--frame");
  expect_one_error(run_vkskin("eval " + model("Fox.glb") + " --time 0.5 --frame 3 --backend cpu"), "only for a scene");
  expect_one_error(run_vkskin("eval " + model("Fox.glb") + " --backend cpu"), "--time is required");
  // SPEC 10: frames past 2^24 are refused before any work (the GPU used to replay 2^32 frames
  // into one submit, time out after 60 s and free what lavapipe still ran: SIGSEGV).
  for (const char* backend : {"cpu", "gpu"}) {
    expect_one_error(run_vkskin("eval " + oracle_scene() + " --frame 4294967294 --agents 0:1 --backend " + backend),
                     "paths_fox.json: --frame 4294967294: beyond SPEC 10's limit of 2^24 = 16777216 frames");
  }
  // The last frame allowed, on the CPU (cheap: the phase is closed form between the ramps).
  const CliRun last = run_vkskin("eval " + oracle_scene() + " --frame 16777216 --agents 0:1 --backend cpu");
  EXPECT_EQ(last.status, 0) << last.err;
}

TEST(SceneEval, OutFileAndNoPartialOutput) {
  const fs::path dir = scratch_dir();
  const fs::path out = dir / "frame.json";
  const CliRun ok = run_vkskin("eval " + oracle_scene() + " --frame 12 --backend cpu --agents 3:4 --out " + quote(out));
  ASSERT_EQ(ok.status, 0) << ok.err;
  EXPECT_TRUE(ok.out.empty());
  EXPECT_EQ(nlohmann::json::parse(read_text(out)).at("agents").size(), 1u);
  const fs::path bad = dir / "bad.json";
  expect_one_error(run_vkskin("eval " + oracle_scene() + " --frame 12 --backend cpu --agents 3:9 --out " + quote(bad)),
                   "--agents");
  EXPECT_FALSE(fs::exists(bad));
}

TEST(SceneCommand, JsonKeysFootSlideAndCheck) {
  const CliRun run = run_vkskin("scene " + oracle_scene() + " --frames 40 --check 4 --json");
  ASSERT_EQ(run.status, 0) << run.err;
  EXPECT_TRUE(run.err.empty()) << run.err;  // no progress bar when stderr is not a terminal
  const nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_EQ(j.at("agents").get<int>(), 4);
  EXPECT_EQ(j.at("frames").get<int>(), 40);
  for (const char* stage : {"agents", "sample", "compose", "skin"}) {
    EXPECT_TRUE(j.at("stage_ms").contains(stage)) << stage;
    EXPECT_GE(j["stage_ms"][stage].at("median").get<double>(), 0.0);
  }
  for (const char* key : {"median_mps", "p95_mps", "median_fraction", "p95_fraction"}) {
    EXPECT_TRUE(j.at("foot_slide").contains(key)) << key;
    EXPECT_GE(j["foot_slide"][key].get<double>(), 0.0);
  }
  EXPECT_LE(j["foot_slide"]["median_mps"].get<double>(), j["foot_slide"]["p95_mps"].get<double>());
  // 40 frames give 39 samples per foot at most (a sample needs the next frame): 4 agents x 2 feet.
  EXPECT_GT(j["foot_slide"]["samples"].get<int>(), 0);
  EXPECT_LE(j["foot_slide"]["samples"].get<int>(), 4 * 2 * 39);
  EXPECT_TRUE(j.at("check").at("pass").get<bool>());
  EXPECT_TRUE(j.at("agent_state").at("pass").get<bool>());
  EXPECT_GT(j.at("skinned_vertices_per_s").at("median").get<double>(), 0.0);
}

TEST(SceneCommand, BothBackendsMeasureTheSameFootSlide) {
  const CliRun gpu = run_vkskin("scene " + oracle_scene() + " --frames 60 --check 0 --json");
  const CliRun cpu = run_vkskin("scene " + oracle_scene() + " --frames 60 --backend cpu --json");
  ASSERT_EQ(gpu.status, 0) << gpu.err;
  ASSERT_EQ(cpu.status, 0) << cpu.err;
  const nlohmann::json g = nlohmann::json::parse(gpu.out).at("foot_slide");
  const nlohmann::json c = nlohmann::json::parse(cpu.out).at("foot_slide");
  EXPECT_EQ(g.at("samples"), c.at("samples"));
  EXPECT_NEAR(g.at("median_mps").get<double>(), c.at("median_mps").get<double>(), 1e-3);
  EXPECT_NEAR(g.at("p95_mps").get<double>(), c.at("p95_mps").get<double>(), 1e-3);
}

TEST(SceneCommand, OutWritesTheCrowdLayout) {
  const fs::path dir = scratch_dir();
  const fs::path out = dir / "scene.bin";
  const CliRun run = run_vkskin("scene " + oracle_scene() + " --frames 5 --check 1 --out " + quote(out));
  ASSERT_EQ(run.status, 0) << run.err;
  const std::string bytes = read_text(out);
  ASSERT_GE(bytes.size(), 24u);
  EXPECT_EQ(bytes.substr(0, 8), "VKSKVTX1");
  uint32_t header[4];
  std::memcpy(header, bytes.data() + 8, 16);
  EXPECT_EQ(header[0], 4u);     // agents
  EXPECT_EQ(header[1], 1728u);  // Fox's vertices
  EXPECT_EQ(header[2], 0u);     // Fox has no normals
  EXPECT_EQ(bytes.size(), 24u + 4u * 1728u * 12u);
}

TEST(SceneCommand, Errors) {
  expect_one_error(run_vkskin("scene " + oracle_scene() + " --frames 0"), "--frames");
  expect_one_error(run_vkskin("scene " + quote(oracle("scenes/missing.json"))), "missing.json");
  const CliRun run = run_vkskin("bogus");
  EXPECT_NE(run.err.find("scene"), std::string::npos) << run.err;  // listed among the commands
}

}  // namespace

namespace vkskin::cli_test {
namespace {

std::string fox_paths() { return quote(fs::path(VKSKIN_SCENES_DIR) / "fox_paths.json"); }

}  // namespace

// SPEC 13: eval SCENE --frame N reports each locked foot (joint, locked, weight) on both
// backends, the GPU's device-stepped state equal to the reference's; frame 46 has one leg
// locked and one releasing in fox_paths' agent 0.
TEST(SceneFootLock, EvalReportsTheFeetOnBothBackends) {
  const CliRun cpu = run_vkskin("eval " + fox_paths() + " --frame 46 --backend cpu");
  const CliRun gpu = run_vkskin("eval " + fox_paths() + " --frame 46 --backend gpu");
  ASSERT_EQ(cpu.status, 0) << cpu.err;
  ASSERT_EQ(gpu.status, 0) << gpu.err;
  const nlohmann::json c = nlohmann::json::parse(cpu.out), g = nlohmann::json::parse(gpu.out);
  ASSERT_EQ(c.at("agents").size(), 4u);
  size_t locked = 0, fading = 0;
  for (size_t a = 0; a < 4; ++a) {
    const nlohmann::json& cf = c["agents"][a].at("feet");
    const nlohmann::json& gf = g["agents"][a].at("feet");
    ASSERT_EQ(cf.size(), 2u);
    ASSERT_EQ(gf.size(), 2u);
    EXPECT_EQ(cf[0].at("joint"), "b_LeftFoot02_018");
    EXPECT_EQ(cf[1].at("joint"), "b_RightFoot02_022");
    for (size_t f = 0; f < 2; ++f) {
      EXPECT_EQ(cf[f].at("locked"), gf[f].at("locked")) << a << " " << f;
      EXPECT_NEAR(cf[f].at("weight").get<double>(), gf[f].at("weight").get<double>(), 1e-5) << a << " " << f;
      const double w = cf[f]["weight"].get<double>();
      locked += cf[f]["locked"].get<bool>() ? 1 : 0;
      fading += !cf[f]["locked"].get<bool>() && w > 0.0 && w < 1.0 ? 1 : 0;
    }
  }
  EXPECT_GT(locked, 0u);
  EXPECT_GT(fading, 0u);
  // A scene without foot_lock has no "feet".
  const CliRun plain = run_vkskin("eval " + oracle_scene() + " --frame 3 --backend cpu --agents 0:1");
  ASSERT_EQ(plain.status, 0) << plain.err;
  EXPECT_FALSE(nlohmann::json::parse(plain.out)["agents"][0].contains("feet"));
}

// vkskin scene reports SPEC 10's foot slide with and without locking from the same run, and the
// locked median is SPEC 13's target.
TEST(SceneFootLock, SceneReportsFootSlideWithAndWithoutLocking) {
  for (const char* backend : {"cpu", "gpu"}) {
    const CliRun run = run_vkskin("scene " + fox_paths() + " --frames 90 --check 0 --json --backend " + backend);
    ASSERT_EQ(run.status, 0) << run.err;
    const nlohmann::json j = nlohmann::json::parse(run.out);
    const nlohmann::json& locked = j.at("foot_slide");
    const nlohmann::json& unlocked = j.at("foot_slide_unlocked");
    EXPECT_GT(locked.at("samples").get<int>(), 50) << backend;
    EXPECT_GT(unlocked.at("samples").get<int>(), 50) << backend;
    EXPECT_LE(locked.at("median_fraction").get<double>(), 0.01) << backend;
    EXPECT_GT(unlocked.at("median_fraction").get<double>(), 0.2) << backend;
    std::printf("[ %s ] foot slide median fraction %.4f locked, %.4f unlocked; p95 %.3f, %.3f\n", backend,
                locked["median_fraction"].get<double>(), unlocked["median_fraction"].get<double>(),
                locked["p95_fraction"].get<double>(), unlocked["p95_fraction"].get<double>());
  }
}

}  // namespace vkskin::cli_test
