// SPDX-License-Identifier: MIT
// A small .gltf with external buffers for the CLI tests: SimpleSkin.gltf (2 joints, 10 vertices,
// one animation) with each data: buffer written to its own .bin file, plus an image it names.
#pragma once

#include "cli.hpp"

#include <cstring>
#include <fstream>

namespace vkskin::cli_test {

inline std::string base64_decode(const std::string& s) {
  std::string out;
  uint32_t acc = 0;
  int bits = 0;
  for (char c : s) {
    int v = c >= 'A' && c <= 'Z' ? c - 'A' : c >= 'a' && c <= 'z' ? c - 'a' + 26 : c >= '0' && c <= '9' ? c - '0' + 52
            : c == '+' ? 62 : c == '/' ? 63 : -1;
    if (v < 0) continue;
    acc = (acc << 6) | uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(char((acc >> bits) & 0xff));
    }
  }
  return out;
}

// dir/m/ext.gltf: SimpleSkin.gltf with its buffers in ext.bin, ext1.bin, ... and an image tex.png.
inline std::filesystem::path write_external_gltf(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir / "m");
  nlohmann::json g = nlohmann::json::parse(read_text(std::filesystem::path(VKSKIN_MODELS_DIR) / "SimpleSkin.gltf"));
  for (size_t b = 0; b < g["buffers"].size(); ++b) {
    const std::string uri = g["buffers"][b]["uri"];
    const std::string name = b == 0 ? "ext.bin" : "ext" + std::to_string(b) + ".bin";
    std::ofstream(dir / "m" / name, std::ios::binary) << base64_decode(uri.substr(uri.find(',') + 1));
    g["buffers"][b]["uri"] = name;
  }
  g["images"] = nlohmann::json::array({{{"uri", "tex.png"}}});
  std::ofstream(dir / "m" / "tex.png") << "not really a png";
  std::ofstream(dir / "m" / "ext.gltf") << g.dump(1);
  return dir / "m" / "ext.gltf";
}

// Multiplies every weight of the .gltf's WEIGHTS_0 (float, in its external .bin) by `factor`.
inline void scale_weights(const std::filesystem::path& gltf, float factor) {
  const nlohmann::json g = nlohmann::json::parse(read_text(gltf));
  const nlohmann::json& accessor = g["accessors"][g["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"].get<size_t>()];
  const nlohmann::json& view = g["bufferViews"][accessor["bufferView"].get<size_t>()];
  const std::filesystem::path bin = gltf.parent_path() / g["buffers"][view["buffer"].get<size_t>()]["uri"].get<std::string>();
  std::string bytes = read_text(bin);
  const size_t first = view.value("byteOffset", size_t(0)) + accessor.value("byteOffset", size_t(0));
  for (size_t i = 0; i < 4 * accessor["count"].get<size_t>(); ++i) {
    float w;
    std::memcpy(&w, bytes.data() + first + 4 * i, 4);
    w *= factor;
    std::memcpy(bytes.data() + first + 4 * i, &w, 4);
  }
  std::ofstream(bin, std::ios::binary) << bytes;
}

}  // namespace vkskin::cli_test
