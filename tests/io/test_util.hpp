// Shared helpers for the importer tests.
#pragma once

#include "io/asset.hpp"
#include "model/error.hpp"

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

}  // namespace vkskin::io::test
