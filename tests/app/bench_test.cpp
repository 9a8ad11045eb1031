// SPDX-License-Identifier: MIT
// vkskin bench: the SPEC section 7 key structure and the figures' internal consistency (rates
// against the times they come from, medians within min..max). No timing thresholds.
#include "cli.hpp"

#include <cmath>

using namespace vkskin::cli_test;

namespace {

void expect_summary(const nlohmann::json& s, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_TRUE(s.is_object()) << s;
  for (const char* key : {"median", "min", "max"}) ASSERT_TRUE(s[key].is_number()) << key;
  EXPECT_LE(s["min"].get<double>(), s["median"].get<double>());
  EXPECT_LE(s["median"].get<double>(), s["max"].get<double>());
  EXPECT_GE(s["min"].get<double>(), 0.0);
}

void expect_near_relative(double got, double want, const std::string& what) {
  EXPECT_NEAR(got, want, 1e-9 * std::abs(want)) << what;
}

// The keys every workload has, and its rates recomputed from the times they are derived from.
void expect_workload(const nlohmann::json& w, uint32_t instances, bool skinned) {
  EXPECT_EQ(w["instances"], instances);
  EXPECT_EQ(w["joints_per_instance"], 64);
  expect_summary(w["frame_ms"], "frame_ms");
  EXPECT_GT(w["frame_ms"]["min"].get<double>(), 0.0);
  for (const char* stage : {"sample", "compose", "skin"}) expect_summary(w["stage_ms"][stage], stage);
  for (const char* stage : {"upload", "record", "submit_wait"}) expect_summary(w["host_ms"][stage], stage);
  expect_summary(w["joints_per_s"], "joints_per_s");
  expect_summary(w["cpu_reference_frame_ms"], "cpu_reference_frame_ms");
  EXPECT_TRUE(w["device_memory_bytes"].is_number_unsigned());
  EXPECT_GT(w["device_memory_bytes"].get<double>(), 0.0);

  // Rates are items per frame over the time they name; the fastest frame gives the max rate.
  const double joints = double(instances) * 64.0;
  const nlohmann::json& frame = w["frame_ms"];
  expect_near_relative(w["joints_per_s"]["median"], joints / (frame["median"].get<double>() * 1e-3), "joints median");
  expect_near_relative(w["joints_per_s"]["max"], joints / (frame["min"].get<double>() * 1e-3), "joints max");
  expect_near_relative(w["joints_per_s"]["min"], joints / (frame["max"].get<double>() * 1e-3), "joints min");
  const double stages = w["stage_ms"]["sample"]["median"].get<double>() + w["stage_ms"]["compose"]["median"].get<double>() +
                        w["stage_ms"]["skin"]["median"].get<double>();
  EXPECT_GT(stages, 0.0);
  const uint32_t timed = w["cpu_reference_instances_timed"];
  EXPECT_GE(timed, 1u);
  EXPECT_LE(timed, instances);
  expect_near_relative(w["gpu_speedup_vs_cpu_reference"],
                       w["cpu_reference_frame_ms"]["median"].get<double>() / frame["median"].get<double>(), "cpu ratio");
  if (skinned) {
    const double vertices = double(instances) * w["vertices_per_instance"].get<double>();
    expect_summary(w["skinned_vertices_per_s"], "skinned_vertices_per_s");
    expect_near_relative(w["skinned_vertices_per_s"]["median"],
                         vertices / (w["stage_ms"]["skin"]["median"].get<double>() * 1e-3), "vertices median");
  } else {
    EXPECT_FALSE(w.contains("skinned_vertices_per_s"));  // pose only
  }
}

TEST(Bench, JsonHasTheSpecKeysAndConsistentFigures) {
  const CliRun run = run_vkskin("bench --json --frames 3 --warmup 0 --workloads W1,W2 --validate");
  ASSERT_EQ(run.status, 0) << run.err;
  EXPECT_TRUE(error_lines(run.err).empty()) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_TRUE(j["device"].is_string());
  EXPECT_GT(j["cold_start_ms"].get<double>(), 0.0);
  EXPECT_GT(j["cold_start_cold_cache_ms"].get<double>(), 0.0);
  ASSERT_TRUE(j["workloads"].is_object());
  EXPECT_EQ(j["workloads"].size(), 2u);  // only what --workloads asked for
  ASSERT_TRUE(j["workloads"].contains("W1"));
  ASSERT_TRUE(j["workloads"].contains("W2"));

  const nlohmann::json& w1 = j["workloads"]["W1"];
  expect_workload(w1, 1024, true);
  EXPECT_EQ(w1["vertices_per_instance"], 5000);
  expect_summary(w1["baseline_skin_ms"], "baseline_skin_ms");
  EXPECT_GT(w1["baseline_skin_ms"]["min"].get<double>(), 0.0);
  expect_near_relative(w1["skin_speedup_vs_baseline"],
                       w1["baseline_skin_ms"]["median"].get<double>() / w1["stage_ms"]["skin"]["median"].get<double>(),
                       "speedup");
  EXPECT_GE(w1["baseline_bindings"].get<int>(), 1);

  expect_workload(j["workloads"]["W2"], 10000, false);
}

TEST(Bench, TableOnW2) {
  const CliRun run = run_vkskin("bench --frames 1 --warmup 0 --workloads W2");
  ASSERT_EQ(run.status, 0) << run.err;
  for (const char* text : {"cold start", "W2", "frame (host wall", "joints/s", "CPU reference frame", "device memory"}) {
    EXPECT_NE(run.out.find(text), std::string::npos) << text << "\n" << run.out;
  }
  EXPECT_EQ(run.out.find("W1 "), std::string::npos) << run.out;  // W1 was not asked for
}

TEST(Bench, UnknownWorkloadIsAOneLineError) {
  const CliRun run = run_vkskin("bench --workloads W9");
  EXPECT_EQ(run.status, 1);
  expect_one_error(run, "W9");
  EXPECT_TRUE(run.out.empty());
  expect_one_error(run_vkskin("bench --frames 0"), "--frames");
  EXPECT_EQ(run_vkskin("bench --help").status, 0);
}

// SPEC 12's W4 keys, with the ratio to W2 measured in the same run (null without W2).
TEST(Bench, W4LayeredCrowdAgainstW2) {
  const CliRun run = run_vkskin("bench --json --frames 1 --warmup 0 --workloads W4,W2 --validate");
  ASSERT_EQ(run.status, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  const nlohmann::json& w4 = j.at("workloads").at("W4");
  EXPECT_EQ(w4.at("instances"), 10000);
  EXPECT_EQ(w4.at("joints_per_instance"), 64);
  EXPECT_EQ(w4.at("layers_per_instance"), 4);
  EXPECT_EQ(w4.at("skinning"), "none");
  for (const char* key : {"frame_ms", "joints_per_s"}) {
    for (const char* stat : {"median", "min", "max"}) EXPECT_GT(w4.at(key).at(stat).get<double>(), 0.0) << key;
  }
  EXPECT_GT(w4.at("ratio_to_W2").get<double>(), 0.0);
  const nlohmann::json alone = nlohmann::json::parse(
      run_vkskin("bench --json --frames 1 --warmup 0 --workloads W4").out);
  EXPECT_TRUE(alone.at("workloads").at("W4").at("ratio_to_W2").is_null());
}

// SPEC 14's W6: W1 with 32 morph targets (8 non-zero per instance), its ratios to W1 in the same run.
TEST(Bench, W6MorphedCrowdAgainstW1) {
  const CliRun run = run_vkskin("bench --json --frames 1 --warmup 0 --workloads W6,W1 --validate");
  ASSERT_EQ(run.status, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  const nlohmann::json& w6 = j.at("workloads").at("W6");
  const nlohmann::json& w1 = j.at("workloads").at("W1");
  EXPECT_EQ(w6.at("instances"), 1024);
  EXPECT_EQ(w6.at("vertices_per_instance"), w1.at("vertices_per_instance"));
  EXPECT_EQ(w6.at("skinning"), "linear_blend");
  EXPECT_EQ(w6.at("morph_targets"), 32);
  EXPECT_EQ(w6.at("nonzero_targets_per_instance"), 8);
  EXPECT_GT(w6.at("frame_ms").at("median").get<double>(), 0.0);
  EXPECT_GT(w6.at("stage_ms").at("skin").at("median").get<double>(), 0.0);
  const double skin_ratio = w6.at("skin_ratio_to_W1").get<double>();
  EXPECT_NEAR(skin_ratio, w6["stage_ms"]["skin"]["median"].get<double>() / w1["stage_ms"]["skin"]["median"].get<double>(), 1e-9);
  EXPECT_GT(w6.at("frame_ratio_to_W1").get<double>(), 0.0);
}

}  // namespace
