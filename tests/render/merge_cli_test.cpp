// SPDX-License-Identifier: MIT
// `vkskin merge` as a user runs it: shards written by the library's bake writer, merged by the
// command into the bytes of the unsharded bake; refused shard sets are one error line and leave
// no file. (No device needed.)
#include "app/cli.hpp"

#include "vkskin/cpu/reference.hpp"
#include "vkskin/io/asset.hpp"
#include "io/gltf_bake_doc.hpp"
#include "vkskin/io/gltf_writer.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>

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
  for (const Case& c : {Case{quote(dir / "a.glb"), "a.glb: agents [2, 4) of 4 are in no shard"},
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


using Json = io::bake_doc::Json;

void put_u32(std::string& s, uint32_t v) {
  for (int i = 0; i < 4; ++i) s.push_back(char((v >> (8 * i)) & 0xff));
}

// The shard with its JSON chunk replaced by `text` (padded), its BIN chunk kept.
std::string with_json(const std::string& glb, std::string text) {
  const uint32_t json_len = io::bake_doc::get_u32(glb, 12);
  text.resize((text.size() + 3) & ~size_t(3), ' ');
  const std::string rest = glb.substr(20 + json_len);
  std::string out;
  put_u32(out, io::bake_doc::kGlbMagic);
  put_u32(out, 2);
  put_u32(out, uint32_t(20 + text.size() + rest.size()));
  put_u32(out, uint32_t(text.size()));
  put_u32(out, io::bake_doc::kJsonChunk);
  return out + text + rest;
}

// The shard's JSON edited, then printed as the writer prints it (so only the edit differs).
std::string edited(const std::string& glb, const std::function<void(Json&)>& edit) {
  Json root = Json::parse(glb.substr(20, io::bake_doc::get_u32(glb, 12)));
  edit(root);
  return with_json(glb, root.dump(-1, ' ', false, Json::error_handler_t::replace));
}

Json& meta(Json& root) { return root["asset"]["extras"]["vkskin_bake"]; }

// Shards that lie about themselves (issue 20, class 5): each is refused with one line naming the
// shard and the item, never library text, and no file is left; every accepted merge loads.
TEST(MergeCli, ShardsAreCheckedAgainstWhatTheyClaim) {
  const auto dir = scratch_dir();
  const Bake bake = make_bake(4);
  const std::string s0 = bake.write(0, 2), s1 = bake.write(2, 4);
  write_file(dir / "s1.glb", s1);
  struct Case {
    std::string name, bytes, expected;
  };
  std::string deep = "{\"asset\":";
  for (int i = 0; i < 2000; ++i) deep += "[";
  const std::vector<Case> cases = {
      {"children_big", edited(s0, [](Json& r) { r["nodes"][1]["children"] = {100000}; }), "s0.glb: node 1"},
      {"children_neg", edited(s0, [](Json& r) { r["nodes"][1]["children"] = {-5}; }), "s0.glb: node 1"},
      {"children_huge", edited(s0, [](Json& r) { r["nodes"][1]["children"] = {1e30f}; }), "s0.glb: node 1"},
      {"more_agents", edited(s0, [](Json& r) { meta(r)["agents"] = {0, 3}; }), "s0.glb: asset.extras.vkskin_bake.agents: claims 3 agents"},
      {"frames", edited(s0, [](Json& r) { meta(r)["frames"] = {0, 1000}; }), "keys, but the bake claims frames [0, 1000)"},
      {"zero_section", edited(s0, [](Json& r) {
         for (const char* k : {"accessors", "bufferViews", "bytes", "meshes"}) meta(r)["character_section"][k] = 0;
       }), "s0.glb: asset.extras.vkskin_bake.character_section.meshes: claims 0 meshes"},
      {"negative_agent", edited(s0, [](Json& r) { meta(r)["agents"] = {-1, 1}; }), "s0.glb: asset.extras.vkskin_bake.agents"},
      {"no_extras", edited(s0, [](Json& r) { r["asset"].erase("extras"); }), "s0.glb: not a vkskin bake: asset.extras.vkskin_bake is missing"},
      {"extra_property", edited(s0, [](Json& r) { r["nodes"][0]["extras"] = {{"x", 1}}; }), "s0.glb: node 0: has \"extras\", which vkskin bake never writes"},
      {"deep", with_json(s0, deep), "s0.glb: JSON"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    write_file(dir / "s0.glb", c.bytes);
    const CliRun run = run_vkskin("merge " + quote(dir / "s0.glb") + " " + quote(dir / "s1.glb") + " --out " + quote(dir / "m.glb"));
    expect_one_error(run, c.expected);
    EXPECT_EQ(run.err.find("json.exception"), std::string::npos) << run.err;
    EXPECT_EQ(run.err.find("internal error"), std::string::npos) << run.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "m.glb"));
  }
  // The unedited pair merges, and the result loads with every check of the importer.
  write_file(dir / "s0.glb", edited(s0, [](Json&) {}));
  const CliRun ok = run_vkskin("merge " + quote(dir / "s0.glb") + " " + quote(dir / "s1.glb") + " --out " + quote(dir / "m.glb"));
  ASSERT_EQ(ok.status, 0) << ok.err;
  EXPECT_EQ(read_text(dir / "m.glb"), bake.write(0, 4));
  EXPECT_EQ(io::load_gltf(dir / "m.glb").skeleton.joint_count(), 4 * (1 + bake.characters[0].node_count()));
}

// Agent ranges with a gap or an overlap of exactly one agent.
TEST(MergeCli, GapsAndOverlapsOfOneAgentAreRefused) {
  const auto dir = scratch_dir();
  const Bake bake = make_bake(5);
  write_file(dir / "a.glb", bake.write(0, 2));
  write_file(dir / "b.glb", bake.write(3, 5));
  write_file(dir / "c.glb", bake.write(2, 5));
  write_file(dir / "d.glb", bake.write(1, 2));
  write_file(dir / "e.glb", bake.write(0, 4));
  const std::string out = " --out " + quote(dir / "m.glb");
  expect_one_error(run_vkskin("merge " + quote(dir / "a.glb") + " " + quote(dir / "b.glb") + out),
                   "b.glb: agents [2, 3) are in no shard");
  expect_one_error(run_vkskin("merge " + quote(dir / "a.glb") + " " + quote(dir / "d.glb") + " " + quote(dir / "c.glb") + out),
                   "overlap agents [0, 2) of a.glb");
  expect_one_error(run_vkskin("merge " + quote(dir / "e.glb") + out), "e.glb: agents [4, 5) of 5 are in no shard");
  EXPECT_FALSE(std::filesystem::exists(dir / "m.glb"));
}

}  // namespace
}  // namespace vkskin::cli_test
