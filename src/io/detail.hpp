// Internal helpers shared by the importers (not installed, not part of the API).
#pragma once

#include "model/error.hpp"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace vkskin::io::detail {

// Largest file any importer reads (a glTF's .bin included): 1 GiB.
inline constexpr uint64_t kMaxFileBytes = uint64_t(1) << 30;

// Reads a whole file; throws Error("<file_name>: file", ...) when it cannot.
std::vector<uint8_t> read_file(const std::filesystem::path& path, const std::string& file_name,
                               const std::string& item = "file");

// "<file>: <item>" for Error.
inline std::string at(const std::string& file, const std::string& item) {
  return item.empty() ? file : file + ": " + item;
}

// Rethrows a model-layer Error (whose message lacks the file) with the file prefixed.
[[noreturn]] void rethrow_with_file(const Error& e, const std::string& file, const std::string& context);

}  // namespace vkskin::io::detail
