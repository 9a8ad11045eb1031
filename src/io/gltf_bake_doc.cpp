// SPDX-License-Identifier: MIT
#include "io/gltf_bake_doc.hpp"

#include "vkskin/model/error.hpp"

#include <utility>

namespace vkskin::io::bake_doc {

namespace {

std::string dump(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }

void put_u32(std::string& s, uint32_t v) {
  const char b[4] = {char(v & 0xff), char((v >> 8) & 0xff), char((v >> 16) & 0xff), char(v >> 24)};
  s.append(b, 4);
}

}  // namespace

uint32_t get_u32(const std::string& s, size_t at) {
  return uint32_t(uint8_t(s[at])) | uint32_t(uint8_t(s[at + 1])) << 8 | uint32_t(uint8_t(s[at + 2])) << 16 |
         uint32_t(uint8_t(s[at + 3])) << 24;
}

std::string encode_glb(const Doc& doc) {
  Json root = Json::object();
  auto put = [&](const char* key, const Json& array) {
    if (!array.empty()) root[key] = array;
  };
  put("accessors", doc.accessors);
  if (!doc.channels.empty()) {
    root["animations"] = Json::array({Json{{"channels", doc.channels}, {"name", "bake"}, {"samplers", doc.samplers}}});
  }
  root["asset"] = {{"extras", {{"vkskin_bake", doc.extras}}}, {"generator", "vkskin bake"}, {"version", "2.0"}};
  put("bufferViews", doc.views);
  root["buffers"] = Json::array({Json{{"byteLength", doc.bin.size()}}});
  put("meshes", doc.meshes);
  put("nodes", doc.nodes);
  root["scene"] = 0;
  Json scene = Json::object();
  if (!doc.scene_nodes.empty()) scene["nodes"] = doc.scene_nodes;
  root["scenes"] = Json::array({scene});
  put("skins", doc.skins);

  std::string json = dump(root);
  json.resize((json.size() + 3) & ~size_t(3), ' ');
  std::string bin = doc.bin;
  bin.resize((bin.size() + 3) & ~size_t(3), '\0');
  // A GLB's lengths are 32 bits: never write a wrapped header.
  if (uint64_t(12) + 8 + json.size() + 8 + bin.size() > UINT32_MAX) throw Error("bake", "the file would exceed a GLB's 4 GiB");
  std::string out;
  put_u32(out, kGlbMagic);
  put_u32(out, 2);
  put_u32(out, uint32_t(12 + 8 + json.size() + (bin.empty() ? 0 : 8 + bin.size())));
  put_u32(out, uint32_t(json.size()));
  put_u32(out, kJsonChunk);
  out += json;
  if (!bin.empty()) {
    put_u32(out, uint32_t(bin.size()));
    put_u32(out, kBinChunk);
    out += bin;
  }
  return out;
}

}  // namespace vkskin::io::bake_doc
