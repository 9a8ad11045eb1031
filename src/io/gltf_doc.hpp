// SPDX-License-Identifier: MIT
// The glTF document as the importer needs it: lean structs converted from the JSON while it is
// parsed (gltf_json.cpp), so no DOM of the whole file is ever held, and the loaded buffers
// (gltf_container.cpp). Internal to the glTF importer.
//
// Indices are kept as read (int64, -1 = absent) and checked against the arrays when used; every
// value that must be an integer was one in the JSON (1.0, 0.5, -7, 2^32 are errors, never
// truncated), and every byte offset / length / count fits uint64.
#pragma once

#include "vkskin/io/asset.hpp"
#include "vkskin/model/clip.hpp"
#include "vkskin/model/skeleton.hpp"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace vkskin::io::gltf {

constexpr int kByte = 5120, kUByte = 5121, kShort = 5122, kUShort = 5123, kUInt = 5125, kFloat = 5126;
enum class Type : uint8_t { Scalar, Vec2, Vec3, Vec4, Mat2, Mat3, Mat4 };

int component_size(int component_type);  // 0 for an unknown code
const char* component_name(int component_type);
int type_components(Type type);
const char* type_name(Type type);

// 16 bytes: a file of 10^6 empty nodes (3 MB) must fit SPEC 8's 16 x 3 MB + 64 MiB.
struct NodeDoc {
  int32_t mesh = -1;
  int32_t skin = -1;
  uint32_t child_begin = 0;  // into Document::children (files are far below 2^32 bytes)
  uint32_t child_count = 0;
};

struct MeshoptDoc {
  int64_t buffer = -1;
  uint64_t byte_offset = 0;
  uint64_t byte_length = 0;
  uint64_t byte_stride = 0;
  uint64_t count = 0;
  std::string mode;
  std::string filter = "NONE";
  std::string extension;  // EXT_meshopt_compression or KHR_meshopt_compression
};

struct BufferDoc {
  bool has_uri = false;
  std::string uri;
  uint64_t byte_length = 0;
  bool meshopt_fallback = false;
};

struct ViewDoc {
  int64_t buffer = -1;
  uint64_t byte_offset = 0;
  uint64_t byte_length = 0;
  uint64_t byte_stride = 0;  // 0: tightly packed
  bool has_meshopt = false;
  MeshoptDoc meshopt;
};

struct SparseDoc {
  uint64_t count = 0;
  int64_t indices_view = -1;
  uint64_t indices_offset = 0;
  int indices_component = 0;
  int64_t values_view = -1;
  uint64_t values_offset = 0;
};

struct AccessorDoc {
  int64_t view = -1;
  uint64_t byte_offset = 0;
  int component = 0;
  uint64_t count = 0;
  Type type = Type::Scalar;
  bool normalized = false;
  bool has_sparse = false;
  SparseDoc sparse;
};

using AttributeMap = std::vector<std::pair<std::string, int64_t>>;  // in file order, names unique

struct PrimitiveDoc {
  AttributeMap attributes;
  int64_t indices = -1;
  std::vector<AttributeMap> targets;  // morph targets: POSITION / NORMAL / TANGENT accessors
  bool has_draco = false;
  int64_t draco_view = -1;
  AttributeMap draco_attributes;
};

struct MeshDoc {
  std::string name;
  std::vector<float> weights;  // default morph weights (empty: none given)
  std::vector<PrimitiveDoc> primitives;
};

struct SkinDoc {
  std::vector<int64_t> joints;
  int64_t inverse_bind = -1;
  int64_t skeleton = -1;
};

struct ChannelDoc {
  int64_t sampler = -1;
  int64_t node = -1;
  std::string path;
};

struct SamplerDoc {
  int64_t input = -1;
  int64_t output = -1;
  Interpolation interpolation = Interpolation::Linear;
};

struct AnimationDoc {
  std::string name;
  std::vector<ChannelDoc> channels;
  std::vector<SamplerDoc> samplers;
};

struct Document {
  // Nodes: names and rest transforms go straight into the skeleton's arrays (parents later).
  std::vector<std::string> node_names;
  std::vector<Transform> node_rest;
  std::vector<NodeDoc> nodes;
  std::vector<int32_t> children;
  // Nodes with a `weights` array (morph weights overriding their mesh's), kept apart so that
  // NodeDoc stays 16 bytes: (node, weights), in node order.
  std::vector<std::pair<int32_t, std::vector<float>>> node_weights;
  std::vector<MeshDoc> meshes;
  std::vector<SkinDoc> skins;
  std::vector<AccessorDoc> accessors;
  std::vector<ViewDoc> views;
  std::vector<BufferDoc> buffers;
  std::vector<AnimationDoc> animations;
  std::vector<std::string> image_uris;  // string uris of images (never read)
  int64_t scene = -1;
  std::vector<std::vector<int32_t>> scenes;  // root node indices per scene
  std::vector<std::string> extensions_required;
  std::vector<std::string> warnings;  // complete "<file>: <item>: <problem>" lines
};

// Parses and converts the JSON text (strict types, bounded depth; unknown properties, extras and
// unused extensions are skipped without being stored). Throws Error("<file>: <item>", ...).
Document parse_document(const uint8_t* json, size_t size, const std::string& file);

// GLB container: the JSON chunk and the BIN chunk (empty span when there is none).
struct GlbChunks {
  std::span<const uint8_t> json;
  std::span<const uint8_t> bin;
  bool has_bin = false;
};
GlbChunks split_glb(const uint8_t* data, size_t size, const std::string& file);

// Buffer bytes. Each distinct external file and the BIN chunk are held once however many
// buffers name them; a meshopt fallback buffer without a uri has no bytes (has_data false).
struct LoadedBuffer {
  std::span<const uint8_t> bytes;
  bool has_data = false;
};
struct BufferSet {
  std::vector<LoadedBuffer> buffers;  // parallel to Document::buffers
  std::vector<std::unique_ptr<std::vector<uint8_t>>> owned;
  uint64_t bytes_read = 0;  // distinct bytes loaded (external files, decoded data: URIs)
  std::vector<SourceFile> sources;  // the external files read
};
// base_dir empty: external URIs are refused.
BufferSet load_buffers(const Document& doc, const GlbChunks* glb, const std::filesystem::path& base_dir,
                       const std::string& file);
// The external images that exist inside base_dir (a uri that does not resolve is harmless: images
// are never read).
std::vector<SourceFile> image_sources(const Document& doc, const std::filesystem::path& base_dir);

}  // namespace vkskin::io::gltf
