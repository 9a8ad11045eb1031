// `vkskin merge` as a user runs it: shards written by the library's bake writer, merged by the
// command into the bytes of the unsharded bake; refused shard sets are one error line and leave
// no file. (No device needed.)
#include "app/cli.hpp"

#include "cpu/reference.hpp"
#include "io/asset.hpp"
#include "io/gltf_writer.hpp"

#include <gtest/gtest.h>

#include <fstream>

namespace vkskin::cli_test {
namespace {

struct Bake {
  std::vector<io::Asset> characters;
  std::vector<io::BakeAgent> agents;
  std::string write(uint32_t begin, uint32_t end, const std::string& scene = "cli-merge") const {
    io::BakeInput in;
    in.characters = characters;
    in.agents = std::span<const io::BakeAgent>(agents).subspan(begin, end - begin);
    in.agent_begin = begin;
    in.total_agents = uint32_t(agents.size());
    in.frame_begin = 0;
    in.frame_end = 6;
    in.scene_id = scene;
    return io::write_bake_glb(in);
  }
};

Bake make_bake(uint32_t agent_count) {
  Bake b;
  b.characters.push_back(io::load_gltf(std::string(VKSKIN_MODELS_DIR) + "/CesiumMan.glb"));
  const io::Asset& a = b.characters[0];
  for (uint32_t i = 0; i < agent_count; ++i) {
    io::BakeAgent agent;
    agent.name = std::string("a") += std::to_string(i);  // not "a" + string: g++ 12 warns falsely (-Wrestrict)
    for (uint32_t f = 0; f < 6; ++f) {
      agent.motion.push_back({glm::vec3(float(i), 0.0f, 0.1f * float(f)), glm::quat(1, 0, 0, 0), glm::vec3(1.0f)});
      const cpu::LocalPose p = cpu::sample_clip(a.skeleton, &a.clips[0], f / 30.0 + 0.3 * i, WrapMode::Loop);
      for (size_t j = 0; j < a.skeleton.joint_count(); ++j) {
        agent.joints.push_back({glm::vec3(p.translation[j]), glm::quat(p.rotation[j]), glm::vec3(p.scale[j])});
      }
    }
    b.agents.push_back(std::move(agent));
  }
  return b;
}

void write_file(const std::filesystem::path& p, const std::string& bytes) { std::ofstream(p, std::ios::binary) << bytes; }

TEST(MergeCli, ShardsBecomeTheUnshardedFile) {
  const auto dir = scratch_dir();
  const Bake bake = make_bake(5);
  std::string args;
  for (uint32_t i = 0; i < 3; ++i) {
    const io::AgentRange r = io::shard_agents(i, 3, 5);
    const auto p = dir / ("shard_" + std::to_string(i) + ".glb");
    write_file(p, bake.write(r.begin, r.end));
    args = quote(p) + " " + args;  // reversed order on the command line
  }
  const CliRun run = run_vkskin("merge " + args + "--out " + quote(dir / "all.glb"));
  ASSERT_EQ(run.status, 0) << run.err;
  EXPECT_EQ(run.err, "");
  EXPECT_EQ(read_text(dir / "all.glb"), bake.write(0, 5));
}

TEST(MergeCli, RefusedShardSetsAreOneErrorLineAndNoFile) {
  const auto dir = scratch_dir();
  const Bake bake = make_bake(4);
  write_file(dir / "a.glb", bake.write(0, 2));
  write_file(dir / "b.glb", bake.write(2, 4));
  write_file(dir / "c.glb", bake.write(1, 3));
  write_file(dir / "other.glb", bake.write(2, 4, "another scene"));
  write_file(dir / "text.glb", "hello");
  const std::string out = " --out " + quote(dir / "m.glb");
  struct Case {
    std::string shards, expected;
  };
  for (const Case& c : {Case{quote(dir / "a.glb"), "a.glb: agents 2..4 are in no shard"},
                        Case{quote(dir / "a.glb") + " " + quote(dir / "c.glb") + " " + quote(dir / "b.glb"), "overlap"},
                        Case{quote(dir / "a.glb") + " " + quote(dir / "other.glb"), "other.glb: is from another bake"},
                        Case{quote(dir / "a.glb") + " " + quote(dir / "text.glb"), "text.glb: not a vkskin bake"},
                        Case{quote(dir / "a.glb") + " " + quote(dir / "missing.glb"), "missing.glb: cannot read"},
                        Case{quote(dir / "a.glb") + " " + quote(dir), "is not a regular file"}}) {
    SCOPED_TRACE(c.shards);
    expect_one_error(run_vkskin("merge " + c.shards + out), c.expected);
    EXPECT_FALSE(std::filesystem::exists(dir / "m.glb"));
  }
  // The output may not be one of the shards.
  expect_one_error(run_vkskin("merge " + quote(dir / "a.glb") + " " + quote(dir / "b.glb") + " --out " + quote(dir / "a.glb")),
                   "--out");
  EXPECT_EQ(read_text(dir / "a.glb"), bake.write(0, 2));
}

}  // namespace
}  // namespace vkskin::cli_test
