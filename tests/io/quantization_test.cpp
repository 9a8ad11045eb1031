// SPDX-License-Identifier: MIT
// KHR_mesh_quantization and quantized weights: every attribute type the extension allows is
// dequantized with the glTF formulas (signed normalized: max(c / (2^(n-1) - 1), -1), unsigned:
// c / (2^n - 1), not normalized: the integer value), checked against hand-computed values.
#include "test_util.hpp"

#include <cstring>

using namespace vkskin;
using namespace vkskin::io;
using namespace vkskin::io::test;

namespace {

struct Attr {
  std::string name;
  int component;
  bool normalized;
  std::string type;
  int components;
  std::vector<int64_t> values;  // count * components integers (or float bit patterns for 5126)
};

int csize(int ct) { return ct == 5120 || ct == 5121 ? 1 : ct == 5122 || ct == 5123 ? 2 : 4; }

// A skinned 3-vertex primitive over joints {node 1, node 2}; each attribute in its own view with
// a 4-byte aligned stride.
std::string make_doc(const std::vector<Attr>& attrs, size_t count) {
  std::vector<uint8_t> bin;
  std::string views, accessors, attributes;
  for (size_t i = 0; i < attrs.size(); ++i) {
    const Attr& a = attrs[i];
    const size_t elem = size_t(csize(a.component) * a.components);
    const size_t stride = (elem + 3) / 4 * 4;
    const size_t offset = bin.size();
    for (size_t v = 0; v < count; ++v) {
      for (int c = 0; c < a.components; ++c) {
        const int64_t x = a.values[v * size_t(a.components) + size_t(c)];
        for (int k = 0; k < csize(a.component); ++k) bin.push_back(uint8_t(uint64_t(x) >> (8 * k)));
      }
      bin.resize(offset + (v + 1) * stride, 0);
    }
    const std::string sep = i ? "," : "";
    views += sep + R"({"buffer":0,"byteOffset":)" + std::to_string(offset) + R"(,"byteLength":)" +
             std::to_string(count * stride) + (stride != elem || stride >= 4 ? R"(,"byteStride":)" + std::to_string(stride) : "") + "}";
    accessors += sep + R"({"bufferView":)" + std::to_string(i) + R"(,"componentType":)" + std::to_string(a.component) +
                 R"(,"normalized":)" + (a.normalized ? "true" : "false") + R"(,"count":)" + std::to_string(count) +
                 R"(,"type":")" + a.type + "\"}";
    attributes += sep + "\"" + a.name + "\":" + std::to_string(i);
  }
  return R"({"asset":{"version":"2.0"},"extensionsUsed":["KHR_mesh_quantization"],"extensionsRequired":["KHR_mesh_quantization"],
    "nodes":[{"mesh":0,"skin":0},{"children":[2]},{}],"skins":[{"joints":[1,2]}],
    "meshes":[{"primitives":[{"attributes":{)" + attributes + R"(}}]}],
    "buffers":[{"byteLength":)" + std::to_string(bin.size()) + R"(,"uri":"data:application/octet-stream;base64,)" +
         base64(bin) + R"("}],"bufferViews":[)" + views + R"(],"accessors":[)" + accessors + "]}";
}

int64_t fbits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return int64_t(u);
}

const Attr kJoints{"JOINTS_0", 5121, false, "VEC4", 4, {0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0}};
const Attr kWeights{"WEIGHTS_0", 5126, false, "VEC4", 4,
                    {fbits(1), 0, 0, 0, fbits(0.5f), fbits(0.5f), 0, 0, 0, fbits(1), 0, 0}};
const Attr kPosition{"POSITION", 5126, false, "VEC3", 3, {0, 0, 0, fbits(1), 0, 0, 0, fbits(2), 0}};

Asset load(const std::vector<Attr>& attrs) {
  const std::string doc = make_doc(attrs, 3);
  return load_gltf_memory(reinterpret_cast<const uint8_t*>(doc.data()), doc.size(), "q.gltf", {}, false);
}

std::string error(const std::vector<Attr>& attrs) {
  try {
    (void)load(attrs);
  } catch (const Error& e) {
    return e.what();
  }
  return "NO ERROR";
}

// Expected dequantized value of an integer component.
float deq(int64_t c, int ct, bool normalized) {
  if (!normalized) return float(double(c));
  switch (ct) {
    case 5120: return float(std::max(double(c) / 127.0, -1.0));
    case 5121: return float(double(c) / 255.0);
    case 5122: return float(std::max(double(c) / 32767.0, -1.0));
    default: return float(double(c) / 65535.0);
  }
}

}  // namespace

