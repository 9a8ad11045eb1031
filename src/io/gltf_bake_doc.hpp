// SPDX-License-Identifier: MIT
// The in-memory form of a baked .glb (internal to src/io: the bake writer builds it, the merge
// rebuilds it from shards) and its one encoder, so both give the same bytes for the same content.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace vkskin::io::bake_doc {

// Sorted keys (std::map) and float32 numbers printed shortest-round-trip: the text is a function
// of the values alone, and a parsed shard re-prints to the same bytes.
using Json = nlohmann::basic_json<std::map, std::vector, std::string, bool, std::int64_t, std::uint64_t, float>;

inline constexpr int kFloat = 5126, kUShort = 5123, kUInt = 5125;
inline constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
inline constexpr uint32_t kGlbMagic = 0x46546C67, kJsonChunk = 0x4E4F534A, kBinChunk = 0x004E4942;

// What a bake file holds before encoding (and what a parsed shard is turned back into).
struct Doc {
  Json accessors = Json::array(), views = Json::array(), meshes = Json::array(), nodes = Json::array(),
       skins = Json::array(), samplers = Json::array(), channels = Json::array(), scene_nodes = Json::array();
  Json extras = Json::object();
  std::string bin;

  size_t add_view(const void* data, size_t bytes, int target) {
    bin.resize((bin.size() + 3) & ~size_t(3), '\0');
    Json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
    if (target != 0) v["target"] = target;
    bin.append(static_cast<const char*>(data), bytes);
    views.push_back(std::move(v));
    return views.size() - 1;
  }
  size_t add_accessor(size_t view, size_t offset, int component, size_t count, const char* type) {
    Json a = {{"bufferView", view}, {"componentType", component}, {"count", count}, {"type", type}};
    if (offset != 0) a["byteOffset"] = offset;
    accessors.push_back(std::move(a));
    return accessors.size() - 1;
  }
};

// The .glb: sorted keys, compact JSON padded with spaces, BIN padded with zeros; empty arrays
// are left out (glTF arrays have at least one element).
std::string encode_glb(const Doc& doc);

// Little-endian u32 at `at` (the caller has checked the bounds).
uint32_t get_u32(const std::string& s, size_t at);

}  // namespace vkskin::io::bake_doc
