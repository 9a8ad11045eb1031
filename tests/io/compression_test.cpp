// SPDX-License-Identifier: MIT
// The compressed-geometry decoders (io/gltf_compression.hpp) on their own, without the importer:
//  - Real files (tests/io/compressed, made by make_compressed.sh): the test reads the GLB JSON and
//    BIN chunk itself, decodes each compressed bufferView / Draco primitive and compares POSITION,
//    NORMAL and JOINTS_0/WEIGHTS_0 with the uncompressed original in data/models. Both tools
//    reorder, deduplicate and (Draco, on attribute seams) split vertices, so vertices match by
//    value in both directions: every decoded vertex has an original one within the tolerances and
//    every original vertex a decoded one; joints compare by joint node name (skin slot when
//    unnamed) with their weights, since joint order and zero-weight slots may change. Quantized
//    positions are dequantized the way the file says: gltfpack's KHR_mesh_quantization puts the
//    inverse of its quantization on the mesh node (translation + uniform scale), Draco's decoder
//    dequantizes itself. Position tolerance: half a quantization step (gltfpack: the node scale;
//    Draco: the largest bounding-box extent / (2^11 - 1)), plus float rounding. Triangles must map
//    onto original triangles with the same corner positions (cyclic order kept).
//  - Synthetic streams from the libraries' own encoders: every meshopt mode and filter, Draco
//    normalized / integer / float attributes.
//  - Error paths: spec violations of mode/filter/stride, wrong output size, truncated and corrupt
//    bitstreams, Draco point clouds, absurd claimed sizes, unknown unique ids: each a vkskin::Error.
#include "io/gltf_compression.hpp"
#include "vkskin/model/error.hpp"

#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>
#include <draco/point_cloud/point_cloud_builder.h>
#include <gtest/gtest.h>
#include <meshoptimizer.h>
#include <nlohmann/json.hpp>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace {

using vkskin::io::detail::decode_draco_primitive;
using vkskin::io::detail::decode_meshopt_view;
using vkskin::io::detail::DracoPrimitive;
using json = nlohmann::json;

const std::filesystem::path kCompressedDir = std::filesystem::path(VKSKIN_COMPRESSED_DIR);
const std::filesystem::path kModelsDir = std::filesystem::path(VKSKIN_MODELS_DIR);

std::vector<uint8_t> read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  EXPECT_TRUE(in) << p;
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

uint32_t le32(const uint8_t* p) { return p[0] | (p[1] << 8) | (p[2] << 16) | (uint32_t(p[3]) << 24); }

// A GLB as the spec lays it out: 12-byte header (magic, version 2, length), a JSON chunk, then
// an optional BIN chunk, each chunk 8 bytes of length + type before its data.
struct Glb {
  json doc;
  std::vector<uint8_t> bin;
  std::map<int, std::vector<uint8_t>> views;  // decoded bufferViews, filled on demand
};

Glb read_glb(const std::filesystem::path& p) {
  const std::vector<uint8_t> d = read_file(p);
  Glb g;
  if (d.size() < 20 || std::memcmp(d.data(), "glTF", 4) != 0 || le32(&d[4]) != 2 || le32(&d[8]) != d.size()) {
    ADD_FAILURE() << p << ": not a GLB 2.0 file";
    return g;
  }
  const uint32_t json_len = le32(&d[12]);
  EXPECT_EQ(le32(&d[16]), 0x4E4F534Au);  // "JSON"
  g.doc = json::parse(d.begin() + 20, d.begin() + 20 + json_len);
  const size_t bin_at = 20 + json_len;
  if (bin_at + 8 <= d.size()) {
    const uint32_t bin_len = le32(&d[bin_at]);
    EXPECT_EQ(le32(&d[bin_at + 4]), 0x004E4942u);  // "BIN\0"
    g.bin.assign(d.begin() + bin_at + 8, d.begin() + bin_at + 8 + bin_len);
  }
  return g;
}

std::span<const uint8_t> bin_range(const Glb& g, const json& ref) {
  EXPECT_EQ(ref.value("buffer", 0), 0) << "only the GLB BIN chunk is supported by this reader";
  const size_t off = ref.value("byteOffset", size_t(0));
  const size_t len = ref.at("byteLength").get<size_t>();
  EXPECT_LE(off + len, g.bin.size());
  return std::span<const uint8_t>(g.bin).subspan(off, len);
}

// A bufferView's bytes: EXT_meshopt_compression views go through decode_meshopt_view (the parent
// view's buffer is gltfpack's fallback placeholder), plain ones are sliced from BIN.
const std::vector<uint8_t>& view_data(Glb& g, int view) {
  auto it = g.views.find(view);
  if (it != g.views.end()) return it->second;
  const json& bv = g.doc["bufferViews"][view];
  std::vector<uint8_t> out;
  if (bv.contains("extensions") && bv["extensions"].contains("EXT_meshopt_compression")) {
    const json& ext = bv["extensions"]["EXT_meshopt_compression"];
    const size_t count = ext["count"], stride = ext["byteStride"];
    EXPECT_EQ(bv["byteLength"].get<size_t>(), count * stride);
    out.resize(count * stride);
    decode_meshopt_view(bin_range(g, ext), count, stride, ext["mode"], ext.value("filter", std::string("NONE")), out,
                        "bufferViews[" + std::to_string(view) + "]");
  } else {
    auto r = bin_range(g, bv);
    out.assign(r.begin(), r.end());
  }
  return g.views.emplace(view, std::move(out)).first->second;
}

