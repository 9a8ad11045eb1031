// SPDX-License-Identifier: MIT
// The bake writer (io/gltf_writer.hpp) on synthetic input: a model played by several agents, each
// with its own motion, its clip sampled by the CPU reference. The written file is read back with
// io::load_gltf and evaluated by the CPU reference at k / fps: it must give the source's world
// matrices and skinned vertices within SPEC 6. Shards merge into the unsharded bytes; bad shard
// sets are refused; the Khronos validator reports no errors.
#include "vkskin/cpu/morph.hpp"
#include "vkskin/cpu/reference.hpp"
#include "vkskin/io/asset.hpp"
#include "vkskin/io/gltf_writer.hpp"
#include "vkskin/model/error.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace vkskin::io {
namespace {

constexpr double kFps = 30.0;

Transform to_transform(const glm::dvec3& t, const glm::dquat& r, const glm::dvec3& s) {
  return {glm::vec3(t), glm::quat(r), glm::vec3(s)};
}

// Agent i: walks along +x from its own start, turning about +Y, scaled by 1 - 0.2 i, and plays
// the clip from its own phase (looping).
Transform agent_motion(uint32_t agent, uint32_t frame) {
  const double t = frame / kFps;
  const glm::dvec3 position(0.7 * t - 2.0 * agent, 0.0, 1.5 * agent + 0.1 * t);
  const glm::dquat heading = glm::angleAxis(0.4 * t + 1.3 * agent, glm::dvec3(0, 1, 0));
  return to_transform(position, heading, glm::dvec3(1.0 - 0.2 * (agent % 3)));
}

double clip_time(uint32_t agent, uint32_t frame) { return frame / kFps + 0.37 * agent; }

struct Synthetic {
  std::vector<Asset> characters;
  std::vector<BakeAgent> agents;
};

Synthetic make_synthetic(const std::string& model, uint32_t agent_count, uint32_t frame_begin, uint32_t frame_end) {
  Synthetic s;
  s.characters.push_back(load_gltf(std::string(VKSKIN_MODELS_DIR) + "/" + model));
  const Asset& a = s.characters[0];
  for (uint32_t i = 0; i < agent_count; ++i) {
    BakeAgent agent;
    agent.name = "agent " + std::to_string(i);
    for (uint32_t f = frame_begin; f < frame_end; ++f) {
      agent.motion.push_back(agent_motion(i, f));
      const cpu::LocalPose pose = cpu::sample_clip(a.skeleton, &a.clips[0], clip_time(i, f), WrapMode::Loop);
      for (size_t j = 0; j < a.skeleton.joint_count(); ++j) {
        agent.joints.push_back(to_transform(pose.translation[j], pose.rotation[j], pose.scale[j]));
      }
    }
    s.agents.push_back(std::move(agent));
  }
  return s;
}

BakeInput make_input(const Synthetic& s, uint32_t begin, uint32_t end, uint32_t frame_begin, uint32_t frame_end) {
  BakeInput in;
  in.characters = s.characters;
  in.agents = std::span<const BakeAgent>(s.agents).subspan(begin, end - begin);
  in.agent_begin = begin;
  in.total_agents = uint32_t(s.agents.size());
  in.frame_begin = frame_begin;
  in.frame_end = frame_end;
  in.fps = kFps;
  in.scene_id = "synthetic-1";
  return in;
}

std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "vkskin_gltf_writer_tests";
  std::filesystem::create_directories(dir);
  return dir / name;
}