TEST(Quantization, PositionEveryComponentType) {
  struct Case {
    int ct;
    std::vector<int64_t> v;
  };
  const Case cases[] = {{5120, {-128, -127, 0, 127, 64, -1, 1, 2, 3}},
                        {5121, {0, 255, 128, 1, 2, 3, 254, 100, 7}},
                        {5122, {-32768, -32767, 16384, 32767, 0, -16384, 1, 2, 3}},
                        {5123, {0, 65535, 32768, 1, 2, 3, 16384, 100, 7}}};
  for (const Case& c : cases) {
    for (bool normalized : {false, true}) {
      SCOPED_TRACE(std::to_string(c.ct) + (normalized ? " normalized" : ""));
      std::vector<int64_t> stored;
      for (int64_t x : c.v) stored.push_back(x);
      const Asset a = load({{"POSITION", c.ct, normalized, "VEC3", 3, stored}, kJoints, kWeights});
      ASSERT_EQ(a.meshes.size(), 1u);
      for (size_t v = 0; v < 3; ++v)
        for (int k = 0; k < 3; ++k) EXPECT_EQ(a.meshes[0].positions[v][k], deq(c.v[v * 3 + size_t(k)], c.ct, normalized));
    }
  }
  // Hand-computed spot values: short normalized 16384 -> 16384/32767, -32768 -> -1 (clamped).
  const Asset a = load({{"POSITION", 5122, true, "VEC3", 3, {16384, -32768, 32767, 0, 0, 0, 0, 0, 0}}, kJoints, kWeights});
  EXPECT_EQ(a.meshes[0].positions[0].x, float(16384.0 / 32767.0));
  EXPECT_EQ(a.meshes[0].positions[0].y, -1.0f);
  EXPECT_EQ(a.meshes[0].positions[0].z, 1.0f);
}

TEST(Quantization, NormalAndTangentSignedNormalized) {
  for (int ct : {5120, 5122}) {
    SCOPED_TRACE(ct);
    const int64_t m = ct == 5120 ? 127 : 32767;
    const std::vector<int64_t> n{0, 0, m, m, 0, 0, 0, -m, 0};
    const std::vector<int64_t> t{m, 0, 0, m, 0, m, 0, -m, 0, 0, m, m};
    const Asset a = load({kPosition, {"NORMAL", ct, true, "VEC3", 3, n}, {"TANGENT", ct, true, "VEC4", 4, t}, kJoints, kWeights});
    ASSERT_EQ(a.meshes[0].normals.size(), 3u);
    ASSERT_EQ(a.meshes[0].tangents.size(), 3u);
    EXPECT_EQ(a.meshes[0].normals[0], glm::vec3(0, 0, 1));
    EXPECT_EQ(a.meshes[0].normals[2], glm::vec3(0, -1, 0));
    EXPECT_EQ(a.meshes[0].tangents[1], glm::vec4(0, 1, 0, -1));
  }
  // A non-trivial value: byte 90 -> 90/127.
  const Asset a = load({kPosition, {"NORMAL", 5120, true, "VEC3", 3, {90, 0, 90, 0, 0, 127, 0, 127, 0}}, kJoints, kWeights});
  EXPECT_EQ(a.meshes[0].normals[0].x, float(90.0 / 127.0));
  // Unsigned or unnormalized normals are not allowed by KHR_mesh_quantization.
  const std::string e = error({kPosition, {"NORMAL", 5121, true, "VEC3", 3, {0, 0, 255, 0, 0, 255, 0, 0, 255}}, kJoints, kWeights});
  EXPECT_NE(e.find("q.gltf: accessor 1: component type UNSIGNED_BYTE (normalized) is not valid for mesh 0 primitive 0 NORMAL"),
            std::string::npos) << e;
  const std::string e2 = error({kPosition, {"TANGENT", 5122, false, "VEC4", 4, std::vector<int64_t>(12, 1)}, kJoints, kWeights});
  EXPECT_NE(e2.find("component type SHORT is not valid for mesh 0 primitive 0 TANGENT"), std::string::npos) << e2;
}

// Weights sum to exactly 1 after dequantization, so they are used as stored (no renormalization):
// the values show the divisor (65535, not 65536; 255, not 256).
TEST(Quantization, WeightsUnorm16AndUnorm8) {
  {
    const Attr w{"WEIGHTS_0", 5123, true, "VEC4", 4, {65535, 0, 0, 0, 32768, 32767, 0, 0, 1, 65534, 0, 0}};
    const Asset a = load({kPosition, kJoints, w});
    EXPECT_TRUE(a.warnings.empty());
    const auto& wt = a.meshes[0].weights;
    EXPECT_EQ(wt[0], 1.0f);
    EXPECT_EQ(wt[4], float(32768.0 / 65535.0));
    EXPECT_EQ(wt[5], float(32767.0 / 65535.0));
    EXPECT_EQ(wt[8], float(1.0 / 65535.0));
    EXPECT_EQ(wt[9], float(65534.0 / 65535.0));
    EXPECT_NE(wt[4], 0.5f);  // what a /65536 would give
  }
  {
    const Attr w{"WEIGHTS_0", 5121, true, "VEC4", 4, {255, 0, 0, 0, 128, 127, 0, 0, 1, 254, 0, 0}};
    const Asset a = load({kPosition, kJoints, w});
    EXPECT_TRUE(a.warnings.empty());
    const auto& wt = a.meshes[0].weights;
    EXPECT_EQ(wt[0], 1.0f);
    EXPECT_EQ(wt[4], float(128.0 / 255.0));
    EXPECT_EQ(wt[5], float(127.0 / 255.0));
    EXPECT_EQ(wt[8], float(1.0 / 255.0));
    EXPECT_EQ(wt[9], float(254.0 / 255.0));
    EXPECT_NE(wt[4], 0.5f);
  }
  // Unnormalized integer weights are not glTF.
  const std::string e = error({kPosition, kJoints, {"WEIGHTS_0", 5121, false, "VEC4", 4, std::vector<int64_t>(12, 1)}});
  EXPECT_NE(e.find("component type UNSIGNED_BYTE is not valid for mesh 0 primitive 0 WEIGHTS_0"), std::string::npos) << e;
}