int components_of(const std::string& type) {
  static const std::map<std::string, int> n = {{"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4}, {"MAT4", 16}};
  return n.at(type);
}

double component(const uint8_t* p, int type, bool normalized) {
  switch (type) {
    case 5120: { int8_t v; std::memcpy(&v, p, 1); return normalized ? std::max(v / 127.0, -1.0) : v; }
    case 5121: return normalized ? p[0] / 255.0 : p[0];
    case 5122: { int16_t v; std::memcpy(&v, p, 2); return normalized ? std::max(v / 32767.0, -1.0) : v; }
    case 5123: { uint16_t v; std::memcpy(&v, p, 2); return normalized ? v / 65535.0 : v; }
    case 5125: { uint32_t v; std::memcpy(&v, p, 4); return v; }
    case 5126: { float v; std::memcpy(&v, p, 4); return v; }
  }
  ADD_FAILURE() << "componentType " << type;
  return 0;
}

size_t component_size(int type) { return type == 5120 || type == 5121 ? 1 : type == 5122 || type == 5123 ? 2 : 4; }

// Values of an accessor with a bufferView, components flattened, normalization applied.
std::vector<double> read_accessor(Glb& g, int index) {
  const json& a = g.doc["accessors"][index];
  EXPECT_FALSE(a.contains("sparse"));
  const int n = components_of(a["type"]);
  const int type = a["componentType"];
  const bool normalized = a.value("normalized", false);
  const size_t count = a["count"];
  const int view = a["bufferView"];
  const std::vector<uint8_t>& data = view_data(g, view);
  const size_t elem = component_size(type) * n;
  const size_t stride = g.doc["bufferViews"][view].value("byteStride", elem);
  const size_t offset = a.value("byteOffset", size_t(0));
  std::vector<double> out;
  out.reserve(count * n);
  for (size_t i = 0; i < count; ++i) {
    EXPECT_LE(offset + i * stride + elem, data.size());
    for (int c = 0; c < n; ++c) out.push_back(component(&data[offset + i * stride + c * component_size(type)], type, normalized));
  }
  return out;
}

struct Vertex {
  glm::dvec3 pos{0};
  bool has_normal = false;
  glm::dvec3 normal{0};
  std::map<std::string, double> influences;  // joint name -> weight (weights > 0 only)
};

struct Primitive {
  std::vector<Vertex> vertices;
  std::vector<uint32_t> indices;
};

// The node that instantiates mesh 0 and its skin's joint names (skin slot "#k" when unnamed).
struct MeshNode {
  json node;
  std::vector<std::string> joint_names;
};

MeshNode mesh_node(const Glb& g) {
  MeshNode out;
  for (const json& n : g.doc["nodes"]) {
    if (n.value("mesh", -1) != 0) continue;
    out.node = n;
    if (n.contains("skin")) {
      const json& skin = g.doc["skins"][n["skin"].get<int>()];
      for (size_t k = 0; k < skin["joints"].size(); ++k) {
        std::string name = g.doc["nodes"][skin["joints"][k].get<int>()].value("name", std::string());
        if (name.empty()) name = std::string(1, '#').append(std::to_string(k));  // GCC 12 -Wrestrict on "#" + s
        out.joint_names.push_back(name);
      }
    }
    return out;
  }
  ADD_FAILURE() << "no node with mesh 0";
  return out;
}

glm::dvec3 vec3(const std::vector<double>& v, size_t i) { return {v[3 * i], v[3 * i + 1], v[3 * i + 2]}; }

Primitive assemble(size_t count, const std::vector<double>& pos, const std::vector<double>* normal,
                   const std::vector<double>* joints, const std::vector<double>* weights, std::vector<uint32_t> indices,
                   const MeshNode& mn, const glm::dmat4& dequantize) {
  Primitive p;
  p.indices = std::move(indices);
  p.vertices.resize(count);
  for (size_t i = 0; i < count; ++i) {
    Vertex& v = p.vertices[i];
    v.pos = glm::dvec3(dequantize * glm::dvec4(vec3(pos, i), 1.0));
    if (normal) {
      v.has_normal = true;
      v.normal = glm::normalize(vec3(*normal, i));
    }
    if (joints && weights) {
      for (int k = 0; k < 4; ++k) {
        const double w = (*weights)[4 * i + k];
        if (w <= 0) continue;
        const size_t j = size_t((*joints)[4 * i + k]);
        EXPECT_LT(j, mn.joint_names.size());
        if (j < mn.joint_names.size()) v.influences[mn.joint_names[j]] += w;
      }
    }
  }
  return p;
}

glm::dmat4 node_matrix(const json& n) {
  glm::dmat4 m(1.0);
  if (n.contains("matrix")) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m[c][r] = n["matrix"][c * 4 + r].get<double>();
    return m;
  }
  auto num = [&](const char* key, int i) { return n[key][i].get<double>(); };
  glm::dvec3 t(0), s(1);
  glm::dquat q(1, 0, 0, 0);
  if (n.contains("translation")) t = {num("translation", 0), num("translation", 1), num("translation", 2)};
  if (n.contains("scale")) s = {num("scale", 0), num("scale", 1), num("scale", 2)};
  if (n.contains("rotation")) q = glm::dquat(num("rotation", 3), num("rotation", 0), num("rotation", 1), num("rotation", 2));
  glm::dmat4 T = glm::mat4(1.0);
  T[3] = glm::dvec4(t, 1.0);
  glm::dmat4 S(1.0);
  S[0][0] = s.x, S[1][1] = s.y, S[2][2] = s.z;
  return T * glm::dmat4(glm::mat3_cast(q)) * S;
}

// Primitive p of mesh 0, read plainly (accessors, meshopt views) or through the Draco decoder.
Primitive read_primitive(Glb& g, size_t p) {
  const json& prim = g.doc["meshes"][0]["primitives"][p];
  const json& attrs = prim["attributes"];
  const MeshNode mn = mesh_node(g);
  bool quantized = false;
  for (const json& e : g.doc.value("extensionsUsed", json::array())) quantized |= e == "KHR_mesh_quantization";
  const glm::dmat4 dequantize = quantized ? node_matrix(mn.node) : glm::dmat4(1.0);
  const size_t count = g.doc["accessors"][attrs["POSITION"].get<int>()]["count"];

  if (prim.contains("extensions") && prim["extensions"].contains("KHR_draco_mesh_compression")) {
    const json& ext = prim["extensions"]["KHR_draco_mesh_compression"];
    std::vector<std::string> names = {"POSITION"};
    for (const char* n : {"NORMAL", "JOINTS_0", "WEIGHTS_0"})
      if (ext["attributes"].contains(n)) names.push_back(n);
    std::vector<int> ids;
    for (const auto& n : names) ids.push_back(ext["attributes"][n]);
    const DracoPrimitive d = decode_draco_primitive(bin_range(g, g.doc["bufferViews"][ext["bufferView"].get<int>()]),
                                                    ids, "meshes[0].primitives[" + std::to_string(p) + "]");
    EXPECT_EQ(d.point_count, count) << "the accessor count names the decoded point count";
    if (prim.contains("indices")) {
      EXPECT_EQ(d.indices.size(), g.doc["accessors"][prim["indices"].get<int>()]["count"].get<size_t>());
    }
    std::map<std::string, std::vector<double>> v;
    for (size_t k = 0; k < names.size(); ++k) {
      EXPECT_EQ(d.attributes[k].unique_id, ids[k]);
      v[names[k]].assign(d.attributes[k].values.begin(), d.attributes[k].values.end());
    }
    auto get = [&](const char* n) { return v.count(n) ? &v[n] : nullptr; };
    return assemble(d.point_count, v["POSITION"], get("NORMAL"), get("JOINTS_0"), get("WEIGHTS_0"), d.indices, mn,
                    dequantize);
  }

  std::map<std::string, std::vector<double>> v;
  for (const char* n : {"POSITION", "NORMAL", "JOINTS_0", "WEIGHTS_0"})
    if (attrs.contains(n)) v[n] = read_accessor(g, attrs[n]);
  std::vector<uint32_t> indices;
  if (prim.contains("indices")) {
    for (double i : read_accessor(g, prim["indices"])) indices.push_back(uint32_t(i));
  } else {  // non-indexed triangles (Fox)
    for (uint32_t i = 0; i < count; ++i) indices.push_back(i);
  }
  auto get = [&](const char* n) { return v.count(n) ? &v[n] : nullptr; };
  return assemble(count, v["POSITION"], get("NORMAL"), get("JOINTS_0"), get("WEIGHTS_0"), std::move(indices), mn,
                  dequantize);
}

struct Tolerance {
  double pos = 0, normal = 0, weight = 0;
};

double max_abs(const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 d = glm::abs(a - b);
  return std::max({d.x, d.y, d.z});
}

double influence_error(const Vertex& a, const Vertex& b) {
  double e = 0;
  for (const auto& [j, w] : a.influences) {
    auto it = b.influences.find(j);
    e = std::max(e, std::abs(w - (it == b.influences.end() ? 0.0 : it->second)));
  }
  for (const auto& [j, w] : b.influences)
    if (!a.influences.count(j)) e = std::max(e, w);
  return e;
}

struct MatchStats {
  size_t unmatched = 0;
  double pos = 0, normal = 0, weight = 0;  // worst over vertices of the best match's errors
  std::vector<std::vector<uint32_t>> near;  // per `from` vertex: `to` vertices at the same position
};

// For every vertex of `from`, the closest vertex of `to` whose normal and influences agree.
MatchStats match(const std::vector<Vertex>& from, const std::vector<Vertex>& to, const Tolerance& tol) {
  MatchStats s;
  s.near.resize(from.size());
  for (size_t i = 0; i < from.size(); ++i) {
    double best = INFINITY, best_n = 0, best_w = 0;
    for (size_t k = 0; k < to.size(); ++k) {
      const double pe = max_abs(from[i].pos, to[k].pos);
      if (pe > tol.pos) continue;
      s.near[i].push_back(uint32_t(k));
      const double ne = from[i].has_normal && to[k].has_normal ? max_abs(from[i].normal, to[k].normal) : 0.0;
      const double we = influence_error(from[i], to[k]);
      if (ne > tol.normal || we > tol.weight || pe >= best) continue;
      best = pe, best_n = ne, best_w = we;
    }
    if (best == INFINITY) {
      if (s.unmatched++ < 3) ADD_FAILURE() << "vertex " << i << " at (" << from[i].pos.x << ", " << from[i].pos.y << ", " << from[i].pos.z << ") has no counterpart";
      continue;
    }
    s.pos = std::max(s.pos, best), s.normal = std::max(s.normal, best_n), s.weight = std::max(s.weight, best_w);
  }
  return s;
}

// Triangles of `a` that have no triangle of `b` over vertices at the same positions.
size_t unmatched_triangles(const Primitive& a, const Primitive& b, const MatchStats& a_to_b) {
  std::vector<std::vector<uint32_t>> tris_of(b.vertices.size());
  for (size_t t = 0; t + 2 < b.indices.size(); t += 3)
    for (int c = 0; c < 3; ++c) tris_of[b.indices[t + c]].push_back(uint32_t(t));
  auto near = [&](uint32_t av, uint32_t bv) {
    const auto& n = a_to_b.near[av];
    return std::find(n.begin(), n.end(), bv) != n.end();
  };
  size_t missing = 0;
  for (size_t t = 0; t + 2 < a.indices.size(); t += 3) {
    const uint32_t x = a.indices[t], y = a.indices[t + 1], z = a.indices[t + 2];
    bool found = false;
    for (uint32_t bx : a_to_b.near[x]) {
      for (uint32_t bt : tris_of[bx]) {
        for (int c = 0; c < 3 && !found; ++c) {
          if (b.indices[bt + c] != bx) continue;
          found = near(y, b.indices[bt + (c + 1) % 3]) && near(z, b.indices[bt + (c + 2) % 3]);
        }
        if (found) break;
      }
      if (found) break;
    }
    missing += !found;
  }
  return missing;
}

enum class Kind { MeshoptQuantized, MeshoptFloat, Draco };

struct Case {
  const char* file;
  const char* original;
  Kind kind;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.file; }

class CompressedFile : public ::testing::TestWithParam<Case> {};

TEST_P(CompressedFile, DecodedGeometryMatchesOriginal) {
  const Case& c = GetParam();
  Glb orig = read_glb(kModelsDir / c.original);
  Glb comp = read_glb(kCompressedDir / c.file);
  ASSERT_FALSE(orig.doc.is_null());
  ASSERT_FALSE(comp.doc.is_null());
  const size_t prims = orig.doc["meshes"][0]["primitives"].size();
  ASSERT_EQ(comp.doc["meshes"][0]["primitives"].size(), prims);
  for (size_t p = 0; p < prims; ++p) {
    SCOPED_TRACE("primitive " + std::to_string(p));
    const Primitive a = read_primitive(orig, p);
    const Primitive b = read_primitive(comp, p);
    ASSERT_FALSE(a.vertices.empty());
    ASSERT_FALSE(b.vertices.empty());

    glm::dvec3 lo(INFINITY), hi(-INFINITY);
    for (const Vertex& v : a.vertices) lo = glm::min(lo, v.pos), hi = glm::max(hi, v.pos);
    const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
    double step = 0;
    Tolerance tol;
    switch (c.kind) {
      case Kind::MeshoptQuantized: {
        const glm::dmat4 m = node_matrix(mesh_node(comp).node);
        step = std::max({glm::length(glm::dvec3(m[0])), glm::length(glm::dvec3(m[1])), glm::length(glm::dvec3(m[2]))});
        tol = {0.5 * step, 0.02, 2.5 / 255};  // gltfpack: normals 8-bit snorm (octahedral with -cc), weights 8-bit unorm
        break;
      }
      case Kind::MeshoptFloat:
        tol = {0, 1e-6, 2.5 / 255};  // -noq keeps float positions/normals; weights stay 8-bit unorm
        break;
      case Kind::Draco:
        step = extent / ((1 << 11) - 1);
        tol = {0.5 * step, 0.02, 0.5 / 255};  // draco_transcoder: qp 11, qn 8 (octahedral), qw 8
        break;
    }
    // Float storage of the original and of the dequantized result: a value exactly half a step
    // from the grid (weight 0.5 at 8 bits) may round either way.
    tol.pos = tol.pos * (1 + 1e-3) + 4e-7 * std::max(extent, std::max(glm::length(lo), glm::length(hi)));
    tol.normal = tol.normal * (1 + 1e-3) + 1e-6;
    tol.weight = tol.weight * (1 + 1e-3) + 1e-6;

    const MatchStats ba = match(b.vertices, a.vertices, tol);
    const MatchStats ab = match(a.vertices, b.vertices, tol);
    EXPECT_EQ(ba.unmatched, 0u) << "decoded vertices without an original counterpart";
    EXPECT_EQ(ab.unmatched, 0u) << "original vertices without a decoded counterpart";
    EXPECT_EQ(unmatched_triangles(b, a, ba), 0u) << "decoded triangles that are not in the original";
    EXPECT_EQ(unmatched_triangles(a, b, ab), 0u) << "original triangles missing after decoding";
    std::printf("%s: %zu decoded vs %zu original vertices, %zu vs %zu triangles; max error: position %.3g (%s), "
                "normal %.3g, weight %.3g (x255 = %.2f)\n",
                c.file, b.vertices.size(), a.vertices.size(), b.indices.size() / 3, a.indices.size() / 3, ba.pos,
                step > 0 ? (std::to_string(ba.pos / step) + " steps of " + std::to_string(step)).c_str() : "unquantized",
                ba.normal, ba.weight, ba.weight * 255);
    RecordProperty("max_position_error_in_steps", step > 0 ? std::to_string(ba.pos / step) : "0");
  }
}

INSTANTIATE_TEST_SUITE_P(
    Files, CompressedFile,
    ::testing::Values(Case{"RiggedFigure_meshopt.glb", "RiggedFigure.glb", Kind::MeshoptQuantized},
                      Case{"RiggedFigure_meshopt_cc.glb", "RiggedFigure.glb", Kind::MeshoptQuantized},
                      Case{"CesiumMan_meshopt_cc.glb", "CesiumMan.glb", Kind::MeshoptQuantized},
                      Case{"Fox_meshopt.glb", "Fox.glb", Kind::MeshoptQuantized},
                      Case{"RiggedFigure_meshopt_noq.glb", "RiggedFigure.glb", Kind::MeshoptFloat},
                      Case{"SimpleSkin_meshopt_noq.glb", "SimpleSkin.glb", Kind::MeshoptFloat},
                      Case{"RiggedFigure_draco.glb", "RiggedFigure.glb", Kind::Draco},
                      Case{"CesiumMan_draco.glb", "CesiumMan.glb", Kind::Draco},
                      Case{"Fox_draco.glb", "Fox.glb", Kind::Draco},
                      Case{"SimpleSkin_draco.glb", "SimpleSkin.glb", Kind::Draco}),
    [](const ::testing::TestParamInfo<Case>& info) {
      std::string n = info.param.file;
      n = n.substr(0, n.find('.'));
      return n;
    });

// Every filter of the -cc file was applied where the spec puts it (the decode above would give
// non-unit normals and quaternions otherwise); this pins that the file really has them.
TEST(CompressedFile, CcFileUsesOctahedralAndQuaternionFilters) {
  Glb g = read_glb(kCompressedDir / "RiggedFigure_meshopt_cc.glb");
  std::set<std::string> filters;
  for (const json& bv : g.doc["bufferViews"])
    if (bv.contains("extensions")) filters.insert(bv["extensions"]["EXT_meshopt_compression"].value("filter", std::string("NONE")));
  EXPECT_TRUE(filters.count("OCTAHEDRAL"));
  EXPECT_TRUE(filters.count("QUATERNION"));
  // Quaternion keys (rotation outputs, 16-bit snorm) must come out unit length.
  for (const json& anim : g.doc["animations"]) {
    for (const json& ch : anim["channels"]) {
      if (ch["target"]["path"] != "rotation") continue;
      const int out = anim["samplers"][ch["sampler"].get<int>()]["output"];
      const std::vector<double> q = read_accessor(g, out);
      for (size_t i = 0; i + 3 < q.size(); i += 4)
        EXPECT_NEAR(std::sqrt(q[i] * q[i] + q[i + 1] * q[i + 1] + q[i + 2] * q[i + 2] + q[i + 3] * q[i + 3]), 1.0, 2e-4);
    }
  }
}

// What the importer must know about gltfpack's quantized skinned meshes: glTF ignores a skinned
// mesh node's transform, so gltfpack folds the dequantization Q (the mesh node's TRS) into every
// inverse bind matrix: IBM_compressed = IBM_original * Q. Plain glTF skinning of the raw integer
// positions is then right, and the importer must not apply the node transform itself.
TEST(CompressedFile, QuantizedSkinsFoldDequantizationIntoInverseBind) {
  for (const auto& [file, original] : {std::pair{"RiggedFigure_meshopt.glb", "RiggedFigure.glb"},
                                       std::pair{"CesiumMan_meshopt_cc.glb", "CesiumMan.glb"},
                                       std::pair{"Fox_meshopt.glb", "Fox.glb"}}) {
    SCOPED_TRACE(file);
    Glb orig = read_glb(kModelsDir / original);
    Glb comp = read_glb(kCompressedDir / file);
    const MeshNode mo = mesh_node(orig), mc = mesh_node(comp);
    const glm::dmat4 q = node_matrix(mc.node);
    EXPECT_NE(q, glm::dmat4(1.0));
    auto ibms = [](Glb& g, const MeshNode& mn) {
      const std::vector<double> v = read_accessor(g, g.doc["skins"][mn.node["skin"].get<int>()]["inverseBindMatrices"]);
      std::map<std::string, glm::dmat4> out;
      for (size_t k = 0; k < mn.joint_names.size(); ++k) {
        glm::dmat4 m;
        for (int c = 0; c < 4; ++c)
          for (int r = 0; r < 4; ++r) m[c][r] = v[16 * k + 4 * c + r];
        out[mn.joint_names[k]] = m;
      }
      return out;
    };
    const auto io = ibms(orig, mo), ic = ibms(comp, mc);
    ASSERT_EQ(io.size(), ic.size());
    for (const auto& [name, m] : io) {
      ASSERT_TRUE(ic.count(name)) << name;
      const glm::dmat4 expect = m * q;
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
          EXPECT_NEAR(ic.at(name)[c][r], expect[c][r], 1e-5 * (1 + std::abs(expect[c][r]))) << name << " [" << c << "][" << r << "]";
    }
  }
}

// ---- synthetic round trips through the libraries' encoders ----

std::vector<uint8_t> encode_vertices(const void* data, size_t count, size_t stride) {
  std::vector<uint8_t> buf(meshopt_encodeVertexBufferBound(count, stride));
  buf.resize(meshopt_encodeVertexBuffer(buf.data(), buf.size(), data, count, stride));
  return buf;
}

TEST(Meshopt, AttributesRoundTripExactly) {
  std::vector<uint32_t> v(100 * 3);
  for (size_t i = 0; i < v.size(); ++i) v[i] = uint32_t(i * 2654435761u);
  const auto enc = encode_vertices(v.data(), 100, 12);
  std::vector<uint8_t> out(100 * 12);
  decode_meshopt_view(enc, 100, 12, "ATTRIBUTES", "NONE", out, "bv");
  EXPECT_EQ(std::memcmp(out.data(), v.data(), out.size()), 0);
}

TEST(Meshopt, TrianglesAndIndicesRoundTrip) {
  std::vector<uint32_t> tri;
  for (uint32_t i = 0; i < 50; ++i) tri.insert(tri.end(), {i, i + 1, i + 2});
  for (size_t width : {2u, 4u}) {
    SCOPED_TRACE(width);
    std::vector<uint8_t> enc(meshopt_encodeIndexBufferBound(tri.size(), 52));
    enc.resize(meshopt_encodeIndexBuffer(enc.data(), enc.size(), tri.data(), tri.size()));
    std::vector<uint8_t> out(tri.size() * width);
    decode_meshopt_view(enc, tri.size(), width, "TRIANGLES", "NONE", out, "bv");
    // The triangle codec may rotate a triangle's corners (winding kept) to code it cheaper.
    for (size_t t = 0; t < tri.size(); t += 3) {
      uint32_t x[3] = {0, 0, 0};
      for (int c = 0; c < 3; ++c) std::memcpy(&x[c], &out[(t + c) * width], width);
      const int r = x[0] == tri[t] ? 0 : x[1] == tri[t] ? 1 : 2;
      ASSERT_EQ(x[r], tri[t]) << t;
      ASSERT_EQ(x[(r + 1) % 3], tri[t + 1]) << t;
      ASSERT_EQ(x[(r + 2) % 3], tri[t + 2]) << t;
    }
    std::vector<uint32_t> seq = {7, 3, 900, 901, 0, 65535, 12};
    std::vector<uint8_t> enc2(meshopt_encodeIndexSequenceBound(seq.size(), 65536));
    enc2.resize(meshopt_encodeIndexSequence(enc2.data(), enc2.size(), seq.data(), seq.size()));
    std::vector<uint8_t> out2(seq.size() * width);
    decode_meshopt_view(enc2, seq.size(), width, "INDICES", "NONE", out2, "bv");
    for (size_t i = 0; i < seq.size(); ++i) {
      uint32_t x = 0;
      std::memcpy(&x, &out2[i * width], width);
      ASSERT_EQ(x, seq[i]) << i;
    }
  }
}

TEST(Meshopt, FiltersDecodeToTheEncodedValues) {
  const size_t n = 64;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<float> unit(n * 4), quat(n * 4), values(n * 4);
  for (size_t i = 0; i < n; ++i) {
    glm::vec3 d(u(rng), u(rng), u(rng) + 2);
    d = glm::normalize(d);
    unit[4 * i] = d.x, unit[4 * i + 1] = d.y, unit[4 * i + 2] = d.z, unit[4 * i + 3] = 1;
    glm::vec4 q = glm::normalize(glm::vec4(u(rng), u(rng), u(rng), u(rng)));
    quat[4 * i] = q.x, quat[4 * i + 1] = q.y, quat[4 * i + 2] = q.z, quat[4 * i + 3] = q.w;
    for (int k = 0; k < 4; ++k) values[4 * i + k] = u(rng) * 1000;
  }
  {  // OCTAHEDRAL, 8-bit (stride 4) and 16-bit (stride 8) snorm output
    for (size_t stride : {4u, 8u}) {
      std::vector<uint8_t> filtered(n * stride);
      meshopt_encodeFilterOct(filtered.data(), n, stride, stride == 4 ? 8 : 16, unit.data());
      const auto enc = encode_vertices(filtered.data(), n, stride);
      std::vector<uint8_t> out(n * stride);
      decode_meshopt_view(enc, n, stride, "ATTRIBUTES", "OCTAHEDRAL", out, "bv");
      for (size_t i = 0; i < n; ++i) {
        for (int k = 0; k < 3; ++k) {
          double c;
          if (stride == 4) {
            c = int8_t(out[i * 4 + k]) / 127.0;
          } else {
            int16_t s;
            std::memcpy(&s, &out[i * 8 + 2 * k], 2);
            c = s / 32767.0;
          }
          ASSERT_NEAR(c, unit[4 * i + k], stride == 4 ? 0.02 : 1e-4) << i;
        }
      }
    }
  }
  {  // QUATERNION: 16-bit snorm components, sign of the whole quaternion free
    std::vector<uint8_t> filtered(n * 8);
    meshopt_encodeFilterQuat(filtered.data(), n, 8, 12, quat.data());
    const auto enc = encode_vertices(filtered.data(), n, 8);
    std::vector<uint8_t> out(n * 8);
    decode_meshopt_view(enc, n, 8, "ATTRIBUTES", "QUATERNION", out, "bv");
    for (size_t i = 0; i < n; ++i) {
      double dot = 0;
      for (int k = 0; k < 4; ++k) {
        int16_t s;
        std::memcpy(&s, &out[i * 8 + 2 * k], 2);
        dot += s / 32767.0 * quat[4 * i + k];
      }
      ASSERT_NEAR(std::abs(dot), 1.0, 1e-3) << i;
    }
  }
  {  // EXPONENTIAL: floats with a 16-bit mantissa shared per 16-byte vector
    std::vector<uint8_t> filtered(n * 16);
    meshopt_encodeFilterExp(filtered.data(), n, 16, 16, values.data());
    const auto enc = encode_vertices(filtered.data(), n, 16);
    std::vector<uint8_t> out(n * 16);
    decode_meshopt_view(enc, n, 16, "ATTRIBUTES", "EXPONENTIAL", out, "bv");
    for (size_t i = 0; i < n * 4; ++i) {
      float f;
      std::memcpy(&f, &out[4 * i], 4);
      ASSERT_NEAR(f, values[i], 1000.0 / (1 << 14)) << i;
    }
  }
}

// ---- error paths ----

// The call must throw vkskin::Error whose message contains `needle`; anything else fails.
void expect_error(const std::function<void()>& f, const std::string& needle) {
  try {
    f();
  } catch (const vkskin::Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_EQ(e.item(), "item") << e.what();
    return;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "non-vkskin exception: " << e.what();
    return;
  }
  ADD_FAILURE() << "no error (expected \"" << needle << "\")";
}

// Throws only vkskin::Error or returns; reports whether it threw.
bool error_or_ok(const std::function<void()>& f) {
  try {
    f();
  } catch (const vkskin::Error&) {
    return true;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "non-vkskin exception: " << e.what();
  }
  return false;
}

TEST(MeshoptErrors, SpecRulesOnModeFilterStride) {
  const std::vector<uint8_t> junk(64, 0xa0);
  auto call = [&](size_t count, size_t stride, const char* mode, const char* filter) {
    return [=, &junk] {
      std::vector<uint8_t> out(count * stride);
      decode_meshopt_view(junk, count, stride, mode, filter, out, "item");
    };
  };
  expect_error(call(4, 4, "VERTICES", "NONE"), "unknown mode \"VERTICES\"");
  expect_error(call(4, 4, "ATTRIBUTES", "ZIP"), "unknown filter \"ZIP\"");
  expect_error(call(4, 4, "ATTRIBUTES", ""), "unknown filter \"\"");  // the importer passes "NONE" when omitted
  expect_error(call(4, 4, "ATTRIBUTES\n", "NONE"), "unknown mode \"ATTRIBUTES\\x0a\"");  // printable()
  expect_error(call(4, 0, "ATTRIBUTES", "NONE"), "byteStride must not be 0");
  expect_error(call(4, 6, "ATTRIBUTES", "NONE"), "byteStride 6 for mode ATTRIBUTES must be a multiple of 4 and at most 256");
  expect_error(call(4, 260, "ATTRIBUTES", "NONE"), "at most 256");
  expect_error(call(7, 2, "TRIANGLES", "NONE"), "count 7 for mode TRIANGLES is not a multiple of 3");
  expect_error(call(6, 1, "TRIANGLES", "NONE"), "byteStride 1 for mode TRIANGLES must be 2 or 4");
  expect_error(call(6, 8, "TRIANGLES", "NONE"), "must be 2 or 4");
  expect_error(call(5, 3, "INDICES", "NONE"), "byteStride 3 for mode INDICES must be 2 or 4");
  expect_error(call(6, 4, "TRIANGLES", "OCTAHEDRAL"), "filter OCTAHEDRAL is only allowed with mode ATTRIBUTES");
  expect_error(call(6, 4, "INDICES", "EXPONENTIAL"), "only allowed with mode ATTRIBUTES");
  expect_error(call(4, 12, "ATTRIBUTES", "OCTAHEDRAL"), "byteStride 12 for filter OCTAHEDRAL must be 4 or 8");
  expect_error(call(4, 4, "ATTRIBUTES", "QUATERNION"), "byteStride 4 for filter QUATERNION must be 8");
  expect_error(call(4, 16, "ATTRIBUTES", "QUATERNION"), "must be 8");
}

TEST(MeshoptErrors, OutputSizeMustBeCountTimesStride) {
  std::vector<uint32_t> v(30, 5);
  const auto enc = encode_vertices(v.data(), 10, 12);
  for (size_t size : {0u, 119u, 121u, 240u}) {
    expect_error(
        [&] {
          std::vector<uint8_t> out(size);
          decode_meshopt_view(enc, 10, 12, "ATTRIBUTES", "NONE", out, "item");
        },
        "output has " + std::to_string(size) + " bytes, count * byteStride is 120");
  }
  expect_error(
      [&] {
        std::vector<uint8_t> out(16);
        decode_meshopt_view(enc, SIZE_MAX / 2, 4, "ATTRIBUTES", "NONE", out, "item");
      },
      "overflows");
}

TEST(MeshoptErrors, TruncatedAndCorruptStreams) {
  Glb g = read_glb(kCompressedDir / "CesiumMan_meshopt_cc.glb");
  ASSERT_FALSE(g.doc.is_null());
  size_t checked = 0;
  for (const json& bv : g.doc["bufferViews"]) {
    if (!bv.contains("extensions")) continue;
    const json& ext = bv["extensions"]["EXT_meshopt_compression"];
    const size_t count = ext["count"], stride = ext["byteStride"];
    const std::string mode = ext["mode"], filter = ext.value("filter", std::string("NONE"));
    const auto full = bin_range(g, ext);
    std::vector<uint8_t> out(count * stride);
    decode_meshopt_view(full, count, stride, mode, filter, out, "item");  // the intact stream decodes
    // Every truncation of an attribute stream misplaces its tail block: meshoptimizer checks that
    // the stream is consumed exactly, so each must be refused. Index streams keep no such check
    // (their tail is a fixed-size table), so for them only "no crash, only vkskin::Error" holds.
    for (size_t len = 0; len < full.size(); len += std::max<size_t>(1, full.size() / 97)) {
      std::vector<uint8_t> cut(full.begin(), full.begin() + len);  // own allocation: ASan sees overreads
      const bool threw = error_or_ok([&] { decode_meshopt_view(cut, count, stride, mode, filter, out, "item"); });
      if (mode == "ATTRIBUTES") {
        EXPECT_TRUE(threw) << "length " << len << " of " << full.size();
      }
    }
    expect_error(
        [&] {
          std::vector<uint8_t> bad(full.begin(), full.end());
          bad[0] ^= 0x55;  // the header byte names the codec version
          decode_meshopt_view(bad, count, stride, mode, filter, out, "item");
        },
        "corrupt EXT_meshopt_compression data");
    std::mt19937 rng(1234);
    for (int trial = 0; trial < 50; ++trial) {
      std::vector<uint8_t> bad(full.begin(), full.end());
      for (int k = 0; k < 4; ++k) bad[rng() % bad.size()] ^= uint8_t(1 + rng() % 255);
      error_or_ok([&] { decode_meshopt_view(bad, count, stride, mode, filter, out, "item"); });
    }
    ++checked;
  }
  EXPECT_GE(checked, 5u);
}

// A Draco bitstream built with the library's encoder: 2 triangles, 4 points, with a float
// position, a normalized int8 attribute (the most negative value must clamp to -1), an uint16
// integer attribute and a normalized uint8 one. No quantization, so every value comes back.
std::vector<uint8_t> small_draco_mesh(int method, bool with_metadata = false) {
  draco::TriangleSoupMeshBuilder b;
  b.Start(2);
  if (with_metadata) {  // a key/value tree in front of the connectivity, which the size check skips
    auto md = std::make_unique<draco::GeometryMetadata>();
    md->AddEntryString("name", std::string(300, 'x'));
    md->AddEntryInt("answer", 42);
    auto sub = std::make_unique<draco::Metadata>();
    sub->AddEntryInt("depth", 1);
    md->AddSubMetadata("child", std::move(sub));
    b.AddMetadata(std::move(md));
  }
  const int pos = b.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const int nrm = b.AddAttribute(draco::GeometryAttribute::NORMAL, 3, draco::DT_INT8, true);
  const int joints = b.AddAttribute(draco::GeometryAttribute::GENERIC, 4, draco::DT_UINT16, false);
  const int weights = b.AddAttribute(draco::GeometryAttribute::GENERIC, 4, draco::DT_UINT8, true);
  const float p[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 2, 0}, {0, 2, 0.5f}};
  const int8_t n[4][3] = {{0, 0, 127}, {-128, 0, 0}, {0, 127, 0}, {64, -64, 0}};
  const uint16_t j[4][4] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {300, 0, 0, 0}, {65535, 1, 0, 0}};
  const uint8_t w[4][4] = {{255, 0, 0, 0}, {128, 127, 0, 0}, {85, 85, 85, 0}, {0, 0, 0, 255}};
  const int faces[2][3] = {{0, 1, 2}, {0, 2, 3}};
  for (int f = 0; f < 2; ++f) {
    const int* c = faces[f];
    b.SetAttributeValuesForFace(pos, draco::FaceIndex(f), p[c[0]], p[c[1]], p[c[2]]);
    b.SetAttributeValuesForFace(nrm, draco::FaceIndex(f), n[c[0]], n[c[1]], n[c[2]]);
    b.SetAttributeValuesForFace(joints, draco::FaceIndex(f), j[c[0]], j[c[1]], j[c[2]]);
    b.SetAttributeValuesForFace(weights, draco::FaceIndex(f), w[c[0]], w[c[1]], w[c[2]]);
  }
  std::unique_ptr<draco::Mesh> mesh = b.Finalize();
  EXPECT_TRUE(mesh);
  draco::Encoder enc;
  enc.SetEncodingMethod(method);
  draco::EncoderBuffer buf;
  const draco::Status s = enc.EncodeMeshToBuffer(*mesh, &buf);
  EXPECT_TRUE(s.ok()) << s.error_msg_string();
  return std::vector<uint8_t>(buf.data(), buf.data() + buf.size());
}

