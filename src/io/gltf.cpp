// glTF 2.0 importer. tinygltf parses the JSON and GLB containers; everything it hands over is
// checked here before use (indices, accessor byte ranges, component types, node graph, keys).
#include "io/asset.hpp"

#include "io/detail.hpp"
#include "math/quat.hpp"
#include "math/rotation.hpp"

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace vkskin::io {

namespace {

using detail::at;
namespace fs = std::filesystem;

constexpr int kMaxJsonDepth = 64;
// Limits against amplification (a mesh used by many skinned nodes is copied per node; every clip
// has a slot per node). Far above the sample models (RecursiveSkeletons: 3360 vertices, 924 nodes).
constexpr uint64_t kMaxClipJoints = uint64_t(1) << 21;
constexpr uint64_t kMaxSkinnedSlots = uint64_t(1) << 26;  // vertices x influence slots, all primitives

std::string first_line(const std::string& s) {
  std::string out = s.substr(0, s.find('\n'));
  while (!out.empty() && (out.back() == '\r' || out.back() == ' ')) {
    out.pop_back();
  }
  return out;
}

std::string num(double v) {
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

// ---------------------------------------------------------------------------------------------
// Containers

struct GlbChunks {
  const uint8_t* json = nullptr;
  size_t json_size = 0;
  size_t length = 0;  // the header's total length
};

uint32_t read_u32(const uint8_t* p) {
  return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}

// Checks the whole GLB layout (header, every chunk's length and alignment) so that tinygltf only
// ever sees a well-formed container.
GlbChunks check_glb(const uint8_t* data, size_t size, const std::string& file) {
  if (size < 12) {
    throw Error(at(file, "GLB header"), "file is " + std::to_string(size) + " bytes, shorter than the 12-byte header");
  }
  if (std::memcmp(data, "glTF", 4) != 0) {
    throw Error(at(file, "GLB header"), "wrong magic (expected \"glTF\")");
  }
  const uint32_t version = read_u32(data + 4);
  if (version != 2) {
    throw Error(at(file, "GLB header"), "unsupported container version " + std::to_string(version) + " (expected 2)");
  }
  const uint64_t length = read_u32(data + 8);
  if (length > size) {
    throw Error(at(file, "GLB header"), "truncated: header says " + std::to_string(length) + " bytes, file has " +
                                            std::to_string(size));
  }
  if (length < 20) {
    throw Error(at(file, "GLB header"), "length " + std::to_string(length) + " leaves no room for the JSON chunk");
  }
  GlbChunks out;
  out.length = static_cast<size_t>(length);
  uint64_t pos = 12;
  int index = 0;
  bool have_bin = false;
  while (pos < length) {
    const std::string item = "GLB chunk " + std::to_string(index);
    if (length - pos < 8) {
      throw Error(at(file, item), "truncated chunk header at byte " + std::to_string(pos));
    }
    const uint64_t chunk_length = read_u32(data + pos);
    const uint32_t type = read_u32(data + pos + 4);
    if (chunk_length > length - pos - 8) {
      throw Error(at(file, item), "truncated: chunk of " + std::to_string(chunk_length) + " bytes at byte " +
                                      std::to_string(pos) + " exceeds the file length " + std::to_string(length));
    }
    if (chunk_length % 4 != 0) {
      throw Error(at(file, item), "length " + std::to_string(chunk_length) + " is not a multiple of 4");
    }
    if (index == 0) {
      if (type != 0x4E4F534Au) {
        throw Error(at(file, item), "first chunk is not JSON");
      }
      if (chunk_length == 0) {
        throw Error(at(file, item), "empty JSON chunk");
      }
      out.json = data + pos + 8;
      out.json_size = static_cast<size_t>(chunk_length);
    } else if (type == 0x004E4942u) {
      if (index != 1 || have_bin) {
        throw Error(at(file, item), "BIN chunk must be the second chunk");
      }
      have_bin = true;
    } else if (type == 0x4E4F534Au) {
      throw Error(at(file, item), "second JSON chunk");
    }  // other chunk types are skipped (glTF 2.0 section 4.4.3)
    pos += 8 + chunk_length;
    ++index;
  }
  return out;
}

// Bounds the nesting depth of the JSON text (tinygltf converts "extras" recursively).
void check_json_depth(const uint8_t* p, size_t n, const std::string& file) {
  int depth = 0;
  bool in_string = false;
  for (size_t i = 0; i < n; ++i) {
    const char c = static_cast<char>(p[i]);
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) {
        throw Error(at(file, "JSON"), "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels at byte " +
                                          std::to_string(i));
      }
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

// External URI policy (SPEC section 8). Filled before tinygltf runs; its file-system callbacks
// only open the files listed here.
struct UriPolicy {
  fs::path base_dir;             // canonical folder of the .gltf (empty: nothing external)
  std::set<std::string> allowed;  // canonical paths of referenced buffer files
  uint64_t bytes_read = 0;
};

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string percent_decode(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && hex_value(s[i + 1]) >= 0 && hex_value(s[i + 2]) >= 0) {
      out.push_back(static_cast<char>(hex_value(s[i + 1]) * 16 + hex_value(s[i + 2])));
      i += 2;
    } else {
      out.push_back(s[i]);
    }
  }
  return out;
}

// Checks one external URI and returns its canonical path (throws naming the item otherwise).
std::string resolve_uri(const std::string& uri, const UriPolicy& policy, const std::string& file,
                        const std::string& item) {
  const std::string decoded = percent_decode(uri);
  const std::string quoted = "uri \"" + (uri.size() > 80 ? uri.substr(0, 80) + "..." : uri) + "\"";
  if (decoded.empty()) {
    throw Error(at(file, item), "empty uri");
  }
  if (decoded.find('\0') != std::string::npos) {
    throw Error(at(file, item), quoted + " contains a NUL character");
  }
  const size_t colon = decoded.find(':');
  const size_t slash = decoded.find_first_of("/\\");
  if (colon != std::string::npos && (slash == std::string::npos || colon < slash)) {
    throw Error(at(file, item), quoted + " has a scheme or drive; only relative paths and data: URIs are allowed");
  }
  if (decoded[0] == '/' || decoded[0] == '\\') {
    throw Error(at(file, item), quoted + " is an absolute path; only paths inside the model's folder are allowed");
  }
  if (decoded.find('\\') != std::string::npos) {
    throw Error(at(file, item), quoted + " contains a backslash");
  }
  const fs::path rel = fs::path(decoded).lexically_normal();
  for (const auto& part : rel) {
    if (part == "..") {
      throw Error(at(file, item), quoted + " leaves the model's folder");
    }
  }
  if (policy.base_dir.empty()) {
    throw Error(at(file, item), quoted + " is external, but this input has no folder to resolve it in");
  }
  std::error_code ec;
  const fs::path full = fs::weakly_canonical(policy.base_dir / rel, ec);
  if (ec || !fs::exists(full, ec)) {
    throw Error(at(file, item), quoted + ": file not found next to the model");
  }
  const auto [end, _] = std::mismatch(policy.base_dir.begin(), policy.base_dir.end(), full.begin(), full.end());
  if (end != policy.base_dir.end()) {
    throw Error(at(file, item), quoted + " resolves outside the model's folder");
  }
  if (!fs::is_regular_file(full, ec)) {
    throw Error(at(file, item), quoted + " is not a regular file");
  }
  return full.string();
}

bool fs_file_exists(const std::string& path, void* user) {
  auto* policy = static_cast<UriPolicy*>(user);
  std::error_code ec;
  const fs::path full = fs::weakly_canonical(fs::path(path), ec);
  return !ec && policy->allowed.count(full.string()) != 0;
}

std::string fs_expand(const std::string& path, void*) { return path; }

bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  auto* policy = static_cast<UriPolicy*>(user);
  std::error_code ec;
  const fs::path full = fs::weakly_canonical(fs::path(path), ec);
  if (ec || policy->allowed.count(full.string()) == 0) {
    if (err) *err += "access refused";
    return false;
  }
  try {
    *out = detail::read_file(full, "", "");
  } catch (const Error& e) {
    if (err) *err += e.problem();
    return false;
  }
  policy->bytes_read += out->size();
  return true;
}

bool fs_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "writing is disabled";
  return false;
}

