// SPDX-License-Identifier: MIT
// merge_bake_glbs (io/gltf_writer.hpp): shards parsed back into a bake_doc::Doc, checked, their
// agent sections appended with shifted indices, encoded by the writer's own encoder.
//
// A shard is trusted for nothing it says (docs/bake.md "Baked files"): before anything of it is used it
// must load as glTF with the importer's own checks and bounds (node graph, indices, accessor
// ranges, SPEC 8's depth and memory), be the exact canonical JSON the writer prints, and agree
// with what its asset.extras.vkskin_bake claims (agent and frame counts, the character section's
// meshes, accessors, views and bytes, each reference on its side of the section). The merged
// file is loaded again before it is returned, so merge never writes a file vkskin cannot read.
#include "vkskin/io/asset.hpp"
#include "io/detail.hpp"
#include "io/gltf_bake_doc.hpp"
#include "vkskin/io/gltf_writer.hpp"
#include "vkskin/io/strict_json.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"

#include <algorithm>
#include <cmath>

namespace vkskin::io {

using namespace bake_doc;

namespace {

// A bake's JSON nests 6 levels (animations[0].channels[k].target.node).
constexpr size_t kMaxBakeJsonDepth = 8;

struct Section {
  uint64_t accessors = 0, views = 0, bytes = 0, meshes = 0;
};

struct Shard {
  std::string name;
  Json root;
  std::string bin;
  Json meta;
  uint64_t begin = 0, end = 0;
  Section section;
  size_t json_bytes = 0;
};

// Reads the shard's JSON with errors that name the shard and the item, never library text.
class Reader {
 public:
  explicit Reader(const std::string& name) : name_(name) {}
  [[noreturn]] void fail(const std::string& item, const std::string& problem) const {
    throw Error(name_ + ": " + item, problem);
  }
  const Json& at(const Json& object, const char* key, const std::string& where) const {
    if (!object.is_object()) fail(where, "is not an object");
    const auto it = object.find(key);
    if (it == object.end()) fail(where, std::string("has no \"") + key + "\"");
    return *it;
  }
  uint64_t count(const Json& v, const std::string& where, uint64_t max = UINT32_MAX) const {
    if (!v.is_number_integer() || (v.is_number_integer() && !v.is_number_unsigned() && v.get<int64_t>() < 0)) {
      fail(where, "is not a non-negative integer");
    }
    const uint64_t n = v.get<uint64_t>();
    if (n > max) fail(where, std::to_string(n) + " is out of range (at most " + std::to_string(max) + ")");
    return n;
  }
  uint64_t count_at(const Json& object, const char* key, const std::string& where, uint64_t max = UINT32_MAX) const {
    return count(at(object, key, where), where + "." + key, max);
  }
  const Json& array_at(const Json& object, const char* key) const {
    static const Json empty = Json::array();
    const auto it = object.find(key);
    if (it == object.end()) return empty;
    if (!it->is_array()) fail(key, "is not an array");
    return *it;
  }

