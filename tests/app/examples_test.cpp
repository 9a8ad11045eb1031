// SPDX-License-Identifier: MIT
// examples/ (docs/bake.md "Baked files"): the Slurm array job, the Kubernetes Indexed Job and the GNU
// parallel script, each run with its launcher replaced by a loop that sets the index variable the
// launcher would (GNU parallel runs for real when installed), then merged: byte for byte the
// unsharded bake. The shard count comes from the launcher's own file (#SBATCH --array,
// completions), so a script and its job description cannot drift apart unseen.
#include "cli.hpp"

#include <regex>

namespace vkskin::cli_test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Bake {
  fs::path dir, scene, whole;
};

// A 5-agent scene (fox_paths' 4 and a crowd of 1), frames 0..5, and its unsharded bake.
Bake prepare() {
  Bake b;
  b.dir = scratch_dir();
  json scene = json::parse(read_text(fs::path(VKSKIN_SCENES_DIR) / "fox_paths.json"));
  scene["characters"]["fox"]["model"] = fs::relative(fs::path(VKSKIN_MODELS_DIR) / "Fox.glb", b.dir).string();
  scene["crowd"] = {{"character", "fox"}, {"count", 1}, {"seed", 5}, {"area", {8, 8}}, {"path_points", 4}, {"cruise", {1.0, 3.0}}};
  b.scene = b.dir / "five.json";
  std::ofstream(b.scene) << scene.dump();
  b.whole = b.dir / "whole.glb";
  const CliRun run = run_vkskin("bake " + quote(b.scene) + " --frames 0:6 --out " + quote(b.whole));
  EXPECT_EQ(run.status, 0) << run.err;
  return b;
}

std::string settings(const Bake& b) {
  return "VKSKIN='" VKSKIN_EXE "' SCENE=" + quote(b.scene) + " FRAMES=0:6 OUT=" + quote(b.dir / "shards") +
         " MERGED=" + quote(b.dir / "merged.glb");
}

int shell(const std::string& command) {
  const int raw = std::system((command + " > /dev/null").c_str());
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : 128;
}

int count_from(const fs::path& file, const std::string& pattern) {
  std::smatch m;
  const std::string text = read_text(file);
  if (!std::regex_search(text, m, std::regex(pattern))) return -1;
  return std::stoi(m[1].str());
}

void expect_merged_equals_whole(const Bake& b) {
  const fs::path merged = b.dir / "merged.glb";
  ASSERT_EQ(shell(settings(b) + " bash '" VKSKIN_EXAMPLES_DIR "/merge_shards.sh'"), 0);
  EXPECT_TRUE(read_text(merged) == read_text(b.whole));
}

TEST(Examples, SlurmArrayJob) {
  const Bake b = prepare();
  const fs::path script = fs::path(VKSKIN_EXAMPLES_DIR) / "slurm_bake.sbatch";
  const int last = count_from(script, "#SBATCH --array=0-([0-9]+)");
  ASSERT_GE(last, 1);
  const int n = last + 1;
  for (int i = 0; i < n; ++i) {
    const std::string vars = " SLURM_ARRAY_TASK_ID=" + std::to_string(i) + " SLURM_ARRAY_TASK_COUNT=" + std::to_string(n);
    ASSERT_EQ(shell(settings(b) + vars + " bash " + quote(script)), 0) << "task " << i;
  }
  EXPECT_TRUE(fs::exists(b.dir / "shards" / ("shard_" + std::to_string(n - 1) + ".glb")));
  expect_merged_equals_whole(b);
}

TEST(Examples, KubernetesIndexedJob) {
  const Bake b = prepare();
  const fs::path yaml = fs::path(VKSKIN_EXAMPLES_DIR) / "k8s" / "bake-job.yaml";
  const int n = count_from(yaml, "\\n  completions: ([0-9]+)");
  ASSERT_GE(n, 1);
  EXPECT_EQ(count_from(yaml, "name: SHARDS\\s+value: \"([0-9]+)\""), n);  // the env the script reads
  EXPECT_NE(read_text(yaml).find("completionMode: Indexed"), std::string::npos);
  for (int i = 0; i < n; ++i) {
    const std::string vars = " JOB_COMPLETION_INDEX=" + std::to_string(i) + " SHARDS=" + std::to_string(n);
    ASSERT_EQ(shell(settings(b) + vars + " bash '" VKSKIN_EXAMPLES_DIR "/k8s/bake_task.sh'"), 0) << "pod " << i;
  }
  expect_merged_equals_whole(b);
}

TEST(Examples, GnuParallel) {
  if (std::system("parallel --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "GNU parallel not installed: run scripts/setup.sh";
  const Bake b = prepare();
  ASSERT_EQ(shell(settings(b) + " SHARDS=3 JOBS=2 bash '" VKSKIN_EXAMPLES_DIR "/parallel_bake.sh'"), 0);
  EXPECT_TRUE(read_text(b.dir / "merged.glb") == read_text(b.whole));
  // A failing shard fails the script, and nothing is merged.
  fs::remove(b.dir / "merged.glb");
  EXPECT_NE(shell(settings(b) + " SHARDS=3 JOBS=2 FRAMES=4:2 bash '" VKSKIN_EXAMPLES_DIR "/parallel_bake.sh' 2>/dev/null"), 0);
  EXPECT_FALSE(fs::exists(b.dir / "merged.glb"));
}

}  // namespace
}  // namespace vkskin::cli_test