// Accepts every image and decodes nothing (vkskin needs no textures).
bool ignore_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                  void*) {
  return true;
}

int component_size(int component_type);

// Pre-scan of the JSON with nlohmann: checks the external buffer URIs before tinygltf opens any.
void scan_uris(const uint8_t* json, size_t n, UriPolicy& policy, const std::string& file) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(json, json + n);
  } catch (const nlohmann::json::exception& e) {
    throw Error(at(file, "JSON"), first_line(e.what()));
  }
  if (!doc.is_object()) {
    throw Error(at(file, "JSON"), "top level is not an object");
  }
  // Component types and types, so that the error names the accessor (tinygltf's does not).
  if (auto acc = doc.find("accessors"); acc != doc.end() && acc->is_array()) {
    for (size_t i = 0; i < acc->size(); ++i) {
      const auto& a = (*acc)[i];
      if (!a.is_object()) {
        throw Error(at(file, "accessor " + std::to_string(i)), "is not an object");
      }
      auto ct = a.find("componentType");
      const bool ct_ok = ct == a.end() || (ct->is_number_integer() && ct->get<int64_t>() >= 0 &&
                                           ct->get<int64_t>() <= 0xffff && component_size(int(ct->get<int64_t>())) != 0);
      if (!ct_ok) {
        throw Error(at(file, "accessor " + std::to_string(i)), "bad component type " + ct->dump());
      }
      auto ty = a.find("type");
      static const std::set<std::string> types{"SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4"};
      if (ty != a.end() && (!ty->is_string() || types.count(ty->get<std::string>()) == 0)) {
        throw Error(at(file, "accessor " + std::to_string(i)), "bad type " + ty->dump().substr(0, 40));
      }
    }
  }
  auto it = doc.find("buffers");
  if (it == doc.end()) {
    return;
  }
  if (!it->is_array()) {
    throw Error(at(file, "buffers"), "is not an array");
  }
  for (size_t i = 0; i < it->size(); ++i) {
    const auto& b = (*it)[i];
    const std::string item = "buffer " + std::to_string(i);
    if (!b.is_object()) {
      throw Error(at(file, item), "is not an object");
    }
    auto u = b.find("uri");
    if (u == b.end()) {
      continue;
    }
    if (!u->is_string()) {
      throw Error(at(file, item), "uri is not a string");
    }
    const std::string uri = u->get<std::string>();
    if (uri.rfind("data:", 0) == 0) {
      continue;
    }
    policy.allowed.insert(resolve_uri(uri, policy, file, item));
  }
}

// ---------------------------------------------------------------------------------------------
// Accessors

int component_size(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    default:
      return 0;
  }
}

const char* component_name(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
    case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
    case TINYGLTF_COMPONENT_TYPE_INT: return "INT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT";
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT";
    default: return nullptr;
  }
}

std::string component_text(int component_type) {
  const char* n = component_name(component_type);
  return n ? std::string(n) : "component type " + std::to_string(component_type);
}

int type_components(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT2: return 4;
    case TINYGLTF_TYPE_MAT3: return 9;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}

const char* type_name(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    case TINYGLTF_TYPE_MAT2: return "MAT2";
    case TINYGLTF_TYPE_MAT3: return "MAT3";
    case TINYGLTF_TYPE_MAT4: return "MAT4";
    default: return "unknown type";
  }
}

double read_component(const uint8_t* p, int component_type, bool normalized) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::max(double(v) / 127.0, -1.0) : double(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      uint8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? double(v) / 255.0 : double(v);
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(double(v) / 32767.0, -1.0) : double(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? double(v) / 65535.0 : double(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return normalized ? double(v) / 4294967295.0 : double(v);
    }
    default: {
      float v;
      std::memcpy(&v, p, 4);
      return double(v);
    }
  }
}