 private:
  const std::string& name_;
};

std::string range_text(uint64_t a, uint64_t b) { return "[" + std::to_string(a) + ", " + std::to_string(b) + ")"; }

// Only the properties the writer writes: anything else (sparse accessors, strides, uris) would be
// copied into the merged file without the index shifts it needs.
void check_properties(const Json& array, const char* what, std::initializer_list<const char*> allowed, const Reader& r) {
  for (size_t i = 0; i < array.size(); ++i) {
    if (!array[i].is_object()) r.fail(std::string(what) + " " + std::to_string(i), "is not an object");
    for (auto it = array[i].begin(); it != array[i].end(); ++it) {
      const std::string& key = it.key();  // a named copy: clang 14 cannot capture a structured binding
      if (std::find_if(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; }) == allowed.end()) {
        r.fail(std::string(what) + " " + std::to_string(i), "has \"" + printable(key) + "\", which vkskin bake never writes");
      }
    }
  }
}

// Every reference of the shard on its side of the character section, and the counts the
// metadata claims equal to the file's content.
void check_layout(const Shard& s, const Reader& r) {
  check_properties(r.array_at(s.root, "accessors"), "accessor", {"bufferView", "byteOffset", "componentType", "count", "type", "min", "max"}, r);
  check_properties(r.array_at(s.root, "bufferViews"), "bufferView", {"buffer", "byteOffset", "byteLength", "target"}, r);
  check_properties(r.array_at(s.root, "buffers"), "buffer", {"byteLength"}, r);
  check_properties(r.array_at(s.root, "nodes"), "node", {"name", "children", "mesh", "skin", "translation", "rotation", "scale"}, r);
  check_properties(r.array_at(s.root, "skins"), "skin", {"inverseBindMatrices", "joints"}, r);
  const Section& cs = s.section;
  const Json& meshes = r.array_at(s.root, "meshes");
  const Json& accessors = r.array_at(s.root, "accessors");
  const Json& views = r.array_at(s.root, "bufferViews");
  const std::string where = "asset.extras.vkskin_bake.character_section";
  if (meshes.size() != cs.meshes) {
    r.fail(where + ".meshes", "claims " + std::to_string(cs.meshes) + " meshes, the file has " + std::to_string(meshes.size()));
  }
  if (cs.accessors > accessors.size() || cs.views > views.size() || cs.bytes > s.bin.size() || cs.bytes % 4 != 0) {
    r.fail(where, "claims more accessors, views or bytes than the file has");
  }
  auto character_accessor = [&](const Json& v, const std::string& item) {
    if (r.count(v, item) >= cs.accessors) r.fail(item, "refers to an accessor outside the character section");
  };
  for (size_t m = 0; m < meshes.size(); ++m) {
    const std::string item = "mesh " + std::to_string(m);
    for (const Json& p : r.array_at(meshes[m], "primitives")) {
      for (const auto& [name, index] : r.at(p, "attributes", item).items()) character_accessor(index, item + " attribute " + name);
      if (p.contains("indices")) character_accessor(p.at("indices"), item + " indices");
    }
  }
  for (size_t k = 0; k < r.array_at(s.root, "skins").size(); ++k) {
    const Json& skin = s.root.at("skins").at(k);
    character_accessor(r.at(skin, "inverseBindMatrices", "skin " + std::to_string(k)), "skin " + std::to_string(k));
  }
  for (size_t a = 0; a < accessors.size(); ++a) {
    const std::string item = "accessor " + std::to_string(a);
    const bool character = a < cs.accessors;
    if ((r.count_at(accessors[a], "bufferView", item) < cs.views) != character) {
      r.fail(item, "uses a bufferView on the other side of the character section");
    }
  }
  for (size_t v = 0; v < views.size(); ++v) {
    const std::string item = "bufferView " + std::to_string(v);
    const uint64_t offset = r.count_at(views[v], "byteOffset", item, s.bin.size());
    const uint64_t length = r.count_at(views[v], "byteLength", item, s.bin.size());
    if (v < cs.views ? offset + length > cs.bytes : offset < cs.bytes) {
      r.fail(item, "bytes " + range_text(offset, offset + length) + " lie on the other side of the character section");
    }
  }
  // Frames: every key-time accessor holds one key or one per frame of the claimed range.
  const Json& frames = r.at(s.meta, "frames", "asset.extras.vkskin_bake");
  if (!frames.is_array() || frames.size() != 2) r.fail("asset.extras.vkskin_bake.frames", "is not [first, end]");
  const uint64_t f0 = r.count(frames[0], "asset.extras.vkskin_bake.frames");
  const uint64_t f1 = r.count(frames[1], "asset.extras.vkskin_bake.frames");
  if (f1 <= f0) r.fail("asset.extras.vkskin_bake.frames", "is an empty range " + range_text(f0, f1));
  const Json& animations = r.array_at(s.root, "animations");
  if (animations.size() > 1) r.fail("animations", "a bake has one animation");
  for (const Json& anim : animations) {
    const Json& samplers = r.array_at(anim, "samplers");
    for (size_t k = 0; k < samplers.size(); ++k) {
      const std::string item = "sampler " + std::to_string(k);
      const uint64_t input = r.count_at(samplers[k], "input", item);
      character_accessor(samplers[k].at("input"), item + " input");
      if (r.count_at(samplers[k], "output", item) < cs.accessors) r.fail(item, "output lies in the character section");
      const uint64_t keys = r.count_at(accessors.at(input), "count", "accessor " + std::to_string(input));
      if (keys != 1 && keys != f1 - f0) {
        r.fail(item, std::to_string(keys) + " keys, but the bake claims frames " + range_text(f0, f1));
      }
    }
    const Json& channels = r.array_at(anim, "channels");
    for (size_t k = 0; k < channels.size(); ++k) {
      const std::string item = "channel " + std::to_string(k);
      (void)r.count_at(channels[k], "sampler", item);
      (void)r.count_at(r.at(channels[k], "target", item), "node", item + ".target");
    }
  }
  // Agents: the scene's roots are the agent nodes, one per claimed agent, each followed by its
  // own nodes: every child stays inside its agent's block.
  const Json& scenes = r.array_at(s.root, "scenes");
  if (scenes.size() != 1) r.fail("scenes", "a bake has one scene");
  const Json& roots = r.array_at(scenes[0], "nodes");
  if (roots.size() != s.end - s.begin) {
    r.fail("asset.extras.vkskin_bake.agents", "claims " + std::to_string(s.end - s.begin) + " agents " +
                                                  range_text(s.begin, s.end) + ", the file holds " +
                                                  std::to_string(roots.size()));
  }
  const Json& nodes = r.array_at(s.root, "nodes");
  for (size_t k = 0; k < roots.size(); ++k) {
    const uint64_t first = r.count(roots[k], "scene node " + std::to_string(k));
    const uint64_t next = k + 1 < roots.size() ? r.count(roots[k + 1], "scene node " + std::to_string(k + 1)) : nodes.size();
    if ((k == 0 && first != 0) || next <= first || next > nodes.size()) {
      r.fail("scene node " + std::to_string(k), "agent nodes are not in order, one block per agent");
    }
    for (uint64_t n = first; n < next; ++n) {
      for (const Json& c : r.array_at(nodes[n], "children")) {
        const uint64_t child = r.count(c, "node " + std::to_string(n) + " child");
        if (child <= first || child >= next) r.fail("node " + std::to_string(n), "has a child outside its agent's nodes");
      }
    }
  }
}

Shard parse_shard(const std::string& bytes, const std::string& name) {
  Shard s;
  s.name = name;
  const Reader r(s.name);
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
  const std::string_view text(bytes.data() + 20, json_len);
  s.json_bytes = json_len;
  s.root = parse_strict_json<Json>(text, name + ": JSON", kMaxBakeJsonDepth);
  // What the writer prints for this content, byte for byte: no unknown property, extras or
  // other formatting can ride along into the merged file.
  if (s.root.dump(-1, ' ', false, Json::error_handler_t::replace) != text.substr(0, text.find_last_not_of(' ') + 1)) {
    throw fail("the JSON chunk is not as vkskin bake writes it (edited or from another tool)");
  }
  // The importer's checks, with its bounds, on every shard that has nodes (an empty shard, a
  // valid bake of no agents, holds only the character section, which the merged file's reload
  // checks): a hostile shard costs no more than loading it.
  if (!r.array_at(s.root, "nodes").empty()) {
    (void)load_gltf_memory(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), name, {}, true);
  }
  const Json& asset_json = r.at(s.root, "asset", "JSON");
  const Json& extras = asset_json.contains("extras") ? asset_json.at("extras") : Json();
  if (!extras.is_object() || !extras.contains("vkskin_bake")) throw fail("asset.extras.vkskin_bake is missing");
  s.meta = extras.at("vkskin_bake");
  const std::string meta = "asset.extras.vkskin_bake";
  if (!s.meta.is_object() || s.meta.value("format", Json()) != Json("vkskin-bake/1")) {
    r.fail(meta + ".format", "is not \"vkskin-bake/1\"");
  }
  const Json& agents = r.at(s.meta, "agents", meta);
  if (!agents.is_array() || agents.size() != 2) r.fail(meta + ".agents", "is not [first, end]");
  s.begin = r.count(agents[0], meta + ".agents");
  s.end = r.count(agents[1], meta + ".agents");
  const uint64_t total = r.count_at(s.meta, "total_agents", meta);
  if (s.end < s.begin || s.end > total) {
    r.fail(meta + ".agents", range_text(s.begin, s.end) + " is not a range of the " + std::to_string(total) + " agents");
  }
  const Json& fps = r.at(s.meta, "fps", meta);
  if (!fps.is_number() || !(fps.get<double>() > 0.0) || !std::isfinite(fps.get<double>())) {
    r.fail(meta + ".fps", "is not a positive number");
  }
  if (!r.at(s.meta, "scene", meta).is_string()) r.fail(meta + ".scene", "is not a string");
  const std::string where = meta + ".character_section";
  const Json& section = r.at(s.meta, "character_section", meta);
  s.section = {r.count_at(section, "accessors", where), r.count_at(section, "bufferViews", where),
               r.count_at(section, "bytes", where), r.count_at(section, "meshes", where)};
  const uint64_t length = r.count_at(r.array_at(s.root, "buffers").at(0), "byteLength", "buffer 0", s.bin.size());
  if (s.bin.size() - length > 3) throw fail("buffer length disagrees with the BIN chunk");
  s.bin.resize(size_t(length));
  check_layout(s, r);
  return s;
}

