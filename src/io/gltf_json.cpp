// SPDX-License-Identifier: MIT
// Strict JSON layer of the glTF importer. nlohmann parses with a callback that
//  - keeps only the properties the importer uses (a small schema below): extras, unknown
//    properties and unused extensions are dropped as they are read, so they cost no memory;
//  - converts each element of the top-level arrays (nodes, accessors, ...) into a lean struct
//    at its object_end and discards its DOM (a DOM of 10^6 nodes alone is ~100 MB);
//  - bounds the nesting depth and refuses duplicate keys.
// The element converters (strict types) are in gltf_convert.cpp.
#include "io/detail.hpp"
#include "io/gltf_convert.hpp"
#include "io/gltf_doc.hpp"
#include "vkskin/io/strict_json.hpp"
#include "vkskin/model/text.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <sstream>
#include <unordered_set>

namespace vkskin::io::gltf {

namespace {

using detail::at;

constexpr int kMaxJsonDepth = 64;

// ---------------------------------------------------------------------------------------------
// Schema: which properties are kept. A node is an object (named children), an array (one element
// schema) or a leaf (kept whole: scalars and small arrays of scalars); `open` keeps every key
// (attribute maps).

struct Schema {
  std::map<std::string, int, std::less<>> keys;
  int element = -1;
  bool open = false;
};

class SchemaTable {
 public:
  static constexpr int kDrop = -1;
  static constexpr int kLeaf = 0;

  SchemaTable() {
    nodes_.emplace_back();  // 0: leaf
    root_ = add();
    const int primitive = obj({{"attributes", open()}, {"indices", kLeaf}, {"mode", kLeaf},
                               {"targets", arr(open())},
                               {"extensions", obj({{"KHR_draco_mesh_compression",
                                                    obj({{"bufferView", kLeaf}, {"attributes", open()}})}})}});
    const int meshopt = obj({{"buffer", kLeaf}, {"byteOffset", kLeaf}, {"byteLength", kLeaf}, {"byteStride", kLeaf},
                             {"count", kLeaf}, {"mode", kLeaf}, {"filter", kLeaf}});
    const int fallback = obj({{"fallback", kLeaf}});
    set(root_, {
        {"asset", obj({{"version", kLeaf}, {"minVersion", kLeaf}})},
        {"extensionsUsed", kLeaf},
        {"extensionsRequired", kLeaf},
        {"scene", kLeaf},
        {"scenes", arr(obj({{"nodes", kLeaf}}))},
        {"nodes", arr(obj({{"name", kLeaf}, {"children", kLeaf}, {"mesh", kLeaf}, {"skin", kLeaf}, {"matrix", kLeaf},
                           {"translation", kLeaf}, {"rotation", kLeaf}, {"scale", kLeaf}, {"weights", kLeaf}}))},
        {"meshes", arr(obj({{"name", kLeaf}, {"primitives", arr(primitive)}, {"weights", kLeaf}}))},
        {"skins", arr(obj({{"joints", kLeaf}, {"inverseBindMatrices", kLeaf}, {"skeleton", kLeaf}}))},
        {"accessors", arr(obj({{"bufferView", kLeaf}, {"byteOffset", kLeaf}, {"componentType", kLeaf},
                               {"normalized", kLeaf}, {"count", kLeaf}, {"type", kLeaf},
                               {"sparse", obj({{"count", kLeaf},
                                               {"indices", obj({{"bufferView", kLeaf}, {"byteOffset", kLeaf},
                                                                {"componentType", kLeaf}})},
                                               {"values", obj({{"bufferView", kLeaf}, {"byteOffset", kLeaf}})}})}}))},
        {"bufferViews", arr(obj({{"buffer", kLeaf}, {"byteOffset", kLeaf}, {"byteLength", kLeaf}, {"byteStride", kLeaf},
                                 {"extensions", obj({{"EXT_meshopt_compression", meshopt},
                                                     {"KHR_meshopt_compression", meshopt}})}}))},
        {"buffers", arr(obj({{"uri", kLeaf}, {"byteLength", kLeaf},
                             {"extensions", obj({{"EXT_meshopt_compression", fallback},
                                                 {"KHR_meshopt_compression", fallback}})}}))},
        {"images", arr(obj({{"uri", kLeaf}}))},  // only to protect external images from --out
        {"animations", arr(obj({{"name", kLeaf},
                                {"channels", arr(obj({{"sampler", kLeaf},
                                                      {"target", obj({{"node", kLeaf}, {"path", kLeaf}})}}))},
                                {"samplers", arr(obj({{"input", kLeaf}, {"output", kLeaf}, {"interpolation", kLeaf}}))}}))},
    });
  }

