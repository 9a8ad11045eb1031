// Every malformed input gives a vkskin::Error naming the file and the item, never a crash.
#include "test_util.hpp"

using namespace vkskin::io;
using namespace vkskin::io::test;

TEST(Malformed, DumpAll) {
  for (const auto& entry : std::filesystem::directory_iterator(VKSKIN_CORPUS_DIR)) {
    const auto ext = entry.path().extension();
    if (ext != ".glb" && ext != ".gltf" && ext != ".bvh") continue;
    std::printf("%-28s %s\n", entry.path().filename().string().c_str(), load_error(entry.path()).c_str());
  }
}
