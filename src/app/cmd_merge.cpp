// SPDX-License-Identifier: MIT
// vkskin merge: shard files of one bake joined into the file the unsharded bake writes, byte for
// byte (SPEC 11; io/gltf_writer.hpp checks that the shards belong together and tile the agents).
#include "app/commands.hpp"
#include "app/common.hpp"
#include "app/output.hpp"

#include "vkskin/io/gltf_writer.hpp"
#include "vkskin/model/error.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

namespace vkskin::app {

namespace {

// All shards are held at once: together at most 4 x the largest file merge writes (each shard
// repeats the character section), checked on their sizes before anything is read.
constexpr uint64_t kMaxShardsBytes = 4 * io::kMaxBakeFileBytes;

uint64_t shard_size(const std::string& path) {
  const std::string label = file_label(path);
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw Error(label, std::string("cannot read: ") + std::strerror(errno), ErrorCode::Io);
  if (!S_ISREG(st.st_mode)) throw Error(label, "is not a regular file", ErrorCode::Io);
  if (uint64_t(st.st_size) > io::kMaxBakeFileBytes) {
    throw Error(label, "is larger than a vkskin bake can be (" + std::to_string(io::kMaxBakeFileBytes >> 20) + " MiB)");
  }
  return uint64_t(st.st_size);
}

std::string read_shard(const std::string& path, uint64_t size) {
  const std::string label = file_label(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(label, "cannot be opened");
  std::string bytes(size_t(size), '\0');
  in.read(bytes.data(), std::streamsize(bytes.size()));
  if (!in || in.peek() != std::char_traits<char>::eof()) throw Error(label, "changed while it was read");
  return bytes;
}

}  // namespace

int run_merge(const MergeArgs& args) {
  try {
    OutputFile out(args.out, args.shards);
    std::vector<uint64_t> sizes;
    uint64_t total = 0;
    for (const std::string& path : args.shards) total += sizes.emplace_back(shard_size(path));
    if (total > kMaxShardsBytes) {
      throw Error("merge", "the shards add up to " + std::to_string(total >> 20) + " MiB, more than merge reads at once (" +
                               std::to_string(kMaxShardsBytes >> 20) + " MiB)");
    }
    std::vector<std::string> shards, names;
    for (size_t i = 0; i < args.shards.size(); ++i) {
      shards.push_back(read_shard(args.shards[i], sizes[i]));
      names.push_back(file_label(args.shards[i]));
    }
    out.write(io::merge_bake_glbs(shards, names));
    out.commit();
    return 0;
  } catch (...) {
    // Every error names its shard (or the output) already.
    return report_exception("merge", false);
  }
}

}  // namespace vkskin::app
