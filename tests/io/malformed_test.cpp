// SPDX-License-Identifier: MIT
// Every malformed input gives a vkskin::Error whose message names the file and the item (SPEC
// section 8), never a crash. The files are in tests/io/corpus (make_corpus.py writes the glTF ones;
// crash-*/ fuzz findings are kept there too and must load or fail cleanly).
#include "test_util.hpp"

using namespace vkskin::io;
using namespace vkskin::io::test;

namespace {

struct Expect {
  const char* file;
  const char* item;     // must appear right after "<file>: "
  const char* problem;  // must appear in the message
};

const Expect kCases[] = {
    {"bad_magic.glb", "GLB header", "wrong magic"},
    {"truncated.glb", "GLB header", "truncated"},
    {"truncated_chunk.glb", "GLB chunk 0", "truncated"},
    {"truncated_bin_chunk.glb", "GLB chunk 1", "truncated"},
    {"empty.glb", "GLB header", "shorter than"},
    {"accessor_oob.gltf", "accessor 0", "exceeds bufferView 0 (36 bytes)"},
    {"bufferview_oob.gltf", "bufferView 3", "exceeds buffer 0 (284 bytes)"},
    {"bufferview_index_oob.gltf", "accessor 0", "bufferView 17 does not exist"},
    {"bad_component.gltf", "accessor 0", "bad component type 5124"},
    {"bad_component_code.gltf", "accessor 2", "bad component type 7777"},
    {"joint_oob.gltf", "mesh 0 primitive 0", "joint index 7 is out of range"},
    {"skin_joint_oob.gltf", "skin 0", "node 9, which does not exist"},
    {"cycle.gltf", "node ", "cyclic node graph"},
    {"self_cycle.gltf", "node 2", "cyclic node graph"},
    {"nan_key.gltf", "animation 0 sampler 0", "key 1 time is nan"},
    {"decreasing_times.gltf", "animation 0 sampler 0", "key 2 time 0.5 decreases"},
    {"channel_node_oob.gltf", "animation 0 channel 0", "target node 40 does not exist"},
    {"output_count.gltf", "animation 0 sampler 0", "has 2 elements for 3 keys"},
    {"mesh_oob.gltf", "node 0", "mesh 3 does not exist"},
    {"uri_escape.gltf", "buffer 0", "leaves the model's folder"},
    {"uri_escape_nested.gltf", "buffer 0", "leaves the model's folder"},
    {"uri_absolute.gltf", "buffer 0", "absolute path"},
    {"uri_scheme.gltf", "buffer 0", "scheme"},
    {"uri_missing.gltf", "buffer 0", "file not found"},
    {"deep_json.gltf", "JSON", "nested deeper than 64"},
    {"not_json.gltf", "JSON", "parse error"},
    {"bvh_missing_brace.bvh", "line 8", "expected \"{\""},
    {"bvh_bad_channel.bvh", "line 9", "unknown channel \"Wrotation\""},
    {"bvh_channel_count.bvh", "line 9", "channel count 9"},
    {"bvh_truncated_motion.bvh", "line 22", "truncated MOTION data: frame 2 of 3"},
    {"bvh_nan_value.bvh", "line 20", "not a finite number"},
    {"bvh_bad_number.bvh", "line 20", "not a number"},
    {"bvh_zero_frame_time.bvh", "line 18", "Frame Time 0 must be positive"},
    {"bvh_no_motion.bvh", "line 16", "unexpected end of file"},
    {"bvh_not_bvh.bvh", "line 1", "HIERARCHY"},
    {"bvh_huge_frames.bvh", "line 17", "more than the file can hold"},
    {"bvh_deep.bvh", "line ", "nested deeper than 256"},
};

}  // namespace