Json slice(const Json& array, size_t from, size_t to) {
  Json out = Json::array();
  for (size_t i = from; i < to && i < array.size(); ++i) out.push_back(array[i]);
  return out;
}

// Checked by parse_shard: every shifted value is an unsigned integer.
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
  const Section& cs = first.section;
  const size_t ca = size_t(cs.accessors), cv = size_t(cs.views), cbytes = size_t(cs.bytes);
  // The merged size, known before any work: a file vkskin could not load again is refused.
  uint64_t estimate = cbytes;
  for (const Shard& s : parsed) estimate += (s.bin.size() - s.section.bytes) + s.json_bytes;
  if (estimate > kMaxBakeFileBytes) {
    throw Error("merge", "the merged file would be about " + std::to_string(estimate >> 20) +
                             " MiB, more than vkskin reads (" + std::to_string(kMaxBakeFileBytes >> 20) + " MiB)");
  }
  Doc doc;
  const Reader fr(first.name);
  doc.meshes = fr.array_at(first.root, "meshes");
  doc.accessors = slice(fr.array_at(first.root, "accessors"), 0, ca);
  doc.views = slice(fr.array_at(first.root, "bufferViews"), 0, cv);
  doc.bin = first.bin.substr(0, cbytes);
  const Json character_accessors = doc.accessors, character_views = doc.views;
  const std::string character_bin = doc.bin;
  uint64_t expected_begin = 0;
  const uint64_t total = first.meta.at("total_agents").get<uint64_t>();
  const Shard* previous = nullptr;
  for (const Shard& s : parsed) {
    const Reader r(s.name);
    for (const char* key : {"scene", "frames", "fps", "total_agents", "character_section"}) {
      if (s.meta.at(key) != first.meta.at(key)) {
        throw Error(s.name, std::string("is from another bake than ") + first.name + " (" + key + " differs)");
      }
    }
    if (r.array_at(s.root, "meshes") != doc.meshes || slice(r.array_at(s.root, "accessors"), 0, ca) != character_accessors ||
        slice(r.array_at(s.root, "bufferViews"), 0, cv) != character_views || s.bin.compare(0, cbytes, character_bin) != 0) {
      throw Error(s.name, std::string("has other characters than ") + first.name);
    }
    if (s.begin < expected_begin) {
      throw Error(s.name, "agents " + range_text(s.begin, s.end) + " overlap agents " +
                              range_text(previous->begin, previous->end) + " of " + previous->name);
    }
    if (s.begin > expected_begin) {
      throw Error(s.name, "agents " + range_text(expected_begin, s.begin) + " are in no shard (this shard starts at agent " +
                              std::to_string(s.begin) + ")");
    }
    expected_begin = s.end;
    previous = &s;

    const uint64_t node_off = doc.nodes.size(), skin_off = doc.skins.size(), sampler_off = doc.samplers.size();
    const uint64_t acc_off = doc.accessors.size() - ca, view_off = doc.views.size() - cv, byte_off = doc.bin.size() - cbytes;
    for (Json n : r.array_at(s.root, "nodes")) {
      if (n.contains("children")) {
        for (Json& c : n["children"]) shift(c, node_off);
      }
      if (n.contains("skin")) shift(n["skin"], skin_off);
      doc.nodes.push_back(std::move(n));
    }
    for (Json k : r.array_at(s.root, "skins")) {
      for (Json& j : k["joints"]) shift(j, node_off);
      doc.skins.push_back(std::move(k));
    }
    const Json& accessors = r.array_at(s.root, "accessors");
    const Json& views = r.array_at(s.root, "bufferViews");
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
    for (const Json& anim : r.array_at(s.root, "animations")) {
      for (Json sm : r.array_at(anim, "samplers")) {
        shift(sm["output"], acc_off);
        doc.samplers.push_back(std::move(sm));
      }
      for (Json ch : r.array_at(anim, "channels")) {
        shift(ch["sampler"], sampler_off);
        shift(ch["target"]["node"], node_off);
        doc.channels.push_back(std::move(ch));
      }
    }
    for (Json n : r.array_at(s.root.at("scenes").at(0), "nodes")) {
      shift(n, node_off);
      doc.scene_nodes.push_back(std::move(n));
    }
    doc.bin += s.bin.substr(cbytes);
  }
  if (expected_begin != total) {
    throw Error(parsed.back().name, "agents " + range_text(expected_begin, total) + " of " + std::to_string(total) +
                                        " are in no shard (this shard ends at agent " + std::to_string(expected_begin) + ")");
  }
  doc.extras = first.meta;
  doc.extras["agents"] = {0, total};
  std::string merged = encode_glb(doc);
  // The guarantee, checked rather than assumed: the merged file loads with every check of vkskin's
  // importer, and holds every agent.
  try {
    const Asset check = load_gltf_memory(reinterpret_cast<const uint8_t*>(merged.data()), merged.size(), "merged", {}, true);
    (void)check;
  } catch (const Error& e) {
    throw Error("merge", std::string("the merged file does not load (") + e.what() + "): a shard is not a vkskin bake");
  }
  return merged;
}

}  // namespace vkskin::io