TEST(Draco, AttributeKindsDecodeToTheirValues) {
  for (int method : {draco::MESH_SEQUENTIAL_ENCODING, draco::MESH_EDGEBREAKER_ENCODING}) {
    SCOPED_TRACE(method);
    const std::vector<uint8_t> bits = small_draco_mesh(method);
    const DracoPrimitive d = decode_draco_primitive(bits, {3, 0, 2, 1}, "item");  // any order
    ASSERT_EQ(d.attributes.size(), 4u);
    ASSERT_EQ(d.indices.size(), 6u);
    EXPECT_EQ(d.attributes[0].unique_id, 3);
    EXPECT_EQ(d.attributes[1].unique_id, 0);
    // Draco may renumber (and deduplicate) points; follow each point by its position.
    for (uint32_t pt = 0; pt < d.point_count; ++pt) {
      const float* pos = &d.attributes[1].values[pt * 3];
      const float* w = &d.attributes[0].values[pt * 4];
      const float* j = &d.attributes[2].values[pt * 4];
      const float* n = &d.attributes[3].values[pt * 3];
      if (pos[0] == 1 && pos[1] == 0) {  // point 1
        EXPECT_EQ(n[0], -1.0f) << "-128 of a normalized int8 clamps to -1 (glTF), not -128/127";
        EXPECT_FLOAT_EQ(w[0], 128 / 255.0f);
        EXPECT_FLOAT_EQ(w[1], 127 / 255.0f);
        EXPECT_EQ(j[3], 7.0f);
      } else if (pos[0] == 0 && pos[1] == 2) {  // point 3
        EXPECT_EQ(j[0], 65535.0f) << "integer attributes keep their integer values";
        EXPECT_FLOAT_EQ(n[0], 64 / 127.0f);
        EXPECT_FLOAT_EQ(pos[2], 0.5f);
        EXPECT_EQ(w[3], 1.0f);
      } else if (pos[0] == 1 && pos[1] == 2) {  // point 2
        EXPECT_EQ(j[0], 300.0f);
      }
    }
    for (uint32_t i : d.indices) EXPECT_LT(i, d.point_count);
  }
}

