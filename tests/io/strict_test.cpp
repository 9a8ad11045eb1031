// SPDX-License-Identifier: MIT
// The strict glTF importer: every offset, length and count is overflow-checked; indices must be
// JSON integers in range (no truncation, no silent drop); conflicting properties, unknown
// required extensions and compressed data whose decoded size is absurd are errors naming the
// item. Files: tests/io/corpus/strict_*.gltf|glb (make_corpus.py).
#include "test_util.hpp"

#include "vkskin/cpu/reference.hpp"

#include <cstring>

using namespace vkskin;
using namespace vkskin::io;
using namespace vkskin::io::test;

namespace {

struct Expect {
  const char* file;
  const char* item;     // right after "<file>: "
  const char* problem;  // must appear in the message
};

const Expect kCases[] = {
    {"acc_offset_2p64.gltf", "accessor 0", "byte range 18446744073709551608..(beyond 2^64) (3 elements) exceeds bufferView 0 (36 bytes)"},
    {"acc_offset_2p32.gltf", "accessor 0", "byte range 4294967296..4294967332 (3 elements) exceeds bufferView 0 (36 bytes)"},
    {"acc_offset_past_view.gltf", "accessor 0", "byte range 40..76 (3 elements) exceeds bufferView 0"},
    {"acc_count_2p62.gltf", "accessor 0", "(4611686018427387904 elements) exceeds bufferView 0"},
    {"acc_count_2p64m1.gltf", "accessor 0", "(18446744073709551615 elements) exceeds bufferView 0"},
    {"ibm_offset_2p64.gltf", "accessor 3", "exceeds bufferView 3 (128 bytes)"},
    {"ibm_offset_2p32.gltf", "accessor 3", "byte range 4294967232..4294967360 (2 elements) exceeds bufferView 3"},
    {"input_offset_2p64.gltf", "accessor 4", "exceeds bufferView 4 (12 bytes)"},
    {"output_offset_2p32.gltf", "accessor 5", "exceeds bufferView 5 (48 bytes)"},
    {"view_offset_2p64.gltf", "bufferView 3", "byte range 18446744073709551600..(18446744073709551600 + 128) exceeds buffer 0 (284 bytes)"},
    {"view_offset_2p32.gltf", "bufferView 4", "exceeds buffer 0 (284 bytes)"},
    {"view_length_2p64.gltf", "bufferView 3", "(96 + 18446744073709551615) exceeds buffer 0"},
    {"view_length_0.gltf", "bufferView 0", "byteLength is 0"},
    {"buffer_length_0.gltf", "buffer 0", "byteLength is 0"},
    {"buffer_length_over_data.gltf", "buffer 0", "byteLength 1000 exceeds the 284 bytes of its data"},
    {"offset_too_big.gltf", "accessor 0", "byteOffset 1.8446744073709552e+19 is not a non-negative integer"},
    {"offset_negative.gltf", "accessor 0", "byteOffset -4 is not a non-negative integer"},
    {"count_float.gltf", "accessor 0", "count 3.0 is not a non-negative integer"},
    {"ibm_count_huge.gltf", "skin 0", "inverseBindMatrices accessor 3 has 16777216 matrices for 2 joints"},
    {"ibm_count_huge_view.gltf", "accessor 3", "(16777216 elements) exceeds bufferView 3 (128 bytes)"},
    {"input_count_huge.gltf", "accessor 4", "(1099511627776 elements) exceeds bufferView 4"},
    {"mesh_float.gltf", "node 0", "mesh 0.5 is not an index"},
    {"mesh_one_point_zero.gltf", "node 0", "mesh 0.0 is not an index"},
    {"skin_negative.gltf", "node 0", "skin -7 is not a valid index"},
    {"child_2p32.gltf", "node 1", "child 4294967298 is not a valid index"},
    {"child_float.gltf", "node 1", "child 2.0 is not an index"},
    {"child_string.gltf", "node 1", "child \"2\" is not an index"},
    {"joint_2p32.gltf", "skin 0", "joint 4294967298 is not a valid index"},
    {"attribute_2p32.gltf", "mesh 0 primitive 0", "POSITION 4294967296 is not a valid index"},
    {"sampler_float.gltf", "animation 0 channel 0", "sampler 0.0 is not an index"},
    {"target_node_negative.gltf", "animation 0 channel 0", "target node -1 is not a valid index"},
    {"input_2p32.gltf", "animation 0 sampler 0", "input 4294967300 is not a valid index"},
    {"ibm_float.gltf", "skin 0", "inverseBindMatrices 3.5 is not an index"},
    {"view_buffer_negative.gltf", "bufferView 2", "buffer -1 is not a valid index"},
    {"matrix_and_trs.gltf", "node 2", "has both matrix and translation/rotation/scale"},
    {"nodes_not_array.gltf", "nodes", "is not an array"},
    {"node_not_object.gltf", "node 2", "is not an object"},
    {"name_object.gltf", "node 2", "property \"name\" has the wrong type"},
    {"children_nested.gltf", "node 1", "property \"children\" has the wrong type"},
    {"normalized_float.gltf", "accessor 0", "normalized is not allowed for FLOAT"},
    {"duplicate_key.gltf", "node 0", "duplicate property \"mesh\""},
    {"duplicate_top_key.gltf", "nodes", "duplicate property \"nodes\""},
    {"unknown_required_ext.gltf", "extensionsRequired", "extension \"EXT_fancy_skinning\" is required but not supported"},
    {"animation_pointer_required.gltf", "extensionsRequired", "\"KHR_animation_pointer\" is required but not supported"},
    {"bad_base64_buffer.gltf", "buffer 0", "invalid base64 character \"@\" at offset 4"},
    {"not_base64_buffer.gltf", "buffer 0", "data: URI is not base64"},
    {"meshopt_count_mismatch.gltf", "bufferView 0", "EXT_meshopt_compression count 4 x byteStride 12 does not equal the view's byteLength 36"},
    {"meshopt_huge_count.gltf", "bufferView 0", "EXT_meshopt_compression would decode 36 bytes into 12884901888"},
    {"meshopt_offset_2p64.gltf", "bufferView 0", "EXT_meshopt_compression byte range 18446744073709551608..(18446744073709551608 + 36) exceeds buffer 0"},
    {"meshopt_fallback_read.gltf", "bufferView 0", "buffer 1 is a meshopt fallback without data"},
    {"draco_huge_count.gltf", "mesh 0 primitive 0", "KHR_draco_mesh_compression: 2097152 vertices from 12 compressed bytes is more than 64x + 64 MiB"},
    {"scene_oob.gltf", "scene", "scene 3 does not exist (the file has 1)"},
    {"scene_node_oob.gltf", "scene 0", "node 7 does not exist (the file has 3)"},
    {"unused_mesh_indices_oob.gltf", "mesh 1 primitive 0", "indices accessor 99 does not exist"},
    {"many_influence_sets.gltf", "mesh 0 primitive 0", "has more than 1024 JOINTS_n/WEIGHTS_n sets"},
    {"joints_leading_zero.gltf", "mesh 0 primitive 0", "attribute JOINTS_00 does not follow JOINTS_0..0 without gaps"},
    {"glb_second_buffer_no_uri.glb", "buffer 1", "has no uri"},
    {"glb_chunk_2p32.glb", "GLB chunk 0", "truncated: chunk of 4294967292 bytes"},
    {"glb_bin_chunk_2p32.glb", "GLB chunk 1", "truncated: chunk of 4294967280 bytes"},
    {"glb_buffer_over_bin.glb", "buffer 0", "byteLength 300 exceeds the 284 bytes of its data"},
    {"glb_buffer_0_uri.glb", "buffer 0", "file not found"},
};

std::string error_of(const std::string& name) { return load_error(corpus_path("strict_" + name)); }

}  // namespace

