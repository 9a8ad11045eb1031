// SPDX-License-Identifier: MIT
// Internal helpers shared by the importers (not installed, not part of the API).
#pragma once

#include "vkskin/model/error.hpp"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace vkskin::io::detail {

// Largest file any importer reads (a .gltf, .glb, .bin or .bvh): 256 MiB. Parsing stays well
// under SPEC 8's 10 s for 64 MB files; one limit, checked before anything is read, makes a 1 GiB
// file of whitespace fail at once instead of costing half a minute.
inline constexpr uint64_t kMaxFileBytes = uint64_t(256) << 20;
// Largest total of distinct bytes one glTF may read (its buffers' files, decoded data: URIs and
// decoded compressed views included): 1 GiB.
inline constexpr uint64_t kMaxTotalBytes = uint64_t(1) << 30;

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

namespace vkskin::io::detail {

// Overflow-checked arithmetic for offsets, strides, counts and lengths from a file: false when
// the exact result does not fit (the caller then reports the item).
inline bool checked_add(uint64_t a, uint64_t b, uint64_t& out) { return !__builtin_add_overflow(a, b, &out); }
inline bool checked_mul(uint64_t a, uint64_t b, uint64_t& out) { return !__builtin_mul_overflow(a, b, &out); }

}  // namespace vkskin::io::detail
