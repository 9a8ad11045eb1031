// merge_bake_glbs (io/gltf_writer.hpp): shards parsed back into a bake_doc::Doc, checked, their
// agent sections appended with shifted indices, encoded by the writer's own encoder.
#include "io/gltf_bake_doc.hpp"
#include "io/gltf_writer.hpp"
#include "model/error.hpp"

#include <algorithm>

namespace vkskin::io {

using namespace bake_doc;

namespace {

struct Shard {
  std::string name;
  Json root;
  std::string bin;
  Json meta;
  uint64_t begin = 0, end = 0;
};

Shard parse_shard(const std::string& bytes, const std::string& name) {
  Shard s;
  s.name = name;
  auto fail = [&](const std::string& problem) -> Error { return Error(name, "not a vkskin bake: " + problem); };
  if (bytes.size() < 20 || get_u32(bytes, 0) != kGlbMagic || get_u32(bytes, 4) != 2 || get_u32(bytes, 8) != bytes.size()) {
    throw fail("bad GLB header");
  }
  const uint32_t json_len = get_u32(bytes, 12);
  if (get_u32(bytes, 16) != kJsonChunk || uint64_t(json_len) + 20 > bytes.size()) throw fail("bad JSON chunk");
  size_t at = 20 + size_t(json_len);
  if (at < bytes.size()) {
    if (at + 8 > bytes.size()) throw fail("bad BIN chunk");
    const uint32_t bin_len = get_u32(bytes, at);
    if (get_u32(bytes, at + 4) != kBinChunk || uint64_t(at) + 8 + bin_len != bytes.size()) throw fail("bad BIN chunk");
    s.bin = bytes.substr(at + 8, bin_len);
  }
  try {
    s.root = Json::parse(bytes.begin() + 20, bytes.begin() + 20 + json_len);
    s.meta = s.root.at("asset").at("extras").at("vkskin_bake");
    if (s.meta.at("format") != "vkskin-bake/1") throw fail("unknown format");
    s.begin = s.meta.at("agents").at(0).get<uint64_t>();
    s.end = s.meta.at("agents").at(1).get<uint64_t>();
    const uint64_t length = s.root.at("buffers").at(0).at("byteLength").get<uint64_t>();
    if (length > s.bin.size() || s.bin.size() - length > 3) throw fail("buffer length disagrees with the BIN chunk");
    s.bin.resize(size_t(length));
  } catch (const Json::exception& e) {
    throw fail(e.what());
  }
  return s;
}

Json array_of(const Json& root, const char* key) { return root.contains(key) ? root.at(key) : Json::array(); }

Json slice(const Json& array, size_t from, size_t to) {
  Json out = Json::array();
  for (size_t i = from; i < to && i < array.size(); ++i) out.push_back(array[i]);
  return out;
}

void shift(Json& value, uint64_t by) { value = value.get<uint64_t>() + by; }

}  // namespace

std::string merge_bake_glbs(std::span<const std::string> shards, std::span<const std::string> names) {
  if (shards.empty()) throw Error("merge", "no shard files");
  if (names.size() != shards.size()) throw Error("merge", "one name per shard");
  std::vector<Shard> parsed;
  for (size_t i = 0; i < shards.size(); ++i) parsed.push_back(parse_shard(shards[i], names[i]));
  std::stable_sort(parsed.begin(), parsed.end(), [](const Shard& a, const Shard& b) {
    return a.begin != b.begin ? a.begin < b.begin : a.end < b.end;
  });
  const Shard& first = parsed.front();
  const Json& section = first.meta.at("character_section");
  const size_t ca = section.at("accessors").get<size_t>(), cv = section.at("bufferViews").get<size_t>();
  const size_t cbytes = section.at("bytes").get<size_t>();
  Doc doc;
  try {
    const Json first_accessors = array_of(first.root, "accessors"), first_views = array_of(first.root, "bufferViews");
    doc.meshes = array_of(first.root, "meshes");
    doc.accessors = slice(first_accessors, 0, ca);
    doc.views = slice(first_views, 0, cv);
    if (doc.accessors.size() != ca || doc.views.size() != cv || first.bin.size() < cbytes) {
      throw Error(first.name, "not a vkskin bake: character section counts disagree with the file");
    }
    doc.bin = first.bin.substr(0, cbytes);
    const Json character_accessors = doc.accessors, character_views = doc.views;
    const std::string character_bin = doc.bin;
    uint64_t expected_begin = 0;
    const uint64_t total = first.meta.at("total_agents").get<uint64_t>();
    for (const Shard& s : parsed) {
      for (const char* key : {"scene", "frames", "fps", "total_agents", "character_section"}) {
        if (s.meta.at(key) != first.meta.at(key)) {
          throw Error(s.name, std::string("is from another bake than ") + first.name + " (" + key + " differs)");
        }
      }
      if (array_of(s.root, "meshes") != doc.meshes || slice(array_of(s.root, "accessors"), 0, ca) != character_accessors ||
          slice(array_of(s.root, "bufferViews"), 0, cv) != character_views || s.bin.compare(0, cbytes, character_bin) != 0) {
        throw Error(s.name, std::string("has other characters than ") + first.name);
      }
      if (s.begin < expected_begin) {
        throw Error(s.name, "agents " + std::to_string(s.begin) + ".." + std::to_string(s.end) + " overlap another shard");
      }
      if (s.begin > expected_begin) {
        throw Error(s.name, "agents " + std::to_string(expected_begin) + ".." + std::to_string(s.begin) + " are in no shard");
      }
      if (s.end < s.begin || s.end > total) throw Error(s.name, "bad agent range");
      expected_begin = s.end;

      const uint64_t node_off = doc.nodes.size(), skin_off = doc.skins.size(), sampler_off = doc.samplers.size();
      const uint64_t acc_off = doc.accessors.size() - ca, view_off = doc.views.size() - cv, byte_off = doc.bin.size() - cbytes;
      for (Json n : array_of(s.root, "nodes")) {
        if (n.contains("children")) {
          for (Json& c : n["children"]) shift(c, node_off);
        }
        if (n.contains("skin")) shift(n["skin"], skin_off);
        doc.nodes.push_back(std::move(n));
      }
      for (Json k : array_of(s.root, "skins")) {
        for (Json& j : k["joints"]) shift(j, node_off);
        doc.skins.push_back(std::move(k));
      }
      const Json accessors = array_of(s.root, "accessors"), views = array_of(s.root, "bufferViews");
      for (size_t i = ca; i < accessors.size(); ++i) {
        Json a = accessors[i];
        shift(a["bufferView"], view_off);
        doc.accessors.push_back(std::move(a));
      }
      for (size_t i = cv; i < views.size(); ++i) {
        Json v = views[i];
        shift(v["byteOffset"], byte_off);
        doc.views.push_back(std::move(v));
      }
      if (s.root.contains("animations")) {
        const Json& anim = s.root.at("animations").at(0);
        for (Json sm : anim.at("samplers")) {
          shift(sm["output"], acc_off);
          doc.samplers.push_back(std::move(sm));
        }
        for (Json ch : anim.at("channels")) {
          shift(ch["sampler"], sampler_off);
          shift(ch["target"]["node"], node_off);
          doc.channels.push_back(std::move(ch));
        }
      }
      const Json& scene = s.root.at("scenes").at(0);
      if (scene.contains("nodes")) {
        for (Json n : scene.at("nodes")) {
          shift(n, node_off);
          doc.scene_nodes.push_back(std::move(n));
        }
      }
      doc.bin += s.bin.substr(cbytes);
    }
    if (expected_begin != total) {
      throw Error(parsed.back().name, "agents " + std::to_string(expected_begin) + ".." + std::to_string(total) + " are in no shard");
    }
    doc.extras = first.meta;
    doc.extras["agents"] = {0, total};
  } catch (const Json::exception& e) {
    throw Error("merge", std::string("not a vkskin bake: ") + e.what());
  }
  return encode_glb(doc);
}

}  // namespace vkskin::io
