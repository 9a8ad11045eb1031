// vkskin merge: shard files of one bake joined into the file the unsharded bake writes, byte for
// byte (SPEC 11; io/gltf_writer.hpp checks that the shards belong together and tile the agents).
#include "app/commands.hpp"
#include "app/common.hpp"
#include "app/output.hpp"

#include "io/gltf_writer.hpp"
#include "model/error.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

namespace vkskin::app {

namespace {

// A GLB's length field is 32 bits, so no shard is larger than 4 GiB.
constexpr uint64_t kMaxShardBytes = uint64_t(4) << 30;

std::string read_shard(const std::string& path) {
  const std::string label = file_label(path);
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw Error(label, std::string("cannot read: ") + std::strerror(errno), ErrorCode::Io);
  if (!S_ISREG(st.st_mode)) throw Error(label, "is not a regular file", ErrorCode::Io);
  if (uint64_t(st.st_size) > kMaxShardBytes) throw Error(label, "is larger than a GLB can be (4 GiB)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(label, "cannot be opened");
  std::string bytes(size_t(st.st_size), '\0');
  in.read(bytes.data(), std::streamsize(bytes.size()));
  if (!in || in.peek() != std::char_traits<char>::eof()) throw Error(label, "changed while it was read");
  return bytes;
}

}  // namespace

int run_merge(const MergeArgs& args) {
  try {
    OutputFile out(args.out, args.shards);
    std::vector<std::string> shards, names;
    for (const std::string& path : args.shards) {
      shards.push_back(read_shard(path));
      names.push_back(file_label(path));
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