// Which types / component types a use accepts.
struct AccessorRule {
  std::vector<int> types;
  bool allow_float = true;
  std::vector<int> normalized_ints;  // integer component types accepted with normalized: true
  std::vector<int> raw_ints;         // integer component types accepted with normalized: false
};

struct AccessorData {
  size_t count = 0;
  int components = 0;
  std::vector<double> values;  // count * components, dequantized
  double at(size_t element, int c) const { return values[element * size_t(components) + size_t(c)]; }
};

class Importer {
 public:
  Importer(const tinygltf::Model& model, std::string file, uint64_t total_bytes)
      : m_(model), file_(std::move(file)), total_bytes_(total_bytes) {}

  Asset run();

 private:
  [[noreturn]] void fail(const std::string& item, const std::string& problem) const {
    throw Error(at(file_, item), problem);
  }
  void warn(const std::string& item, const std::string& problem) {
    asset_.warnings.push_back(at(file_, item) + ": " + problem);
  }

  // Byte range [offset, offset + length) of bufferView `view`, checked against its buffer.
  const tinygltf::BufferView& view_checked(int view, const std::string& item) const;
  AccessorData read_accessor(int index, const std::string& use, const AccessorRule& rule) const;
  void read_elements(const std::string& item, int view_index, size_t byte_offset, size_t count, int component_type,
                     int components, bool normalized, double* out) const;

  void build_nodes();
  Transform node_rest(int index, const tinygltf::Node& node);
  void build_meshes();
  void build_primitive(int node_index, int mesh_index, int prim_index, int skin_index);
  void build_clips();
  Clip build_clip(int index);

  const tinygltf::Model& m_;
  std::string file_;
  uint64_t total_bytes_;
  uint64_t skinned_slots_ = 0;
  Asset asset_;
  std::vector<std::vector<int32_t>> skin_nodes_;      // per skin: joint node indices
  std::vector<std::vector<glm::mat4>> skin_inverse_;  // per skin
};

const tinygltf::BufferView& Importer::view_checked(int view, const std::string& item) const {
  if (view < 0 || size_t(view) >= m_.bufferViews.size()) {
    fail(item, "bufferView " + std::to_string(view) + " does not exist (the file has " +
                   std::to_string(m_.bufferViews.size()) + ")");
  }
  const tinygltf::BufferView& bv = m_.bufferViews[size_t(view)];
  const std::string vitem = "bufferView " + std::to_string(view);
  if (bv.buffer < 0 || size_t(bv.buffer) >= m_.buffers.size()) {
    fail(vitem, "buffer " + std::to_string(bv.buffer) + " does not exist (the file has " +
                    std::to_string(m_.buffers.size()) + ")");
  }
  const size_t buffer_size = m_.buffers[size_t(bv.buffer)].data.size();
  if (bv.byteOffset > buffer_size || bv.byteLength > buffer_size - bv.byteOffset) {
    fail(vitem, "byte range " + std::to_string(bv.byteOffset) + ".." + std::to_string(bv.byteOffset) + "+" +
                    std::to_string(bv.byteLength) + " exceeds buffer " + std::to_string(bv.buffer) + " (" +
                    std::to_string(buffer_size) + " bytes)");
  }
  if (bv.byteStride != 0 && (bv.byteStride < 4 || bv.byteStride > 252 || bv.byteStride % 4 != 0)) {
    fail(vitem, "byteStride " + std::to_string(bv.byteStride) + " is not a multiple of 4 in 4..252");
  }
  return bv;
}

void Importer::read_elements(const std::string& item, int view_index, size_t byte_offset, size_t count,
                             int component_type, int components, bool normalized, double* out) const {
  const tinygltf::BufferView& bv = view_checked(view_index, item);
  const size_t csize = size_t(component_size(component_type));
  const size_t elem = csize * size_t(components);
  const size_t stride = bv.byteStride != 0 ? bv.byteStride : elem;
  if (stride < elem) {
    fail(item, "bufferView " + std::to_string(view_index) + " byteStride " + std::to_string(stride) +
                   " is smaller than one element (" + std::to_string(elem) + " bytes)");
  }
  // Last byte needed: byte_offset + (count - 1) * stride + elem, computed without overflow.
  const uint64_t need = uint64_t(byte_offset) + uint64_t(count - 1) * uint64_t(stride) + uint64_t(elem);
  if (count > (uint64_t(1) << 40) / std::max<size_t>(stride, 1) || need > bv.byteLength) {
    fail(item, "byte range " + std::to_string(byte_offset) + ".." + std::to_string(need) + " exceeds bufferView " +
                   std::to_string(view_index) + " (" + std::to_string(bv.byteLength) + " bytes)");
  }
  const uint8_t* base = m_.buffers[size_t(bv.buffer)].data.data() + bv.byteOffset + byte_offset;
  for (size_t e = 0; e < count; ++e) {
    const uint8_t* p = base + e * stride;
    for (int c = 0; c < components; ++c) {
      out[e * size_t(components) + size_t(c)] = read_component(p + size_t(c) * csize, component_type, normalized);
    }
  }
}