TEST(Strict, EachGivesAClearError) {
  for (const Expect& c : kCases) {
    const std::string file = std::string("strict_") + c.file;
    SCOPED_TRACE(file);
    const std::string msg = error_of(c.file);
    EXPECT_EQ(msg.rfind(file + ": " + c.item + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find(c.problem), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

// The same inputs in memory (no folder) and as GLB bytes where it applies: never a crash.
TEST(Strict, InMemoryVariantsFailCleanly) {
  for (const Expect& c : kCases) {
    const std::string file = std::string("strict_") + c.file;
    const auto bytes = read_bytes(corpus_path(file));
    for (bool binary : {false, true}) {
      try {
        (void)load_gltf_memory(bytes.data(), bytes.size(), file, {}, binary);
        ADD_FAILURE() << file << " loaded";
      } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()).rfind(file + ": ", 0), 0u) << e.what();
      }
    }
  }
}

// The compressed-geometry paths reach the decoders (a stub in builds without them: refused by
// name, never an accessor message).
TEST(Strict, CompressedDataReachesTheDecoders) {
  for (const char* name : {"meshopt_view.gltf", "draco_primitive.gltf", "meshopt_view.glb", "draco_primitive.glb"}) {
    SCOPED_TRACE(name);
    const std::string msg = error_of(name);
    if (msg == "NO ERROR") continue;  // a build with the decoders: the file is a valid model
    const bool meshopt = std::string(name).rfind("meshopt", 0) == 0;
    EXPECT_EQ(msg.rfind(std::string("strict_") + name + ": " + (meshopt ? "bufferView 0" : "mesh 0 primitive 0"), 0), 0u) << msg;
    EXPECT_NE(msg.find(meshopt ? "EXT_meshopt_compression" : "KHR_draco_mesh_compression"), std::string::npos) << msg;
  }
}

TEST(Strict, ValidVariantsLoadLikeTheOriginal) {
  const Asset ref = load_model(corpus_path("good.gltf"));
  const auto ref_pose = cpu::compose(ref.skeleton, cpu::sample_clip(ref.skeleton, &ref.clips[0], 0.5, WrapMode::Clamp));
  for (const char* name : {"ok_plus_uri.gltf", "ok_percent_uri.gltf", "ok_bad_image.gltf", "ok_material_ext.gltf",
                           "ok_unknown_properties.gltf", "ok_aliased_data_buffers.gltf", "ok_aliased_files.gltf"}) {
    SCOPED_TRACE(name);
    try {
      const Asset a = load_model(corpus_path(std::string("strict_") + name));
      ASSERT_EQ(a.skeleton.joint_count(), 3u);
      ASSERT_EQ(a.meshes.size(), 1u);
      EXPECT_EQ(a.meshes[0].positions, ref.meshes[0].positions);
      EXPECT_EQ(a.meshes[0].weights, ref.meshes[0].weights);
      const auto pose = cpu::compose(a.skeleton, cpu::sample_clip(a.skeleton, &a.clips[0], 0.5, WrapMode::Clamp));
      for (size_t j = 0; j < pose.size(); ++j) EXPECT_EQ(pose[j], ref_pose[j]);
      const bool warns = std::string(name) == "ok_material_ext.gltf";
      EXPECT_EQ(a.warnings.size(), warns ? 1u : 0u);
      if (warns) {
        EXPECT_NE(a.warnings[0].find("KHR_materials_variants"), std::string::npos) << a.warnings[0];
      }
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what();
    }
  }
}

// Indices are never truncated: child 2^32 + 1 is an error, not child 1.
TEST(Strict, HugeChildIsNotTruncated) {
  const std::string doc = R"({"asset":{"version":"2.0"},"nodes":[{"children":[4294967297]},{}]})";
  try {
    (void)load_gltf_memory(reinterpret_cast<const uint8_t*>(doc.data()), doc.size(), "t.gltf", {}, false);
    FAIL() << "loaded";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "t.gltf: node 0: child 4294967297 is not a valid index (0..2147483647)");
  }
}