void write_file(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

glm::dmat4 trs(const Transform& t) {
  return glm::translate(glm::dmat4(1.0), glm::dvec3(t.translation)) * glm::mat4_cast(glm::dquat(t.rotation)) *
         glm::scale(glm::dmat4(1.0), glm::dvec3(t.scale));
}

TEST(GltfWriter, BakeRoundTripsThroughTheImporterAndCpuReference) {
  const uint32_t agents = 3, frame_begin = 4, frame_end = 40;
  const Synthetic s = make_synthetic("CesiumMan.glb", agents, frame_begin, frame_end);
  const auto t0 = std::chrono::steady_clock::now();
  const std::string glb = write_bake_glb(make_input(s, 0, agents, frame_begin, frame_end));
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("bake: %u agents x %u frames of CesiumMan: %zu bytes in %.1f ms\n", agents, frame_end - frame_begin, glb.size(), ms);
  EXPECT_EQ(glb, write_bake_glb(make_input(s, 0, agents, frame_begin, frame_end)));  // deterministic
  const auto path = scratch("roundtrip.glb");
  write_file(path, glb);

  const Asset baked = load_gltf(path);
  const Asset& src = s.characters[0];
  const size_t J = src.skeleton.joint_count();
  ASSERT_EQ(baked.node_count(), agents * (1 + J));
  ASSERT_EQ(baked.clips.size(), 1u);
  ASSERT_EQ(src.primitives.size(), 1u);  // one skinned primitive per agent (mapping below)
  ASSERT_EQ(baked.primitives.size(), agents);
  const SkinnedMesh& src_mesh = src.meshes[0];
  const double pos_tol = 2e-5 * bbox_diagonal(src_mesh);
  EXPECT_EQ(baked.clips[0].duration, float((frame_end - 1) / kFps));

  double worst_world = 0.0, worst_pos = 0.0, worst_normal = 0.0;
  for (uint32_t f : {frame_begin, frame_begin + 1, 17u, 29u, frame_end - 1}) {
    const double t = f / kFps;
    const cpu::LocalPose bp = cpu::sample_clip(baked.skeleton, &baked.clips[0], t, WrapMode::Clamp);
    const std::vector<glm::dmat4> bw = cpu::compose(baked.skeleton, bp);
    for (uint32_t a = 0; a < agents; ++a) {
      // Source: the agent's world times the character's pose, as a scene evaluates it.
      const glm::dmat4 agent_world = trs(agent_motion(a, f));
      const cpu::LocalPose sp = cpu::sample_clip(src.skeleton, &src.clips[0], clip_time(a, f), WrapMode::Loop);
      const std::vector<glm::dmat4> sw = cpu::compose(src.skeleton, sp, agent_world);
      double largest_t = 0.0;
      for (const glm::dmat4& m : sw) largest_t = std::max(largest_t, glm::length(glm::dvec3(m[3])));
      const double world_tol = 1e-5 * (1.0 + largest_t);
      for (size_t j = 0; j < J; ++j) {
        const glm::dmat4& got = bw[size_t(baked.joint_of_node[a * (1 + J) + 1 + j])];
        for (int c = 0; c < 4; ++c) {
          for (int r = 0; r < 4; ++r) {
            const double e = std::abs(got[c][r] - sw[j][c][r]);
            worst_world = std::max(worst_world, e / world_tol);
            ASSERT_LE(e, world_tol) << "agent " << a << " joint " << j << " frame " << f;
          }
        }
      }
      const cpu::SkinnedVertices want = cpu::skin_linear_blend(src_mesh, cpu::skinning_matrices(src_mesh, sw));
      const SkinnedMesh& bm = baked.meshes[baked.primitives[a].mesh_index];
      ASSERT_EQ(baked.primitives[a].node, int(a * (1 + J) + 1 + size_t(src.joint_of_node[size_t(src.primitives[0].node)])));
      const cpu::SkinnedVertices got = cpu::skin_linear_blend(bm, cpu::skinning_matrices(bm, bw));
      ASSERT_EQ(got.positions.size(), want.positions.size());
      for (size_t v = 0; v < want.positions.size(); ++v) {
        const double e = glm::length(got.positions[v] - want.positions[v]);
        worst_pos = std::max(worst_pos, e / pos_tol);
        ASSERT_LE(e, pos_tol) << "agent " << a << " vertex " << v << " frame " << f;
        const glm::dvec3 dn = glm::abs(got.normals[v] - want.normals[v]);
        worst_normal = std::max(worst_normal, std::max(dn.x, std::max(dn.y, dn.z)) / 1e-4);
        ASSERT_LE(std::max(dn.x, std::max(dn.y, dn.z)), 1e-4) << "agent " << a << " vertex " << v;
      }
      EXPECT_EQ(bm.indices, src_mesh.indices);
    }
  }
  std::printf("worst error / SPEC 6 tolerance: worlds %.3g, positions %.3g, normals %.3g\n", worst_world, worst_pos,
              worst_normal);
}

TEST(GltfWriter, ConstantChannelsHaveOneKeyAndWeightsSumToOne) {
  Synthetic s = make_synthetic("Fox.glb", 1, 0, 12);
  // Weights off by 30% (the importer would have renormalized them; the writer must too).
  for (float& w : s.characters[0].meshes[0].weights) w *= 1.3f;
  const auto path = scratch("constant.glb");
  write_file(path, write_bake_glb(make_input(s, 0, 1, 0, 12)));
  const Asset baked = load_gltf(path);
  // A channel is all 12 frames, one key (constant, not the node's own TRS) or left out (constant
  // and equal to the node's TRS). The Fox clip's scales and the agent's scale are constant.
  size_t counts[3] = {0, 0, 0};
  for (const JointTracks& t : baked.clips[0].joints) {
    for (size_t keys : {t.translation.key_count(), t.rotation.key_count(), t.scale.key_count()}) {
      EXPECT_TRUE(keys == 0 || keys == 1 || keys == 12) << keys;
      counts[keys == 0 ? 0 : keys == 1 ? 1 : 2] += 1;
    }
    EXPECT_LE(t.scale.key_count(), 1u);
  }
  std::printf("channels left out %zu, one key %zu, 12 keys %zu\n", counts[0], counts[1], counts[2]);
  EXPECT_GT(counts[0], 0u);
  EXPECT_GT(counts[2], 0u);
  for (const SkinnedMesh& m : baked.meshes) {
    for (size_t v = 0; v < m.vertex_count(); ++v) {
      double sum = 0.0;
      for (size_t k = 0; k < m.influences_per_vertex; ++k) sum += m.weights[v * m.influences_per_vertex + k];
      // The largest weight absorbs the float rounding of the others: the sum is 1 within half
      // an ulp of the largest weight (2^-25 for weights below 1).
      ASSERT_NEAR(sum, 1.0, 3e-8) << v;
    }
  }
  EXPECT_TRUE(baked.warnings.empty()) << baked.warnings.front();
}

TEST(GltfWriter, ShardsMergeIntoTheUnshardedBytes) {
  const uint32_t agents = 5, frames = 9;  // 5 is a multiple of none of 2, 3, 7
  const Synthetic s = make_synthetic("CesiumMan.glb", agents, 0, frames);
  const std::string whole = write_bake_glb(make_input(s, 0, agents, 0, frames));
  for (uint32_t n : {1u, 2u, 3u, 7u}) {
    SCOPED_TRACE(n);
    std::vector<std::string> shards, names;
    for (uint32_t i = 0; i < n; ++i) {
      const AgentRange r = shard_agents(i, n, agents);
      EXPECT_EQ(r.begin, i * agents / n);
      shards.push_back(write_bake_glb(make_input(s, r.begin, r.end, 0, frames)));
      names.push_back("shard" + std::to_string(i) + ".glb");
    }
    EXPECT_EQ(merge_bake_glbs(shards, names), whole);
    // Any order of the arguments.
    std::reverse(shards.begin(), shards.end());
    std::reverse(names.begin(), names.end());
    EXPECT_EQ(merge_bake_glbs(shards, names), whole);
  }
}

void expect_merge_error(const std::vector<std::string>& shards, const std::string& what) {
  std::vector<std::string> names;
  for (size_t i = 0; i < shards.size(); ++i) names.push_back("s" + std::to_string(i));
  try {
    (void)merge_bake_glbs(shards, names);
    ADD_FAILURE() << "no error, expected " << what;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(GltfWriter, MergeRefusesMixedMissingAndOverlappingShards) {
  const uint32_t agents = 4, frames = 5;
  const Synthetic s = make_synthetic("CesiumMan.glb", agents, 0, frames);
  const std::string a = write_bake_glb(make_input(s, 0, 2, 0, frames));
  const std::string b = write_bake_glb(make_input(s, 2, 4, 0, frames));
  const std::string overlap = write_bake_glb(make_input(s, 1, 3, 0, frames));
  BakeInput other = make_input(s, 2, 4, 0, frames);
  other.scene_id = "another scene";
  BakeInput other_frames = make_input(s, 2, 4, 0, frames);
  other_frames.frame_begin = 1;
  const Synthetic s2 = make_synthetic("CesiumMan.glb", agents, 1, frames);
  EXPECT_EQ(merge_bake_glbs(std::vector<std::string>{b, a}, std::vector<std::string>{"b", "a"}).size(),
            write_bake_glb(make_input(s, 0, 4, 0, frames)).size());
  expect_merge_error({a}, "agents [2, 4) of 4 are in no shard");
  expect_merge_error({b}, "agents [0, 2) are in no shard");
  expect_merge_error({a, overlap, b}, "overlap");
  expect_merge_error({a, a, b}, "overlap");
  expect_merge_error({a, write_bake_glb(other)}, "another bake");
  expect_merge_error({a, write_bake_glb(make_input(s2, 2, 4, 1, frames))}, "frames differs");
  expect_merge_error({a, "not a glb at all, just text"}, "not a vkskin bake");
  std::string truncated = b.substr(0, b.size() - 7);
  expect_merge_error({a, truncated}, "not a vkskin bake");
  // A shard of other characters: another model, or the same layout with one vertex moved.
  Synthetic fox = make_synthetic("Fox.glb", agents, 0, frames);
  expect_merge_error({a, write_bake_glb(make_input(fox, 2, 4, 0, frames))}, "character_section differs");
  Synthetic moved = s;
  moved.characters[0].meshes[0].positions[7].x += 0.25f;
  expect_merge_error({a, write_bake_glb(make_input(moved, 2, 4, 0, frames))}, "other characters");
}

// SPEC 14: a morphed character (CesiumManMorph, 4 targets: sparse, dense, quantized) baked for
// three agents: agent 0's weights change every frame (a weights channel of every key), agent 1's
// are constant (one key), agent 2's equal the mesh's defaults (no channel). Read back by the
// importer, every agent's mesh has the source's targets (deltas to float rounding of the
// dequantized values, so exactly) and its weights at each key time are the ones written.
TEST(GltfWriter, MorphTargetsAndWeightsChannelsRoundTrip) {
  const uint32_t frame_begin = 2, frame_end = 7;
  Synthetic s = make_synthetic("CesiumManMorph.glb", 3, frame_begin, frame_end);
  const SkinnedMesh& source = s.characters[0].meshes.at(0);
  ASSERT_EQ(source.morph_targets.size(), 4u);
  ASSERT_EQ(morph_weight_count(s.characters[0]), 4u);
  const auto weights = [&](uint32_t agent, uint32_t f) {
    if (agent == 0) return std::vector<float>{0.1f * float(f), 0.5f, 1.0f - 0.1f * float(f), 0.25f * float(f % 3)};
    if (agent == 1) return std::vector<float>{0.3f, 0.0f, 0.7f, 0.2f};
    return source.morph_weights;
  };
  for (uint32_t a = 0; a < 3; ++a) {
    for (uint32_t f = frame_begin; f < frame_end; ++f) {
      const std::vector<float> w = weights(a, f);
      s.agents[a].morph_weights.insert(s.agents[a].morph_weights.end(), w.begin(), w.end());
    }
  }
  const auto path = scratch("morph.glb");
  write_file(path, write_bake_glb(make_input(s, 0, 3, frame_begin, frame_end)));
  const Asset baked = load_gltf(path);
  ASSERT_EQ(baked.primitives.size(), 3u);
  ASSERT_EQ(baked.clips.size(), 1u);
  for (uint32_t a = 0; a < 3; ++a) {
    SCOPED_TRACE("agent " + std::to_string(a));
    const SkinnedMesh& m = baked.meshes.at(baked.primitives[a].mesh_index);
    ASSERT_EQ(m.morph_targets.size(), 4u);
    EXPECT_EQ(m.morph_weights, source.morph_weights);
    for (size_t t = 0; t < 4; ++t) {
      // Dense in the file, sparse again in memory: the same (vertex, delta) entries.
      EXPECT_EQ(m.morph_targets[t].vertices, source.morph_targets[t].vertices) << "target " << t;
      EXPECT_EQ(m.morph_targets[t].positions, source.morph_targets[t].positions) << "target " << t;
      EXPECT_EQ(m.morph_targets[t].normals, source.morph_targets[t].normals) << "target " << t;
    }
    const JointTracks& tracks = baked.clips[0].joints.at(size_t(m.morph_joint));
    EXPECT_EQ(tracks.weights.times.size(), a == 0 ? size_t(frame_end - frame_begin) : a == 1 ? 1u : 0u);
    for (uint32_t f = frame_begin; f < frame_end; ++f) {
      const std::vector<double> got = cpu::sample_morph_weights(m, &baked.clips[0], double(float(f / kFps)));
      const std::vector<float> want = weights(a, f);
      for (size_t t = 0; t < 4; ++t) EXPECT_EQ(got[t], double(want[t])) << "frame " << f << " weight " << t;
    }
  }
  // One weight per frame and target, finite: else an error naming the agent.
  s.agents[1].morph_weights.pop_back();
  EXPECT_THROW(write_bake_glb(make_input(s, 0, 3, frame_begin, frame_end)), Error);
  s.agents[1].morph_weights.push_back(std::nanf(""));
  EXPECT_THROW(write_bake_glb(make_input(s, 0, 3, frame_begin, frame_end)), Error);
}

TEST(GltfWriter, InputIsValidated) {
  Synthetic s = make_synthetic("CesiumMan.glb", 2, 0, 3);
  BakeInput in = make_input(s, 0, 2, 0, 3);
  in.fps = 0.0;
  EXPECT_THROW(write_bake_glb(in), Error);
  in = make_input(s, 0, 2, 0, 3);
  in.total_agents = 1;
  EXPECT_THROW(write_bake_glb(in), Error);
  s.agents[1].joints.pop_back();
  EXPECT_THROW(write_bake_glb(make_input(s, 0, 2, 0, 3)), Error);
  s = make_synthetic("CesiumMan.glb", 2, 0, 3);
  s.agents[0].motion[1].translation.x = NAN;
  EXPECT_THROW(write_bake_glb(make_input(s, 0, 2, 0, 3)), Error);
  EXPECT_THROW(shard_agents(3, 3, 10), Error);
}

// The Khronos glTF Validator (tools/validate_gltf.mjs; scripts/setup.sh installs it).
int run_validator(const std::filesystem::path& file) {
  const std::string cmd = "node '" VKSKIN_TOOLS_DIR "/validate_gltf.mjs' '" + file.string() + "'";
  const int raw = std::system(cmd.c_str());
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : 128;
}

bool validator_installed() {
  return std::filesystem::exists(VKSKIN_TOOLS_DIR "/node_modules/gltf-validator/package.json") &&
         std::system("node --version > /dev/null 2>&1") == 0;
}

TEST(GltfValidator, BakedFilesHaveNoErrorsAndABadFileFails) {
  // scripts/setup.sh installs it: a missing validator fails the suite rather than skipping the check.
  ASSERT_TRUE(validator_installed()) << "glTF Validator not installed: run scripts/setup.sh";
  for (const char* model : {"CesiumMan.glb", "Fox.glb", "RiggedFigure.glb"}) {
    SCOPED_TRACE(model);
    const Synthetic s = make_synthetic(model, 3, 0, 10);
    const auto path = scratch(std::string("validate_") + model);
    write_file(path, write_bake_glb(make_input(s, 0, 3, 0, 10)));
    EXPECT_EQ(run_validator(path), 0);
  }
  // An empty shard (no agents) is a valid file too.
  const Synthetic s = make_synthetic("CesiumMan.glb", 3, 0, 4);
  const auto empty = scratch("validate_empty.glb");
  write_file(empty, write_bake_glb(make_input(s, 1, 1, 0, 4)));
  EXPECT_EQ(run_validator(empty), 0);
  // A known-bad file: a node naming a mesh that does not exist.
  const auto bad = scratch("bad.gltf");
  write_file(bad, R"({"asset": {"version": "2.0"}, "nodes": [{"mesh": 5}], "scenes": [{"nodes": [0]}]})");
  EXPECT_EQ(run_validator(bad), 1);
}

}  // namespace
}  // namespace vkskin::io
