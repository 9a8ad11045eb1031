// SPDX-License-Identifier: MIT
// Helpers of the scene tests: files, the oracle's float32 records, scenes written on the fly.
#pragma once

#include "vkskin/model/error.hpp"
#include "vkskin/scene/scene.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace vkskin::scene_test {

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline std::filesystem::path oracle(const std::string& rel) { return std::filesystem::path(VKSKIN_ORACLE_DIR) / rel; }
inline std::filesystem::path models_dir() { return std::filesystem::path(VKSKIN_MODELS_DIR); }
inline std::filesystem::path scenes_dir() { return std::filesystem::path(VKSKIN_SCENES_DIR); }

inline std::vector<float> read_floats(const std::filesystem::path& path) {
  const std::string bytes = read_text(path);
  std::vector<float> f(bytes.size() / 4);
  std::memcpy(f.data(), bytes.data(), f.size() * 4);
  return f;
}

// The `count` floats a record {"offset": BYTES, "count": FLOATS} points at.
inline const float* record(const std::vector<float>& data, const nlohmann::json& r, size_t count) {
  const size_t offset = r.at("offset").get<size_t>() / 4;
  EXPECT_EQ(r.at("count").get<size_t>(), count);
  if (offset + count > data.size()) throw std::runtime_error("oracle record out of range");
  return data.data() + offset;
}

// A scene from text, its models resolved in data/models (a model path "Fox.glb").
inline scene::Scene parse(const std::string& text, const std::string& name = "test.json") {
  return scene::parse_scene(text, name, models_dir());
}

// The message of the Error that parsing `text` throws ("" when it parses).
inline std::string parse_error(const std::string& text, const std::string& name = "test.json") {
  try {
    parse(text, name);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace vkskin::scene_test