// Text from the file is escaped in messages.
TEST(Strict, FileTextInMessagesIsEscaped) {
  const std::string doc = "{\"asset\":{\"version\":\"2.0\"},\"extensionsRequired\":[\"EXT_\\nerror: x\"],\"nodes\":[{}]}";
  try {
    (void)load_gltf_memory(reinterpret_cast<const uint8_t*>(doc.data()), doc.size(), "t.gltf", {}, false);
    FAIL() << "loaded";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("EXT_\\x0aerror: x"), std::string::npos) << e.what();
  }
}

// Several skinned nodes with the same mesh and skin share one decoded mesh (SPEC 3 ignores the
// node transform), in SPEC 4 order.
TEST(Strict, SharedMeshIsDecodedOnce) {
  std::string doc = R"({"asset":{"version":"2.0"},"nodes":[{"mesh":0,"skin":0},{"children":[2]},{"translation":[0,1,0]},
    {"mesh":0,"skin":0,"translation":[5,0,0]},{"mesh":0}],)";
  const std::string good = std::string(reinterpret_cast<const char*>(read_bytes(corpus_path("data_uri.gltf")).data()),
                                       read_bytes(corpus_path("data_uri.gltf")).size());
  // Reuse everything but the nodes of data_uri.gltf.
  const size_t meshes = good.find("\"meshes\"");
  ASSERT_NE(meshes, std::string::npos);
  doc += good.substr(meshes);
  const Asset a = load_gltf_memory(reinterpret_cast<const uint8_t*>(doc.data()), doc.size(), "s.gltf", {}, false);
  ASSERT_EQ(a.primitives.size(), 2u);
  EXPECT_EQ(a.meshes.size(), 1u);
  EXPECT_EQ(a.primitives[0].node, 0);
  EXPECT_EQ(a.primitives[1].node, 3);
  EXPECT_EQ(a.primitives[0].mesh_index, 0u);
  EXPECT_EQ(a.primitives[1].mesh_index, 0u);
}