TEST(Draco, MetadataInFrontOfTheConnectivity) {
  for (int method : {draco::MESH_SEQUENTIAL_ENCODING, draco::MESH_EDGEBREAKER_ENCODING}) {
    SCOPED_TRACE(method);
    const std::vector<uint8_t> bits = small_draco_mesh(method, true);
    ASSERT_TRUE(((bits[9] | (bits[10] << 8)) & 0x8000) != 0) << "metadata flag";
    const DracoPrimitive d = decode_draco_primitive(bits, {0}, "item");
    EXPECT_EQ(d.indices.size(), 6u);
  }
}

// The most compressible real connectivity (a flat regular grid, exact at 11 bits) must stay
// under the decoder's faces-per-byte bound with room to spare.
TEST(Draco, DenseFlatGridIsNotRefused) {
  const int n = 200;
  draco::TriangleSoupMeshBuilder b;
  b.Start(2 * n * n);
  const int pos = b.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  int f = 0;
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const float a[3] = {float(x), float(y), 0}, bb[3] = {float(x + 1), float(y), 0};
      const float c[3] = {float(x), float(y + 1), 0}, d[3] = {float(x + 1), float(y + 1), 0};
      b.SetAttributeValuesForFace(pos, draco::FaceIndex(f++), a, bb, d);
      b.SetAttributeValuesForFace(pos, draco::FaceIndex(f++), a, d, c);
    }
  }
  std::unique_ptr<draco::Mesh> mesh = b.Finalize();
  draco::Encoder enc;
  enc.SetSpeedOptions(0, 0);
  enc.SetAttributeQuantization(draco::GeometryAttribute::POSITION, 11);
  draco::EncoderBuffer buf;
  ASSERT_TRUE(enc.EncodeMeshToBuffer(*mesh, &buf).ok());
  const std::vector<uint8_t> bits(buf.data(), buf.data() + buf.size());
  const DracoPrimitive d = decode_draco_primitive(bits, {0}, "item");
  EXPECT_EQ(d.indices.size(), size_t(6 * n * n));
  std::printf("flat grid: %d faces in %zu bytes = %.1f faces per byte\n", 2 * n * n, bits.size(),
              2.0 * n * n / bits.size());
}