AccessorData Importer::read_accessor(int index, const std::string& use, const AccessorRule& rule) const {
  const std::string item = "accessor " + std::to_string(index);
  if (index < 0 || size_t(index) >= m_.accessors.size()) {
    fail(use, "accessor " + std::to_string(index) + " does not exist (the file has " +
                  std::to_string(m_.accessors.size()) + ")");
  }
  const tinygltf::Accessor& a = m_.accessors[size_t(index)];
  const int components = type_components(a.type);
  if (components == 0) {
    fail(item, "unknown accessor type " + std::to_string(a.type));
  }
  if (std::find(rule.types.begin(), rule.types.end(), a.type) == rule.types.end()) {
    std::string expected;
    for (int t : rule.types) expected += (expected.empty() ? "" : " or ") + std::string(type_name(t));
    fail(item, std::string("type ") + type_name(a.type) + " is not valid for " + use + " (expected " + expected + ")");
  }
  if (component_size(a.componentType) == 0) {
    fail(item, "bad component type " + std::to_string(a.componentType));
  }
  const bool is_float = a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT;
  bool ok = false;
  if (is_float) {
    ok = rule.allow_float;
  } else if (a.normalized) {
    ok = std::find(rule.normalized_ints.begin(), rule.normalized_ints.end(), a.componentType) !=
         rule.normalized_ints.end();
  } else {
    ok = std::find(rule.raw_ints.begin(), rule.raw_ints.end(), a.componentType) != rule.raw_ints.end();
  }
  if (!ok) {
    fail(item, "component type " + component_text(a.componentType) + (a.normalized ? " (normalized)" : "") +
                   " is not valid for " + use);
  }
  if ((a.type == TINYGLTF_TYPE_MAT2 || a.type == TINYGLTF_TYPE_MAT3) && !is_float) {
    fail(item, "matrix accessors with integer components are not supported");
  }
  if (a.count == 0) {
    fail(item, "count is 0");
  }
  // Bound allocations by the real size of the file and its buffers.
  if (a.count > total_bytes_) {
    fail(item, "count " + std::to_string(a.count) + " exceeds what the file's " + std::to_string(total_bytes_) +
                   " bytes can hold");
  }
  AccessorData out;
  out.count = a.count;
  out.components = components;
  out.values.assign(a.count * size_t(components), 0.0);
  if (a.bufferView >= 0) {
    read_elements(item, a.bufferView, a.byteOffset, a.count, a.componentType, components, a.normalized,
                  out.values.data());
  } else {
    if (a.byteOffset != 0) {
      fail(item, "byteOffset without a bufferView");
    }
    // Zero-filled accessor: bound its size by the file's (4 bytes per component).
    if (uint64_t(a.count) * uint64_t(components) > total_bytes_ / 4 + 1024) {
      fail(item, "count " + std::to_string(a.count) + " without a bufferView is more than the file's " +
                     std::to_string(total_bytes_) + " bytes can justify");
    }
  }
  if (a.sparse.isSparse) {
    const std::string sitem = item + " sparse";
    if (a.sparse.count <= 0 || size_t(a.sparse.count) > a.count) {
      fail(sitem, "count " + std::to_string(a.sparse.count) + " is not in 1.." + std::to_string(a.count));
    }
    const int ict = a.sparse.indices.componentType;
    if (ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
      fail(sitem, "indices component type " + component_text(ict) + " is not an unsigned integer type");
    }
    if (a.sparse.indices.byteOffset < 0 || a.sparse.values.byteOffset < 0) {
      fail(sitem, "negative byteOffset");
    }
    const size_t n = size_t(a.sparse.count);
    std::vector<double> idx(n);
    std::vector<double> vals(n * size_t(components));
    read_elements(sitem + " indices", a.sparse.indices.bufferView, size_t(a.sparse.indices.byteOffset), n, ict, 1,
                  false, idx.data());
    read_elements(sitem + " values", a.sparse.values.bufferView, size_t(a.sparse.values.byteOffset), n,
                  a.componentType, components, a.normalized, vals.data());
    for (size_t k = 0; k < n; ++k) {
      if (idx[k] >= double(a.count) || (k > 0 && idx[k] <= idx[k - 1])) {
        fail(sitem, "index " + num(idx[k]) + " at " + std::to_string(k) +
                        " is out of range or not strictly increasing");
      }
      const size_t e = size_t(idx[k]);
      for (int c = 0; c < components; ++c) {
        out.values[e * size_t(components) + size_t(c)] = vals[k * size_t(components) + size_t(c)];
      }
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Nodes

bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

Transform Importer::node_rest(int index, const tinygltf::Node& node) {
  const std::string item = "node " + std::to_string(index);
  Transform t;
  if (!node.matrix.empty()) {
    if (node.matrix.size() != 16) {
      fail(item, "matrix has " + std::to_string(node.matrix.size()) + " numbers (expected 16)");
    }
    if (!all_finite(node.matrix)) {
      fail(item, "matrix is not finite");
    }
    if (!node.translation.empty() || !node.rotation.empty() || !node.scale.empty()) {
      fail(item, "has both matrix and translation/rotation/scale");
    }
    glm::dmat4 mat;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) mat[c][r] = node.matrix[size_t(c * 4 + r)];
    const TrsDecomposition<double> trs = decompose_trs(mat, 1e-6);
    if (trs.projective) fail(item, "matrix is not affine (last row is not 0 0 0 1)");
    if (trs.scale.x == 0.0 || trs.scale.y == 0.0 || trs.scale.z == 0.0) {
      warn(item, "matrix is singular; the zero-scale axis is rebuilt orthogonally");
    }
    // glTF requires decomposable node matrices; say so when one is not (its shear is dropped).
    if (trs.shear > 1e-4) {
      warn(item, "matrix has shear that translation/rotation/scale cannot represent (column cosine " +
                     num(trs.shear) + ")");
    }
    t.translation = glm::vec3(trs.translation);
    t.rotation = glm::quat(trs.rotation);
    t.scale = glm::vec3(trs.scale);
    return t;
  }
  if (!node.translation.empty()) {
    if (node.translation.size() != 3 || !all_finite(node.translation)) {
      fail(item, "translation is not 3 finite numbers");
    }
    t.translation = glm::vec3(glm::dvec3(node.translation[0], node.translation[1], node.translation[2]));
  }
  if (!node.rotation.empty()) {
    if (node.rotation.size() != 4 || !all_finite(node.rotation)) {
      fail(item, "rotation is not 4 finite numbers");
    }
    glm::dquat q = quat_from_xyzw(node.rotation[0], node.rotation[1], node.rotation[2], node.rotation[3]);
    const double len = glm::length(q);
    if (!(len > 1e-6)) {
      fail(item, "rotation is a zero quaternion");
    }
    t.rotation = glm::quat(q / len);
  }
  if (!node.scale.empty()) {
    if (node.scale.size() != 3 || !all_finite(node.scale)) {
      fail(item, "scale is not 3 finite numbers");
    }
    t.scale = glm::vec3(glm::dvec3(node.scale[0], node.scale[1], node.scale[2]));
  }
  return t;
}

void Importer::build_nodes() {
  const size_t n = m_.nodes.size();
  if (n > size_t(std::numeric_limits<int32_t>::max())) {
    fail("nodes", "too many nodes");
  }
  Skeleton& sk = asset_.skeleton;
  sk.names.resize(n);
  sk.parents.assign(n, -1);
  sk.rest.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const tinygltf::Node& node = m_.nodes[i];
    sk.names[i] = node.name;
    sk.rest[i] = node_rest(int(i), node);
    for (int child : node.children) {
      const std::string item = "node " + std::to_string(i);
      if (child < 0 || size_t(child) >= n) {
        fail(item, "child " + std::to_string(child) + " does not exist (the file has " + std::to_string(n) + " nodes)");
      }
      if (size_t(child) == i) {
        fail(item, "cyclic node graph: node is its own child");
      }
      if (sk.parents[size_t(child)] != -1) {
        fail("node " + std::to_string(child), "has two parents (nodes " + std::to_string(sk.parents[size_t(child)]) +
                                                  " and " + std::to_string(i) + ")");
      }
      sk.parents[size_t(child)] = int32_t(i);
    }
  }
  // Cycles: with one parent per node, a walk up that takes more than n steps loops forever.
  std::vector<uint8_t> state(n, 0);  // 0 unknown, 1 on the current walk, 2 reaches a root
  for (size_t i = 0; i < n; ++i) {
    size_t j = i;
    std::vector<size_t> walk;
    while (state[j] == 0) {
      state[j] = 1;
      walk.push_back(j);
      if (sk.parents[j] < 0) break;
      j = size_t(sk.parents[j]);
    }
    if (state[j] == 1 && sk.parents[j] >= 0) {
      fail("node " + std::to_string(j), "cyclic node graph (node is its own ancestor)");
    }
    for (size_t w : walk) state[w] = 2;
  }
}

// ---------------------------------------------------------------------------------------------
// Skins and meshes

void Importer::build_meshes() {
  const int32_t n = int32_t(m_.nodes.size());
  skin_nodes_.resize(m_.skins.size());
  skin_inverse_.resize(m_.skins.size());
  for (size_t s = 0; s < m_.skins.size(); ++s) {
    const tinygltf::Skin& skin = m_.skins[s];
    const std::string item = "skin " + std::to_string(s);
    if (skin.joints.empty()) {
      fail(item, "has no joints");
    }
    std::set<int> seen;
    for (size_t k = 0; k < skin.joints.size(); ++k) {
      const int j = skin.joints[k];
      if (j < 0 || j >= n) {
        fail(item, "joint " + std::to_string(k) + " is node " + std::to_string(j) + ", which does not exist (the file has " +
                       std::to_string(n) + " nodes)");
      }
      if (!seen.insert(j).second) {
        fail(item, "node " + std::to_string(j) + " is listed twice as a joint");
      }
      skin_nodes_[s].push_back(j);
    }
    if (skin.skeleton >= n) {
      fail(item, "skeleton node " + std::to_string(skin.skeleton) + " does not exist");
    }
    skin_inverse_[s].assign(skin.joints.size(), glm::mat4(1.0f));
    if (skin.inverseBindMatrices >= 0) {
      AccessorRule rule{{TINYGLTF_TYPE_MAT4}, true, {}, {}};
      const AccessorData d = read_accessor(skin.inverseBindMatrices, item + " inverseBindMatrices", rule);
      if (d.count != skin.joints.size()) {
        fail(item, "inverseBindMatrices accessor " + std::to_string(skin.inverseBindMatrices) + " has " +
                       std::to_string(d.count) + " matrices for " + std::to_string(skin.joints.size()) + " joints");
      }
      for (size_t k = 0; k < d.count; ++k) {
        glm::mat4& mat = skin_inverse_[s][k];
        for (int c = 0; c < 4; ++c)
          for (int r = 0; r < 4; ++r) {
            const double v = d.at(k, c * 4 + r);
            if (!std::isfinite(v)) {
              fail(item, "inverse bind matrix " + std::to_string(k) + " is not finite");
            }
            mat[c][r] = float(v);
          }
      }
    }
  }
  for (size_t i = 0; i < m_.nodes.size(); ++i) {
    const tinygltf::Node& node = m_.nodes[i];
    const std::string item = "node " + std::to_string(i);
    if (node.mesh >= 0 && size_t(node.mesh) >= m_.meshes.size()) {
      fail(item, "mesh " + std::to_string(node.mesh) + " does not exist (the file has " +
                     std::to_string(m_.meshes.size()) + ")");
    }
    if (node.skin >= 0 && size_t(node.skin) >= m_.skins.size()) {
      fail(item, "skin " + std::to_string(node.skin) + " does not exist (the file has " +
                     std::to_string(m_.skins.size()) + ")");
    }
    if (node.mesh < 0 || node.skin < 0) {
      continue;
    }
    const tinygltf::Mesh& mesh = m_.meshes[size_t(node.mesh)];
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      build_primitive(int(i), node.mesh, int(p), node.skin);
    }
  }
}

