#include "app/common.hpp"

#include "model/error.hpp"

#include <cstdio>
#include <fstream>
#include <random>

namespace vkskin::app {

int report_error(const std::string& message) {
  std::string line = message;
  for (char& c : line) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  std::fprintf(stderr, "error: %s\n", line.c_str());
  return kExitError;
}

void print_warnings(const io::Asset& asset) {
  for (const std::string& w : asset.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
}

void write_file_atomic(const std::filesystem::path& path, const std::string& contents) {
  const std::string name = path.filename().string();
  std::filesystem::path dir = path.parent_path();
  if (dir.empty()) dir = ".";
  std::random_device seed;
  const std::filesystem::path temp = dir / ("." + name + ".tmp" + std::to_string(seed()));
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(path.string(), "cannot create the output file");
    out.write(contents.data(), std::streamsize(contents.size()));
    out.close();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(temp, ignored);
      throw Error(path.string(), "cannot write the output file");
    }
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    throw Error(path.string(), "cannot move the output into place: " + ec.message());
  }
}

io::Asset load_asset_or_w1(const std::string& file) {
  if (!file.empty()) return io::load_model(file);
  Character w1 = make_w1_character();
  io::Asset asset;
  asset.file_name = "W1";
  asset.skeleton = std::move(w1.skeleton);
  for (size_t j = 0; j < asset.skeleton.joint_count(); ++j) asset.joint_of_node.push_back(int32_t(j));
  asset.clips.push_back(std::move(w1.clip));
  asset.meshes.push_back(std::move(w1.mesh));
  asset.primitives.push_back(io::SkinnedPrimitive{-1, 0, 0, 0, 0});
  return asset;
}

std::optional<size_t> resolve_clip(const io::Asset& asset, const std::optional<std::string>& clip) {
  if (asset.clips.empty()) {
    if (clip) throw Error(asset.file_name + ": --clip " + *clip, "the file has no animation");
    return std::nullopt;
  }
  if (!clip) return 0;
  const std::string& wanted = *clip;
  const bool numeric = !wanted.empty() && wanted.find_first_not_of("0123456789") == std::string::npos;
  if (numeric) {
    const unsigned long index = std::stoul(wanted);
    if (index >= asset.clips.size()) {
      throw Error(asset.file_name + ": --clip " + wanted,
                  "no such animation (the file has " + std::to_string(asset.clips.size()) + ")");
    }
    return size_t(index);
  }
  for (size_t c = 0; c < asset.clips.size(); ++c) {
    if (asset.clips[c].name == wanted) return c;
  }
  throw Error(asset.file_name + ": --clip " + wanted, "no animation has that name");
}

}  // namespace vkskin::app