TEST(DracoErrors, UnknownUniqueId) {
  const std::vector<uint8_t> bits = small_draco_mesh(draco::MESH_EDGEBREAKER_ENCODING);
  expect_error([&] { decode_draco_primitive(bits, {0, 9}, "item"); }, "no attribute with unique id 9");
  expect_error([&] { decode_draco_primitive(bits, {-1}, "item"); }, "no attribute with unique id -1");
}

TEST(DracoErrors, AttributeWithTooManyComponents) {
  draco::TriangleSoupMeshBuilder b;
  b.Start(1);
  const int pos = b.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const int wide = b.AddAttribute(draco::GeometryAttribute::GENERIC, 20, draco::DT_FLOAT32);
  const float p[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  float w[3][20] = {};
  w[1][19] = 1;
  b.SetAttributeValuesForFace(pos, draco::FaceIndex(0), p[0], p[1], p[2]);
  b.SetAttributeValuesForFace(wide, draco::FaceIndex(0), w[0], w[1], w[2]);
  std::unique_ptr<draco::Mesh> mesh = b.Finalize();
  draco::Encoder enc;
  draco::EncoderBuffer buf;
  ASSERT_TRUE(enc.EncodeMeshToBuffer(*mesh, &buf).ok());
  const std::vector<uint8_t> bits(buf.data(), buf.data() + buf.size());
  EXPECT_EQ(decode_draco_primitive(bits, {0}, "item").attributes[0].components, 3);
  expect_error([&] { decode_draco_primitive(bits, {0, 1}, "item"); }, "attribute 1 has 20 components (1 to 16 are accepted)");
}

TEST(DracoErrors, PointCloudIsRefused) {
  draco::PointCloudBuilder b;
  b.Start(3);
  const int pos = b.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const float p[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  for (int i = 0; i < 3; ++i) b.SetAttributeValueForPoint(pos, draco::PointIndex(i), p[i]);
  std::unique_ptr<draco::PointCloud> pc = b.Finalize(false);
  draco::Encoder enc;
  draco::EncoderBuffer buf;
  ASSERT_TRUE(enc.EncodePointCloudToBuffer(*pc, &buf).ok());
  const std::vector<uint8_t> bits(buf.data(), buf.data() + buf.size());
  expect_error([&] { decode_draco_primitive(bits, {0}, "item"); }, "point cloud, not a triangle mesh");
}

TEST(DracoErrors, AbsurdClaimedCountsAreRefusedBeforeDecoding) {
  // Header: "DRACO", bitstream 2.2, triangular mesh, method, flags 0.
  auto header = [](uint8_t method) { return std::vector<uint8_t>{'D', 'R', 'A', 'C', 'O', 2, 2, 1, method, 0, 0}; };
  auto varint = [](std::vector<uint8_t>& v, uint32_t x) {
    do {
      v.push_back(uint8_t((x & 0x7f) | (x > 0x7f ? 0x80 : 0)));
      x >>= 7;
    } while (x);
  };
  {  // edgebreaker: 100M vertices, 200M faces in a few dozen bytes
    std::vector<uint8_t> v = header(1);
    v.push_back(0);  // traversal decoder
    varint(v, 100'000'000);
    varint(v, 200'000'000);
    v.push_back(0);
    varint(v, 1000);
    varint(v, 0);
    v.resize(64, 0);
    expect_error([&] { decode_draco_primitive(v, {0}, "item"); }, "claims 200000000 faces and 100000000 vertices in 64 bytes");
  }
  {  // sequential: few faces, 4 billion points (sizes every attribute)
    std::vector<uint8_t> v = header(0);
    varint(v, 1);
    varint(v, 4'000'000'000u);
    v.resize(40, 0);
    expect_error([&] { decode_draco_primitive(v, {0}, "item"); }, "claims 1 faces and 4000000000 vertices");
  }
  {  // bitstream 1.x: fixed-width uint32 counts
    std::vector<uint8_t> v = {'D', 'R', 'A', 'C', 'O', 1, 2, 1, 0, 0, 0};
    for (uint32_t x : {3u, 0x7fffffffu})
      for (int k = 0; k < 4; ++k) v.push_back(uint8_t(x >> (8 * k)));
    v.resize(40, 0);
    expect_error([&] { decode_draco_primitive(v, {0}, "item"); }, "vertices in 40 bytes");
  }
}

TEST(DracoErrors, HeaderProblems) {
  expect_error([&] { decode_draco_primitive({}, {0}, "item"); }, "no Draco header");
  const std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', 13, 10, 26, 10, 0, 0, 0, 13};
  expect_error([&] { decode_draco_primitive(png, {0}, "item"); }, "no Draco header");
  const std::vector<uint8_t> v3 = {'D', 'R', 'A', 'C', 'O', 3, 0, 1, 1, 0, 0, 0, 0, 0, 0, 0};
  expect_error([&] { decode_draco_primitive(v3, {0}, "item"); }, "unsupported Draco bitstream version 3.0");
  const std::vector<uint8_t> kind = {'D', 'R', 'A', 'C', 'O', 2, 2, 7, 1, 0, 0, 0, 0, 0, 0, 0};
  expect_error([&] { decode_draco_primitive(kind, {0}, "item"); }, "unknown geometry type 7");
  const std::vector<uint8_t> method = {'D', 'R', 'A', 'C', 'O', 2, 2, 1, 9, 0, 0, 0, 0, 0, 0, 0};
  expect_error([&] { decode_draco_primitive(method, {0}, "item"); }, "unknown encoding method 9");
}

TEST(DracoErrors, TruncatedAndCorruptStreams) {
  Glb g = read_glb(kCompressedDir / "RiggedFigure_draco.glb");
  ASSERT_FALSE(g.doc.is_null());
  const json& ext = g.doc["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"];
  std::vector<int> ids;
  for (const auto& [name, id] : ext["attributes"].items()) ids.push_back(id);
  const auto full = bin_range(g, g.doc["bufferViews"][ext["bufferView"].get<int>()]);
  EXPECT_EQ(decode_draco_primitive(full, ids, "item").attributes.size(), ids.size());
  size_t refused = 0, tried = 0;
  for (size_t len = 0; len < full.size(); len += std::max<size_t>(1, full.size() / 150), ++tried) {
    std::vector<uint8_t> cut(full.begin(), full.begin() + len);
    const bool threw = error_or_ok([&] { decode_draco_primitive(cut, ids, "item"); });
    if (!threw) std::printf("Draco stream cut at %zu of %zu bytes still decoded\n", len, full.size());
    refused += threw;
  }
  // Draco reads attribute data up to its end, so every cut loses something it needs, except
  // cuts into the padding that rounds the bufferView up to 4 bytes.
  EXPECT_GE(refused + 1, tried);
  std::mt19937 rng(99);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> bad(full.begin(), full.end());
    for (int k = 0; k < 1 + trial % 8; ++k) bad[11 + rng() % (bad.size() - 11)] ^= uint8_t(1 + rng() % 255);
    error_or_ok([&] {
      const DracoPrimitive d = decode_draco_primitive(bad, ids, "item");
      for (uint32_t i : d.indices) ASSERT_LT(i, d.point_count);
      for (const auto& a : d.attributes) ASSERT_EQ(a.values.size(), size_t(d.point_count) * a.components);
    });
  }
}

}  // namespace