void Importer::build_primitive(int node_index, int mesh_index, int prim_index, int skin_index) {
  const tinygltf::Primitive& prim = m_.meshes[size_t(mesh_index)].primitives[size_t(prim_index)];
  const std::string item = "mesh " + std::to_string(mesh_index) + " primitive " + std::to_string(prim_index);
  const std::string where = item + " (node " + std::to_string(node_index) + ")";
  auto attr = [&](const std::string& name) {
    auto it = prim.attributes.find(name);
    return it == prim.attributes.end() ? -1 : it->second;
  };
  SkinnedMesh mesh;
  mesh.name = m_.meshes[size_t(mesh_index)].name;
  const int pos = attr("POSITION");
  if (pos < 0) {
    fail(item, "has no POSITION attribute");
  }
  const AccessorRule vec3_float{{TINYGLTF_TYPE_VEC3}, true, {}, {}};
  const AccessorData positions = read_accessor(pos, item + " POSITION", vec3_float);
  const size_t count = positions.count;
  auto check_count = [&](const AccessorData& d, const std::string& name, int acc) {
    if (d.count != count) {
      fail(item, name + " accessor " + std::to_string(acc) + " has " + std::to_string(d.count) +
                     " elements, POSITION has " + std::to_string(count));
    }
  };
  mesh.positions.resize(count);
  for (size_t v = 0; v < count; ++v) mesh.positions[v] = glm::vec3(positions.at(v, 0), positions.at(v, 1), positions.at(v, 2));
  if (const int nrm = attr("NORMAL"); nrm >= 0) {
    const AccessorData d = read_accessor(nrm, item + " NORMAL", vec3_float);
    check_count(d, "NORMAL", nrm);
    mesh.normals.resize(count);
    for (size_t v = 0; v < count; ++v) mesh.normals[v] = glm::vec3(d.at(v, 0), d.at(v, 1), d.at(v, 2));
  }
  if (const int tan = attr("TANGENT"); tan >= 0) {
    const AccessorData d = read_accessor(tan, item + " TANGENT", {{TINYGLTF_TYPE_VEC4}, true, {}, {}});
    check_count(d, "TANGENT", tan);
    mesh.tangents.resize(count);
    for (size_t v = 0; v < count; ++v) mesh.tangents[v] = glm::vec4(d.at(v, 0), d.at(v, 1), d.at(v, 2), d.at(v, 3));
  }
  // Every JOINTS_n / WEIGHTS_n set, n = 0, 1, ... without gaps.
  size_t sets = 0;
  while (attr("JOINTS_" + std::to_string(sets)) >= 0 || attr("WEIGHTS_" + std::to_string(sets)) >= 0) {
    const std::string js = "JOINTS_" + std::to_string(sets);
    const std::string ws = "WEIGHTS_" + std::to_string(sets);
    if (attr(js) < 0 || attr(ws) < 0) {
      fail(item, "has " + (attr(js) < 0 ? ws : js) + " without " + (attr(js) < 0 ? js : ws));
    }
    ++sets;
  }
  for (const auto& [name, acc] : prim.attributes) {
    for (const char* prefix : {"JOINTS_", "WEIGHTS_"}) {
      if (name.rfind(prefix, 0) == 0) {
        const std::string rest = name.substr(std::strlen(prefix));
        char* end = nullptr;
        const unsigned long k = std::strtoul(rest.c_str(), &end, 10);
        if (rest.empty() || *end != '\0' || k >= sets) {
          fail(item, "attribute " + name + " does not follow JOINTS_0.." + std::to_string(sets == 0 ? 0 : sets - 1) +
                         " without gaps");
        }
      }
    }
    (void)acc;
  }
  if (sets == 0) {
    fail(item, "is skinned by skin " + std::to_string(skin_index) + " but has no JOINTS_0/WEIGHTS_0");
  }
  if (!prim.targets.empty()) {
    warn(item, "morph targets are unsupported; the mesh is skinned without them");
  }
  const size_t slots = 4 * sets;
  if (slots > 4096) {
    fail(item, "too many influence sets");
  }
  skinned_slots_ += uint64_t(count) * (slots + 8);
  if (skinned_slots_ > kMaxSkinnedSlots) {
    fail(where, "skinned primitives exceed the limit of " + std::to_string(kMaxSkinnedSlots) +
                    " vertex influence slots in all");
  }
  mesh.influences_per_vertex = uint32_t(slots);
  mesh.joint_indices.assign(count * slots, 0);
  mesh.weights.assign(count * slots, 0.0f);
  const size_t skin_joint_count = skin_nodes_[size_t(skin_index)].size();
  const AccessorRule joints_rule{{TINYGLTF_TYPE_VEC4}, false, {}, {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT}};
  const AccessorRule weights_rule{{TINYGLTF_TYPE_VEC4}, true, {TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT}, {}};
  for (size_t s = 0; s < sets; ++s) {
    const std::string js = "JOINTS_" + std::to_string(s);
    const std::string ws = "WEIGHTS_" + std::to_string(s);
    const AccessorData j = read_accessor(attr(js), item + " " + js, joints_rule);
    const AccessorData w = read_accessor(attr(ws), item + " " + ws, weights_rule);
    check_count(j, js, attr(js));
    check_count(w, ws, attr(ws));
    for (size_t v = 0; v < count; ++v) {
      for (int c = 0; c < 4; ++c) {
        const double joint = j.at(v, c);
        const double weight = w.at(v, c);
        if (!std::isfinite(weight) || weight < 0.0) {
          fail(item, ws + " vertex " + std::to_string(v) + " has weight " + num(weight) + " (must be finite and >= 0)");
        }
        if (joint >= double(skin_joint_count)) {
          fail(item, js + " vertex " + std::to_string(v) + " joint index " + num(joint) + " is out of range (skin " +
                         std::to_string(skin_index) + " has " + std::to_string(skin_joint_count) + " joints)");
        }
        mesh.joint_indices[v * slots + s * 4 + size_t(c)] = uint32_t(joint);
        mesh.weights[v * slots + s * 4 + size_t(c)] = float(weight);
      }
    }
  }
  for (size_t v = 0; v < count; ++v) {
    double sum = 0.0;
    for (size_t k = 0; k < slots; ++k) sum += mesh.weights[v * slots + k];
    if (!(sum > 0.0)) {
      fail(item, "vertex " + std::to_string(v) + " has no positive weight");
    }
  }
  mesh.skin_joints = skin_nodes_[size_t(skin_index)];  // node indices for now; remapped later
  mesh.inverse_bind = skin_inverse_[size_t(skin_index)];
  SkinnedPrimitive sp;
  sp.node = node_index;
  sp.mesh = mesh_index;
  sp.primitive = prim_index;
  sp.skin = skin_index;
  sp.mesh_index = asset_.meshes.size();
  asset_.meshes.push_back(std::move(mesh));
  asset_.primitives.push_back(sp);
}

