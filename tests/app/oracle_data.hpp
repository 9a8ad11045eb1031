// Reading the expected results in data/oracle (see its README): a manifest's
// {"offset": BYTES, "count": FLOATS} records point into a float32 little-endian .bin.
#pragma once

#include "cli.hpp"

#include <cstring>
#include <stdexcept>

namespace vkskin::cli_test {

inline std::filesystem::path oracle(const std::string& rel) { return std::filesystem::path(VKSKIN_ORACLE_DIR) / rel; }

inline std::vector<float> read_floats(const std::filesystem::path& path) {
  const std::string bytes = read_text(path);
  std::vector<float> f(bytes.size() / 4);
  std::memcpy(f.data(), bytes.data(), f.size() * 4);
  return f;
}

// The `count` floats a record points at; a record past the end of the data is an error.
inline const float* record(const std::vector<float>& data, const nlohmann::json& r, size_t count) {
  const size_t offset = r.at("offset").get<size_t>() / 4;
  EXPECT_EQ(r.at("count").get<size_t>(), count);
  if (offset + count > data.size()) throw std::runtime_error("oracle record out of range");
  return data.data() + offset;
}

}  // namespace vkskin::cli_test