  int root() const { return root_; }
  // Schema of the value of `key` in an object of schema s.
  int child(int s, const std::string& key) const {
    if (s <= 0) return s;
    const Schema& n = nodes_[size_t(s)];
    if (n.open) return kLeaf;
    auto it = n.keys.find(key);
    return it == n.keys.end() ? kDrop : it->second;
  }
  int element(int s) const { return s <= 0 ? s : nodes_[size_t(s)].element; }

 private:
  int add() {
    nodes_.emplace_back();
    return int(nodes_.size() - 1);
  }
  void set(int s, std::initializer_list<std::pair<const char*, int>> keys) {
    for (const auto& [k, v] : keys) nodes_[size_t(s)].keys.emplace(k, v);
  }
  int obj(std::initializer_list<std::pair<const char*, int>> keys) {
    const int s = add();
    set(s, keys);
    return s;
  }
  int arr(int element) {
    const int s = add();
    nodes_[size_t(s)].element = element;
    return s;
  }
  int open() {
    const int s = add();
    nodes_[size_t(s)].open = true;
    return s;
  }

  std::vector<Schema> nodes_;
  int root_ = 0;
};

const SchemaTable& schema() {
  static const SchemaTable table;
  return table;
}

// ---------------------------------------------------------------------------------------------
// The callback: tracks the schema of each open container and converts top-level elements.

class Handler {
 public:
  Handler(Document& doc, const std::string& file) : conv_(doc, file), file_(file) {}

  bool operator()(int depth, json::parse_event_t event, json& parsed) {
    using E = json::parse_event_t;
    if (depth > kMaxJsonDepth + 1 || ((event == E::object_start || event == E::array_start) && depth > kMaxJsonDepth)) {
      throw Error(at(file_, "JSON"), "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels", ErrorCode::Limit);
    }
    const size_t d = size_t(depth);
    if (sch_.size() <= d + 1) {
      sch_.resize(d + 2, SchemaTable::kDrop);
      is_array_.resize(d + 2, false);
      keys_.resize(d + 2);
      key_at_.resize(d + 2);
    }
    // The schema of a value at depth d: set by its key (objects) or the parent's element schema.
    auto value_schema = [&]() -> int {
      if (d == 0) return schema().root();
      return is_array_[d - 1] ? schema().element(sch_[d - 1]) : sch_[d];
    };
    switch (event) {
      case E::key: {
        const std::string& k = parsed.get_ref<const std::string&>();
        const int s = schema().child(sch_[d - 1], k);
        sch_[d] = s;
        if (s == SchemaTable::kDrop) return false;
        key_at_[d] = k;
        if (!keys_[d - 1].insert(k).second) {
          throw Error(at(file_, d == 1 ? k : element_item(d)), "duplicate property \"" + printable(k) + "\"");
        }
        return true;
      }
      case E::object_start:
      case E::array_start: {
        const int s = value_schema();
        // Leaves hold scalars or one array of scalars: anything deeper is a type error, caught
        // here before it is stored.
        if (s == SchemaTable::kLeaf && d > 0 &&
            (event == E::object_start || (is_array_[d - 1] && sch_[d - 1] == SchemaTable::kLeaf))) {
          const std::string& key = is_array_[d - 1] ? key_at_[d - 1] : key_at_[d];
          throw Error(at(file_, element_item(d)), "property \"" + printable(key) + "\" has the wrong type (" +
                                                      (event == E::object_start ? "an object" : "a nested array") +
                                                      " where a value or an array of values belongs)");
        }
        if (d == 2 && is_array_[1] && event == E::array_start && convertible(top_key_)) {
          throw Error(at(file_, element_name(top_key_) + " " + std::to_string(count_)), "is not an object");
        }
        sch_[d] = s;
        is_array_[d] = event == E::array_start;
        keys_[d].clear();
        if (d == 1) top_key_ = current_key_;
        return s != SchemaTable::kDrop;
      }
      case E::object_end:
      case E::array_end: {
        if (sch_[d] == SchemaTable::kDrop) return false;
        keys_[d].clear();
        if (d == 2 && is_array_[1] && event == E::object_end && convertible(top_key_)) {
          conv_.element(top_key_, count_++, parsed);
          return false;  // converted: the DOM of the element is not kept
        }
        if (d == 1) {
          conv_.top_level(top_key_, parsed);
          count_ = 0;
        }
        if (d == 1 && convertible(top_key_) && !parsed.is_array()) {
          throw Error(at(file_, top_key_), "is not an array");
        }
        if (d == 0 && !parsed.is_object()) throw Error(at(file_, "JSON"), "top level is not an object");
        return d != 1;  // top-level values are converted above: none of their DOM is kept
      }
      case E::value: {
        const int s = value_schema();
        if (s == SchemaTable::kDrop) return false;
        if (d == 2 && is_array_[1] && convertible(top_key_)) {
          throw Error(at(file_, element_name(top_key_) + " " + std::to_string(count_)), "is not an object");
        }
        if (d == 1) {
          top_key_ = current_key_;
          conv_.top_level(top_key_, parsed);
          if (convertible(top_key_)) throw Error(at(file_, top_key_), "is not an array");
        }
        if (d == 0) throw Error(at(file_, "JSON"), "top level is not an object");
        return true;
      }
    }
    return true;
  }