// ---------------------------------------------------------------------------------------------
// Animations

Clip Importer::build_clip(int index) {
  const tinygltf::Animation& anim = m_.animations[size_t(index)];
  const std::string aitem = "animation " + std::to_string(index);
  Clip clip;
  clip.name = anim.name;
  clip.joints.resize(m_.nodes.size());
  std::set<std::pair<int, std::string>> targeted;
  const AccessorRule times_rule{{TINYGLTF_TYPE_SCALAR}, true, {}, {}};
  const std::vector<int> all_ints{TINYGLTF_COMPONENT_TYPE_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                                  TINYGLTF_COMPONENT_TYPE_SHORT, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT};
  const AccessorRule vec3_rule{{TINYGLTF_TYPE_VEC3}, true, all_ints, all_ints};
  const AccessorRule rot_rule{{TINYGLTF_TYPE_VEC4}, true, all_ints, {}};
  for (size_t c = 0; c < anim.channels.size(); ++c) {
    const tinygltf::AnimationChannel& ch = anim.channels[c];
    const std::string item = aitem + " channel " + std::to_string(c);
    if (ch.target_node < 0 || size_t(ch.target_node) >= m_.nodes.size()) {
      if (ch.target_node < 0) {
        warn(item, "has no target node; ignored");
        continue;
      }
      fail(item, "target node " + std::to_string(ch.target_node) + " does not exist (the file has " +
                     std::to_string(m_.nodes.size()) + " nodes)");
    }
    if (ch.sampler < 0 || size_t(ch.sampler) >= anim.samplers.size()) {
      fail(item, "sampler " + std::to_string(ch.sampler) + " does not exist (the animation has " +
                     std::to_string(anim.samplers.size()) + ")");
    }
    const std::string& path = ch.target_path;
    if (path == "weights") {
      warn(item, "morph-target weights channel (node " + std::to_string(ch.target_node) + ") is unsupported; ignored");
      continue;
    }
    if (path != "translation" && path != "rotation" && path != "scale") {
      if (path.empty()) {
        fail(item, "has no target path");
      }
      warn(item, "unknown target path \"" + path + "\"; ignored");
      continue;
    }
    if (!targeted.insert({ch.target_node, path}).second) {
      warn(item, "node " + std::to_string(ch.target_node) + " " + path + " is animated twice; the later channel wins");
    }
    const tinygltf::AnimationSampler& smp = anim.samplers[size_t(ch.sampler)];
    const std::string sitem = aitem + " sampler " + std::to_string(ch.sampler);
    Interpolation interp;
    if (smp.interpolation == "LINEAR" || smp.interpolation.empty()) {
      interp = Interpolation::Linear;
    } else if (smp.interpolation == "STEP") {
      interp = Interpolation::Step;
    } else if (smp.interpolation == "CUBICSPLINE") {
      interp = Interpolation::CubicSpline;
    } else {
      fail(sitem, "unknown interpolation \"" + smp.interpolation + "\"");
    }
    const AccessorData in = read_accessor(smp.input, sitem + " input", times_rule);
    std::vector<float> times(in.count);
    for (size_t k = 0; k < in.count; ++k) {
      const double t = in.values[k];
      if (!std::isfinite(t)) {
        fail(sitem, "input accessor " + std::to_string(smp.input) + " key " + std::to_string(k) + " time is " + num(t));
      }
      if (k > 0 && !(t > in.values[k - 1])) {
        fail(sitem, "input accessor " + std::to_string(smp.input) + " key " + std::to_string(k) + " time " + num(t) +
                        (t == in.values[k - 1] ? " repeats" : " decreases from") + " the previous key time " +
                        num(in.values[k - 1]) + " (times must strictly increase)");
      }
      times[k] = float(t);
    }
    for (size_t k = 1; k < times.size(); ++k) {
      if (!(times[k] > times[k - 1])) {
        fail(sitem, "input accessor " + std::to_string(smp.input) + " key " + std::to_string(k) +
                        " time is not distinct from the previous one in single precision");
      }
    }
    const size_t per_key = interp == Interpolation::CubicSpline ? 3 : 1;
    const AccessorData out = read_accessor(smp.output, sitem + " output (" + path + ")", path == "rotation" ? rot_rule : vec3_rule);
    if (out.count != in.count * per_key) {
      fail(sitem, "output accessor " + std::to_string(smp.output) + " has " + std::to_string(out.count) +
                      " elements for " + std::to_string(in.count) + " keys" +
                      (per_key == 3 ? " (CUBICSPLINE needs 3 per key)" : ""));
    }
    for (size_t k = 0; k < out.values.size(); ++k) {
      if (!std::isfinite(out.values[k])) {
        fail(sitem, "output accessor " + std::to_string(smp.output) + " element " +
                        std::to_string(k / size_t(out.components)) + " is " + num(out.values[k]));
      }
    }
    JointTracks& jt = clip.joints[size_t(ch.target_node)];
    if (path == "rotation") {
      Track<glm::quat> track;
      track.times = times;
      track.interpolation = interp;
      track.values.resize(out.count);
      for (size_t e = 0; e < out.count; ++e) {
        glm::dquat q = quat_from_xyzw(out.at(e, 0), out.at(e, 1), out.at(e, 2), out.at(e, 3));
        const bool is_value = per_key == 1 || e % 3 == 1;
        if (is_value) {
          const double len = glm::length(q);
          if (!(len > 1e-6)) {
            fail(sitem, "output accessor " + std::to_string(smp.output) + " key " + std::to_string(e / per_key) +
                            " is a zero quaternion");
          }
          q /= len;
        }
        track.values[e] = glm::quat(q);
      }
      jt.rotation = std::move(track);
    } else {
      Track<glm::vec3> track;
      track.times = times;
      track.interpolation = interp;
      track.values.resize(out.count);
      for (size_t e = 0; e < out.count; ++e) {
        track.values[e] = glm::vec3(out.at(e, 0), out.at(e, 1), out.at(e, 2));
      }
      (path == "translation" ? jt.translation : jt.scale) = std::move(track);
    }
  }
  return clip;
}