namespace {

std::string error_of_doc(const std::string& doc, const std::string& name, const std::vector<uint8_t>& bin = {}) {
  std::vector<uint8_t> bytes(doc.begin(), doc.end());
  const bool glb = !bin.empty();
  if (glb) {
    std::string js = doc;
    while (js.size() % 4) js += ' ';
    std::vector<uint8_t> b = bin;
    while (b.size() % 4) b.push_back(0);
    auto u32 = [](std::vector<uint8_t>& out, uint32_t v) {
      for (int k = 0; k < 4; ++k) out.push_back(uint8_t(v >> (8 * k)));
    };
    bytes.clear();
    bytes.insert(bytes.end(), {'g', 'l', 'T', 'F'});
    u32(bytes, 2);
    u32(bytes, uint32_t(12 + 8 + js.size() + 8 + b.size()));
    u32(bytes, uint32_t(js.size()));
    u32(bytes, 0x4E4F534Au);
    bytes.insert(bytes.end(), js.begin(), js.end());
    u32(bytes, uint32_t(b.size()));
    u32(bytes, 0x004E4942u);
    bytes.insert(bytes.end(), b.begin(), b.end());
  }
  try {
    (void)load_gltf_memory(bytes.data(), bytes.size(), name, {}, glb);
  } catch (const Error& e) {
    return e.what();
  }
  return "NO ERROR";
}

}  // namespace

// SPEC 8: a small file cannot make the importer hold far more than 16 x its size + 64 MiB.
TEST(Strict, SmallFilesCannotAskForHugeArrays) {
  // 2,000 nodes x 1,000 empty animations (30 KB): 2 million clip slots of ~170 bytes.
  std::string doc = R"({"asset":{"version":"2.0"},"nodes":[)";
  for (int i = 0; i < 2000; ++i) doc += i ? ",{}" : "{}";
  doc += R"(],"animations":[)";
  for (int i = 0; i < 1000; ++i) doc += std::string(i ? "," : "") + R"({"channels":[],"samplers":[]})";
  doc += "]}";
  std::string e = error_of_doc(doc, "anim.gltf");
  EXPECT_EQ(e.rfind("anim.gltf: animations: 1000 animations x 2000 nodes need", 0), 0u) << e;

  // 1.2 million empty nodes (3.6 MB): ~120 MB of skeleton.
  doc = R"({"asset":{"version":"2.0"},"nodes":[)";
  for (int i = 0; i < 1200000; ++i) doc += i ? ",{}" : "{}";
  doc += "]}";
  e = error_of_doc(doc, "nodes.gltf");
  EXPECT_EQ(e.rfind("nodes.gltf: nodes: 1200000 nodes would take", 0), 0u) << e;

  // One 10,000-vertex mesh skinned by 400 different skins: 400 decoded copies.
  const size_t v = 10000, skins = 400;
  std::vector<uint8_t> bin(v * 12 + v * 4 + v * 16, 0);
  for (size_t i = 0; i < v; ++i) {
    const float one = 1.0f;
    std::memcpy(&bin[v * 16 + i * 16], &one, 4);
  }
  doc = R"({"asset":{"version":"2.0"},"nodes":[{})";
  for (size_t s = 0; s < skins; ++s) doc += R"(,{"mesh":0,"skin":)" + std::to_string(s) + "}";
  doc += R"(],"skins":[)";
  for (size_t s = 0; s < skins; ++s) doc += std::string(s ? "," : "") + R"({"joints":[0]})";
  doc += R"(],"meshes":[{"primitives":[{"attributes":{"POSITION":0,"JOINTS_0":1,"WEIGHTS_0":2}}]}],)"
         R"("buffers":[{"byteLength":)" + std::to_string(bin.size()) + R"(}],"bufferViews":[)"
         R"({"buffer":0,"byteLength":120000},{"buffer":0,"byteOffset":120000,"byteLength":40000},)"
         R"({"buffer":0,"byteOffset":160000,"byteLength":160000}],"accessors":[)"
         R"({"bufferView":0,"componentType":5126,"count":10000,"type":"VEC3"},)"
         R"({"bufferView":1,"componentType":5121,"count":10000,"type":"VEC4"},)"
         R"({"bufferView":2,"componentType":5126,"count":10000,"type":"VEC4"}]})";
  e = error_of_doc(doc, "skins.glb", bin);
  EXPECT_NE(e.find("skins.glb: mesh 0 primitive 0 (node "), std::string::npos) << e;
  EXPECT_NE(e.find("skinned primitives would take"), std::string::npos) << e;
}
