// SPDX-License-Identifier: MIT
#include "vkskin/io/asset.hpp"

#include "io/detail.hpp"
#include "vkskin/model/text.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <system_error>

namespace vkskin::io {

namespace detail {

std::vector<uint8_t> read_file(const std::filesystem::path& path, const std::string& file_name,
                               const std::string& item) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) {
    throw Error(at(file_name, item), "cannot open '" + printable(path.string()) + "': no such file", ErrorCode::Io);
  }
  if (!std::filesystem::is_regular_file(status)) {
    throw Error(at(file_name, item), "'" + printable(path.string()) + "' is not a regular file", ErrorCode::Io);
  }
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) {
    throw Error(at(file_name, item), "cannot read the size of '" + printable(path.string()) + "': " + ec.message(), ErrorCode::Io);
  }
  if (size > kMaxFileBytes) {
    throw Error(at(file_name, item), "file is " + std::to_string(size) + " bytes, more than the limit of " +
                                         std::to_string(kMaxFileBytes), ErrorCode::Limit);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw Error(at(file_name, item), "cannot open '" + printable(path.string()) + "'", ErrorCode::Io);
  }
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size))) {
    throw Error(at(file_name, item), "cannot read '" + printable(path.string()) + "'", ErrorCode::Io);
  }
  return bytes;
}

void rethrow_with_file(const Error& e, const std::string& file, const std::string& context) {
  std::string item = context;
  if (!e.item().empty()) {
    item = item.empty() ? e.item() : item + ": " + e.item();
  }
  throw Error(at(file, item), e.problem(), e.code());
}

}  // namespace detail

std::optional<SourceFile> identify_file(const std::filesystem::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return std::nullopt;
  return SourceFile{path.string(), uint64_t(st.st_dev), uint64_t(st.st_ino)};
}

Asset load_model(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".gltf" || ext == ".glb") {
    return load_gltf(path);
  }
  if (ext == ".bvh") {
    return load_bvh(path);
  }
  throw Error(path.filename().string(), "unknown model format '" + printable(ext) + "' (expected .gltf, .glb or .bvh)", ErrorCode::Unsupported);
}

}  // namespace vkskin::io