void Importer::build_clips() {
  // Each clip holds one JointTracks per node: bound animations x nodes (a small file could ask for
  // millions of empty animations over thousands of nodes).
  if (uint64_t(m_.animations.size()) * uint64_t(m_.nodes.size()) > kMaxClipJoints) {
    fail("animations", std::to_string(m_.animations.size()) + " animations x " + std::to_string(m_.nodes.size()) +
                           " nodes exceed the limit of " + std::to_string(kMaxClipJoints) + " animated node slots");
  }
  for (size_t a = 0; a < m_.animations.size(); ++a) {
    asset_.clips.push_back(build_clip(int(a)));
  }
}

Asset Importer::run() {
  asset_.file_name = file_;
  asset_.format = SourceFormat::Gltf;
  for (const std::string& ext : m_.extensionsRequired) {
    if (ext == "KHR_draco_mesh_compression" || ext == "EXT_meshopt_compression") {
      fail("extensionsRequired", ext + " (compressed geometry) is not supported");
    }
    if (ext != "KHR_mesh_quantization" && ext.rfind("KHR_materials_", 0) != 0 && ext.rfind("KHR_texture_", 0) != 0) {
      warn("extensionsRequired", ext + " is not supported; loading without it");
    }
  }
  build_nodes();
  build_meshes();
  build_clips();

  // Validate with the model layer, remap to its parent-first order.
  try {
    asset_.joint_of_node = validate_skeleton(asset_.skeleton);
  } catch (const Error& e) {
    detail::rethrow_with_file(e, file_, "node graph");
  }
  for (size_t c = 0; c < asset_.clips.size(); ++c) {
    try {
      remap_clip(asset_.clips[c], asset_.joint_of_node);
      validate_clip(asset_.clips[c], asset_.skeleton);
    } catch (const Error& e) {
      detail::rethrow_with_file(e, file_, "animation " + std::to_string(c));
    }
  }
  for (size_t i = 0; i < asset_.meshes.size(); ++i) {
    const SkinnedPrimitive& sp = asset_.primitives[i];
    const std::string item = "mesh " + std::to_string(sp.mesh) + " primitive " + std::to_string(sp.primitive);
    try {
      remap_mesh(asset_.meshes[i], asset_.joint_of_node);
      const MeshValidation v = validate_mesh(asset_.meshes[i], asset_.skeleton.joint_count());
      if (v.renormalized_vertices > 0) {
        warn(item + " (node " + std::to_string(sp.node) + ")",
             std::to_string(v.renormalized_vertices) + " vertices have weights that do not sum to 1; renormalized");
      }
    } catch (const Error& e) {
      detail::rethrow_with_file(e, file_, item);
    }
  }
  return std::move(asset_);
}