  // Keys at depth 1 are needed when the value starts; remember the last one.
  void note_key(int depth, const json& parsed) {
    if (depth == 1) current_key_ = parsed.get<std::string>();
  }

 private:
  static bool convertible(const std::string& k) {
    return k == "nodes" || k == "meshes" || k == "skins" || k == "accessors" || k == "bufferViews" ||
           k == "buffers" || k == "animations" || k == "scenes" || k == "images";
  }
  static std::string element_name(const std::string& k) {
    if (k == "nodes") return "node";
    if (k == "meshes") return "mesh";
    if (k == "skins") return "skin";
    if (k == "accessors") return "accessor";
    if (k == "bufferViews") return "bufferView";
    if (k == "scenes") return "scene";
    if (k == "buffers") return "buffer";
    if (k == "images") return "image";
    return "animation";
  }
  std::string element_item(size_t d) const {
    if (d >= 3 && convertible(top_key_)) return element_name(top_key_) + " " + std::to_string(count_);
    return top_key_;
  }

  Converter conv_;
  const std::string& file_;
  std::vector<int> sch_;
  std::vector<bool> is_array_;
  std::vector<std::unordered_set<std::string>> keys_;
  std::vector<std::string> key_at_;
  std::string top_key_;
  std::string current_key_;
  size_t count_ = 0;
};

std::string first_line(const std::string& s) {
  std::string out = s.substr(0, s.find('\n'));
  while (!out.empty() && (out.back() == '\r' || out.back() == ' ')) out.pop_back();
  return out;
}

// Number of elements of the top-level "nodes" array, counted on the raw text (strings skipped),
// so that the node arrays are allocated once at their final size: growing them by doubling
// would touch up to 3x their memory.
size_t count_nodes(const uint8_t* p, size_t n) {
  int depth = 0;
  bool in_nodes = false;
  size_t count = 0;
  size_t key_begin = 0, key_end = 0;
  for (size_t i = 0; i < n; ++i) {
    const char c = char(p[i]);
    if (c == '"') {
      const size_t begin = i + 1;
      for (++i; i < n && p[i] != '"'; ++i) {
        if (p[i] == '\\') ++i;
      }
      if (depth == 1) {
        key_begin = begin;
        key_end = std::min(i, n);
      }
    } else if (c == '{' || c == '[') {
      if (depth == 1) in_nodes = c == '[' && key_end - key_begin == 5 && std::memcmp(p + key_begin, "nodes", 5) == 0;
      if (depth == 2 && in_nodes && c == '{') ++count;
      ++depth;
    } else if (c == '}' || c == ']') {
      --depth;
    }
  }
  return count;
}

}  // namespace

Document parse_document(const uint8_t* text, size_t size, const std::string& file) {
  Document doc;
  const size_t nodes = count_nodes(text, size);
  // A node costs ~100 bytes in the Asset (name, rest transform, parent, remap, record) however
  // short its JSON ("{}," is 3 bytes): bound the count so that SPEC 8's 16 x size + 64 MiB holds.
  constexpr uint64_t kNodeBytes = sizeof(std::string) + sizeof(Transform) + sizeof(NodeDoc) + 12;
  const uint64_t node_budget = 16 * uint64_t(size) + (uint64_t(56) << 20);
  if (uint64_t(nodes) * kNodeBytes > node_budget) {
    throw Error(at(file, "nodes"), std::to_string(nodes) + " nodes would take " + std::to_string(nodes * kNodeBytes) +
                                       " bytes, more than a file of " + std::to_string(size) + " bytes may use (" +
                                       std::to_string(node_budget) + ")");
  }
  doc.node_names.reserve(nodes);
  doc.node_rest.reserve(nodes);
  doc.nodes.reserve(nodes);
  Handler handler(doc, file);
  try {
    const json root = json::parse(text, text + size, [&](int depth, json::parse_event_t event, json& parsed) {
      if (event == json::parse_event_t::key) handler.note_key(depth, parsed);
      return handler(depth, event, parsed);
    });
    (void)root;  // everything was converted by the callback
  } catch (const json::exception& e) {
    throw Error(at(file, "JSON"), printable(first_line(json_problem(e)), 300));
  }
  return doc;
}

}  // namespace vkskin::io::gltf
