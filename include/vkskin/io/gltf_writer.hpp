// SPDX-License-Identifier: MIT
// Baked glTF 2.0 binaries (SPEC 11): characters played by agents, written as one .glb whose
// bytes depend only on the input (no time stamps, sorted JSON keys, fixed object order, 4-byte
// aligned chunks and views), and the merge of agent-range shards into the file an unsharded bake
// writes, byte for byte.
//
// Own writer on nlohmann-json rather than tinygltf (no longer a dependency): the merge must
// rebuild the unsharded bytes exactly, so the writer fixes every detail itself: object order,
// number formatting (shortest float32 text), padding, which buffer views exist.
//
// File layout (what merge relies on; asset.extras.vkskin_bake.character_section counts it):
//  - character section, the same in every shard of a bake: per character, per skin group
//    (source mesh + skin) one glTF mesh holding its skinned primitives, re-encoded (float
//    POSITION/NORMAL/TANGENT, unsigned short JOINTS_n, float WEIGHTS_n renormalized so that each
//    vertex's float weights sum to 1 in double within 1e-6, the validator's rule; zero-weight
//    slots joint 0; unsigned short/int indices), one accessor + buffer view each; the inverse bind
//    matrices of each source skin; the key-time accessors (frames A..B-1 at k / fps; one key at A / fps);
//  - agent section, per agent in agent order: nodes (the agent node carrying the agent's motion,
//    then a copy of its character's node tree in skeleton order), one skin per source skin
//    (joints: the agent's copies), animation samplers + channels (agent node T, R, S, then per
//    joint T, R, S, then the `weights` of each morphed node; LINEAR; a channel whose values are
//    all equal has one key) with one buffer view holding all of the agent's key values.
// Morph targets (SPEC 14) are written dense and float (POSITION with min/max, NORMAL, TANGENT as
// VEC3 deltas) on each primitive, the glTF mesh carrying the default `weights`.
// Static (unskinned) meshes, materials, cameras and images of the source are not copied.
#pragma once

#include "vkskin/io/asset.hpp"
#include "vkskin/model/skeleton.hpp"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace vkskin::io {

struct BakeAgent {
  uint32_t character = 0;  ///< index into BakeInput::characters
  std::string name;
  /// Per frame (frame_begin .. frame_end - 1): the agent node's local transform (its world: the
  /// agent node is a scene root) ...
  std::vector<Transform> motion;
  /// ... and per frame, per joint of the character's skeleton (Asset::skeleton order), the local
  /// transform: joints[frame * joint_count + joint].
  std::vector<Transform> joints;
  /// SPEC 14: per frame, the effective morph weights of every Asset::meshes entry with targets, in
  /// Asset::meshes order (each mesh's targets in order): morph_weights[frame * W + ...], W =
  /// morph_weight_count(character). Written as a `weights` channel on the node of each morphed
  /// primitive (its first mesh entry's weights). Empty when W = 0.
  std::vector<float> morph_weights;
};

/// The morph weights one frame of a BakeAgent holds for `character`: the target counts of its
/// meshes with targets, summed.
size_t morph_weight_count(const Asset& character);

struct BakeInput {
  std::span<const Asset> characters;
  std::span<const BakeAgent> agents;  ///< agents agent_begin .. agent_begin + agents.size() - 1
  uint32_t agent_begin = 0;
  uint32_t total_agents = 0;  ///< of the whole scene (for merge)
  uint32_t frame_begin = 0, frame_end = 1;  ///< half-open; key k at k / fps
  double fps = 30.0;
  std::string scene_id;  ///< identity of the scene (e.g. a hash of its file); merge refuses mixes

  /// Throws vkskin::Error("bake", ...): sizes, ranges, finite values, > 65535 skin joints.
  void validate() const;
};

/// Largest bake or merged file written: what vkskin's importer reads (io/detail.hpp kMaxFileBytes),
/// so every file bake and merge write can be loaded again (SPEC 11's eval of a baked file).
inline constexpr uint64_t kMaxBakeFileBytes = uint64_t(256) << 20;

/// The .glb bytes. Throws vkskin::Error.
std::string write_bake_glb(const BakeInput& input);

/// Joins shard files (their bytes; any order) into the bytes write_bake_glb gives for all agents.
/// Throws vkskin::Error naming the shard (`names`, parallel to `shards`) when one is not a vkskin
/// bake, the shards come from different scenes, frame ranges or characters, or their agent ranges
/// overlap or leave a gap.
std::string merge_bake_glbs(std::span<const std::string> shards, std::span<const std::string> names);

/// The agent range of shard I of N (SPEC 11): [floor(I A / N), floor((I + 1) A / N)).
struct AgentRange {
  uint32_t begin = 0, end = 0;
};
AgentRange shard_agents(uint32_t shard, uint32_t shard_count, uint32_t total_agents);

}  // namespace vkskin::io