// Buffer sizes: every range check below uses buffer.data.size(), the bytes actually loaded.
Asset parse(const uint8_t* data, size_t size, const std::string& file, const fs::path& base_dir, bool binary) {
  if (size > detail::kMaxFileBytes) {
    throw Error(at(file, "file"), "too large");
  }
  UriPolicy policy;
  if (!base_dir.empty()) {
    std::error_code ec;
    policy.base_dir = fs::weakly_canonical(base_dir, ec);
    if (ec) policy.base_dir.clear();
  }
  const uint8_t* json = data;
  size_t json_size = size;
  size_t container_size = size;
  if (binary) {
    const GlbChunks chunks = check_glb(data, size, file);
    json = chunks.json;
    json_size = chunks.json_size;
    container_size = chunks.length;
  } else {
    if (size >= 4 && std::memcmp(data, "glTF", 4) == 0) {
      throw Error(at(file, "JSON"), "file is a binary glTF (GLB) but has the .gltf extension");
    }
  }
  check_json_depth(json, json_size, file);
  scan_uris(json, json_size, policy, file);

  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&ignore_image, nullptr);
  tinygltf::FsCallbacks callbacks{&fs_file_exists, &fs_expand, &fs_read, &fs_write, &policy};
  loader.SetFsCallbacks(callbacks);
  tinygltf::Model model;
  std::string err;
  std::string warn;
  const std::string base = policy.base_dir.empty() ? std::string("/nonexistent-vkskin-base") : policy.base_dir.string();
  bool ok = false;
  try {
    if (binary) {
      ok = loader.LoadBinaryFromMemory(&model, &err, &warn, data, static_cast<unsigned int>(container_size), base);
    } else {
      ok = loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(data),
                                      static_cast<unsigned int>(size), base);
    }
  } catch (const std::exception& e) {
    throw Error(at(file, "JSON"), first_line(e.what()));
  }
  if (!ok) {
    std::string msg = first_line(err);
    if (msg.empty()) msg = "tinygltf could not parse the file";
    throw Error(at(file, "JSON"), msg);
  }
  uint64_t total = uint64_t(size);
  for (const auto& b : model.buffers) total += b.data.size();
  Importer importer(model, file, total);
  Asset asset = importer.run();
  return asset;
}

}  // namespace

Asset load_gltf_memory(const uint8_t* data, size_t size, const std::string& file_name, const fs::path& base_dir,
                       bool binary) {
  return parse(data, size, file_name, base_dir, binary);
}

Asset load_gltf(const fs::path& path) {
  const std::string file = path.filename().string();
  const std::vector<uint8_t> bytes = detail::read_file(path, file);
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  bool binary = ext == ".glb";
  if (ext != ".glb" && ext != ".gltf") {
    binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  }
  fs::path dir = path.parent_path();
  if (dir.empty()) dir = ".";
  return parse(bytes.data(), bytes.size(), file, dir, binary);
}

}  // namespace vkskin::io
