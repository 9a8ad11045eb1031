// SPDX-License-Identifier: MIT
// Shared helpers for the importer tests.
#pragma once

#include "vkskin/io/asset.hpp"
#include "vkskin/model/error.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace vkskin::io::test {

inline std::filesystem::path model_path(const std::string& name) { return std::filesystem::path(VKSKIN_MODELS_DIR) / name; }
inline std::filesystem::path corpus_path(const std::string& name) { return std::filesystem::path(VKSKIN_CORPUS_DIR) / name; }

inline std::string load_error(const std::filesystem::path& path) {
  try {
    (void)load_model(path);
  } catch (const vkskin::Error& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("NON-VKSKIN EXCEPTION: ") + e.what();
  }
  return "NO ERROR";
}

inline std::vector<uint8_t> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Standard base64 (for data: URIs of hand-built files).
inline std::string base64(const std::vector<uint8_t>& b) {
  static const char* abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < b.size(); i += 3) {
    const uint32_t v = (uint32_t(b[i]) << 16) | (i + 1 < b.size() ? uint32_t(b[i + 1]) << 8 : 0) |
                       (i + 2 < b.size() ? uint32_t(b[i + 2]) : 0);
    out += abc[(v >> 18) & 63];
    out += abc[(v >> 12) & 63];
    out += i + 1 < b.size() ? abc[(v >> 6) & 63] : '=';
    out += i + 2 < b.size() ? abc[v & 63] : '=';
  }
  return out;
}

}  // namespace vkskin::io::test