TEST(Malformed, EachGivesAClearError) {
  for (const Expect& e : kCases) {
    SCOPED_TRACE(e.file);
    ASSERT_TRUE(std::filesystem::exists(corpus_path(e.file)));
    const std::string msg = load_error(corpus_path(e.file));
    const std::string prefix = std::string(e.file) + ": " + e.item;
    EXPECT_EQ(msg.rfind(prefix, 0), 0u) << msg;
    EXPECT_NE(msg.find(e.problem), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
  }
}

TEST(Malformed, InMemoryGltfCannotReachFiles) {
  // Without a folder, external URIs are refused (the fuzzer relies on this).
  const auto bytes = read_bytes(corpus_path("good.gltf"));
  try {
    (void)load_gltf_memory(bytes.data(), bytes.size(), "mem.gltf", {}, false);
    FAIL() << "no error";
  } catch (const vkskin::Error& e) {
    EXPECT_NE(std::string(e.what()).find("mem.gltf: buffer 0"), std::string::npos) << e.what();
  }
}

TEST(Malformed, MissingFileAndUnknownExtension) {
  EXPECT_NE(load_error(corpus_path("no_such_file.glb")).find("no_such_file.glb: file"), std::string::npos);
  EXPECT_NE(load_error(corpus_path("make_corpus.py")).find("make_corpus.py: unknown model format"), std::string::npos);
}

// Every truncation of a valid GLB and BVH fails cleanly (or loads), never crashes.
TEST(Malformed, EveryTruncationIsClean) {
  const auto glb = read_bytes(corpus_path("good.glb"));
  for (size_t n = 0; n < glb.size(); n += 3) {
    try {
      (void)load_gltf_memory(glb.data(), n, "cut.glb", {}, true);
    } catch (const vkskin::Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("cut.glb: ", 0), 0u) << e.what();
    }
  }
  const auto bvh = read_bytes(corpus_path("two_joint.bvh"));
  for (size_t n = 0; n < bvh.size(); ++n) {
    try {
      (void)load_bvh_memory(reinterpret_cast<const char*>(bvh.data()), n, "cut.bvh");
    } catch (const vkskin::Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("cut.bvh: ", 0), 0u) << e.what();
    }
  }
}

// Fuzzer findings (tests/io/corpus/crashers/ and fuzz/): each must load or fail with a vkskin::Error.
TEST(Malformed, FuzzFindingsAreHandled) {
  size_t n = 0;
  for (const char* folder : {"crashers", "fuzz"}) {
    const auto dir = corpus_path(folder);
    if (!std::filesystem::exists(dir)) continue;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      SCOPED_TRACE(entry.path().filename().string());
      const auto bytes = read_bytes(entry.path());
      const std::string name = entry.path().filename().string();
      for (int kind = 0; kind < 3; ++kind) {
        try {
          if (kind == 2) {
            (void)load_bvh_memory(reinterpret_cast<const char*>(bytes.data()), bytes.size(), name);
          } else {
            (void)load_gltf_memory(bytes.data(), bytes.size(), name, {}, kind == 1);
          }
        } catch (const vkskin::Error& e) {
          EXPECT_EQ(std::string(e.what()).rfind(name + ": ", 0), 0u) << e.what();
        }
      }
      ++n;
    }
  }
  EXPECT_GT(n, 0u);
}

TEST(Malformed, AmplificationIsBounded) {
  // 3000 empty nodes and 1000 empty animations in about 30 KB: 3 million node slots.
  std::string doc = R"({"asset":{"version":"2.0"},"nodes":[)";
  for (int i = 0; i < 3000; ++i) doc += i ? ",{}" : "{}";
  doc += R"(],"animations":[)";
  for (int i = 0; i < 1000; ++i) doc += std::string(i ? "," : "") + R"({"channels":[],"samplers":[]})";
  doc += "]}";
  try {
    (void)load_gltf_memory(reinterpret_cast<const uint8_t*>(doc.data()), doc.size(), "amp.gltf", {}, false);
    FAIL() << "no error";
  } catch (const vkskin::Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("amp.gltf: animations: ", 0), 0u) << e.what();
  }
}

// glTF 2.0: an extensionsRequired entry the loader does not implement refuses the file by name;
// the compressed-geometry extensions are implemented (through io/gltf_compression.hpp), so
// requiring one is fine on a file that compresses nothing.
TEST(Malformed, UnknownRequiredExtensionIsRefused) {
  const std::string draco = R"({"asset":{"version":"2.0"},"extensionsUsed":["KHR_draco_mesh_compression"],
    "extensionsRequired":["KHR_draco_mesh_compression"],"nodes":[{}]})";
  EXPECT_NO_THROW((void)load_gltf_memory(reinterpret_cast<const uint8_t*>(draco.data()), draco.size(), "draco.gltf", {}, false));
  const std::string doc = R"({"asset":{"version":"2.0"},"extensionsUsed":["EXT_mesh_gpu_instancing"],
    "extensionsRequired":["EXT_mesh_gpu_instancing"],"nodes":[{}]})";
  try {
    (void)load_gltf_memory(reinterpret_cast<const uint8_t*>(doc.data()), doc.size(), "inst.gltf", {}, false);
    FAIL() << "no error";
  } catch (const vkskin::Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("inst.gltf: extensionsRequired: extension \"EXT_mesh_gpu_instancing\" is required", 0), 0u)
        << e.what();
  }
}
