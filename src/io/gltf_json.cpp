// Strict JSON layer of the glTF importer. nlohmann parses with a callback that
//  - keeps only the properties the importer uses (a small schema below): extras, unknown
//    properties and unused extensions are dropped as they are read, so they cost no memory;
//  - converts each element of the top-level arrays (nodes, accessors, ...) into a lean struct
//    at its object_end and discards its DOM (a DOM of 10^6 nodes alone is ~100 MB);
//  - bounds the nesting depth and refuses duplicate keys.
// Every type is checked: an index must be a JSON integer in 0..2^31-1 (1.0, 0.5, -7 and 2^32+1 are
// errors, not truncated or dropped), offsets/lengths/counts integers in 0..2^64-1.
#include "io/detail.hpp"
#include "io/gltf_doc.hpp"
#include "math/quat.hpp"
#include "math/rotation.hpp"
#include "model/text.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <sstream>
#include <unordered_set>

namespace vkskin::io::gltf {

int component_size(int ct) {
  switch (ct) {
    case kByte: case kUByte: return 1;
    case kShort: case kUShort: return 2;
    case kUInt: case kFloat: return 4;
    default: return 0;
  }
}

const char* component_name(int ct) {
  switch (ct) {
    case kByte: return "BYTE";
    case kUByte: return "UNSIGNED_BYTE";
    case kShort: return "SHORT";
    case kUShort: return "UNSIGNED_SHORT";
    case 5124: return "INT";
    case kUInt: return "UNSIGNED_INT";
    case kFloat: return "FLOAT";
    default: return nullptr;
  }
}

int type_components(Type t) {
  static const int n[] = {1, 2, 3, 4, 4, 9, 16};
  return n[int(t)];
}

const char* type_name(Type t) {
  static const char* n[] = {"SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4"};
  return n[int(t)];
}

namespace {

using json = nlohmann::json;
using detail::at;

constexpr int kMaxJsonDepth = 64;

std::string num(double v) {
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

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
                               {"targets", arr(obj({}))},
                               {"extensions", obj({{"KHR_draco_mesh_compression",
                                                    obj({{"bufferView", kLeaf}, {"attributes", open()}})}})}});
    const int meshopt = obj({{"buffer", kLeaf}, {"byteOffset", kLeaf}, {"byteLength", kLeaf}, {"byteStride", kLeaf},
                             {"count", kLeaf}, {"mode", kLeaf}, {"filter", kLeaf}});
    const int fallback = obj({{"fallback", kLeaf}});
    set(root_, {
        {"asset", obj({{"version", kLeaf}, {"minVersion", kLeaf}})},
        {"extensionsUsed", kLeaf},
        {"extensionsRequired", kLeaf},
        {"nodes", arr(obj({{"name", kLeaf}, {"children", kLeaf}, {"mesh", kLeaf}, {"skin", kLeaf}, {"matrix", kLeaf},
                           {"translation", kLeaf}, {"rotation", kLeaf}, {"scale", kLeaf}}))},
        {"meshes", arr(obj({{"name", kLeaf}, {"primitives", arr(primitive)}}))},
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
// Typed access to one converted element.

class Reader {
 public:
  Reader(const std::string& file, std::string item) : file_(file), item_(std::move(item)) {}

  [[noreturn]] void fail(const std::string& problem) const { throw Error(at(file_, item_), problem); }
  const std::string& item() const { return item_; }

  static std::string show(const json& v) {
    if (v.is_object()) return "an object";
    if (v.is_array()) return "an array";
    return printable(v.dump(), 40);
  }

  int64_t index(const json& v, const std::string& what) const {
    if (!v.is_number_integer()) {
      fail(what + " " + show(v) + " is not an index (expected an integer)");
    }
    if (v.is_number_unsigned() ? v.get<uint64_t>() > uint64_t(std::numeric_limits<int32_t>::max())
                               : (v.get<int64_t>() < 0 || v.get<int64_t>() > std::numeric_limits<int32_t>::max())) {
      fail(what + " " + show(v) + " is not a valid index (0.." + std::to_string(std::numeric_limits<int32_t>::max()) +
           ")");
    }
    return v.get<int64_t>();
  }
  uint64_t size(const json& v, const std::string& what) const {
    if (!v.is_number_integer() || (!v.is_number_unsigned() && v.get<int64_t>() < 0)) {
      fail(what + " " + show(v) + " is not a non-negative integer");
    }
    return v.get<uint64_t>();
  }
  std::string string(const json& v, const std::string& what) const {
    if (!v.is_string()) fail(what + " is not a string");
    return v.get<std::string>();
  }
  bool boolean(const json& v, const std::string& what) const {
    if (!v.is_boolean()) fail(what + " is not a boolean");
    return v.get<bool>();
  }
  std::vector<double> numbers(const json& v, const std::string& what, size_t n) const {
    if (!v.is_array() || v.size() != n) fail(what + " is not an array of " + std::to_string(n) + " numbers");
    std::vector<double> out;
    for (const json& e : v) {
      if (!e.is_number()) fail(what + " contains " + show(e) + ", not a number");
      const double d = e.get<double>();
      if (!std::isfinite(d)) fail(what + " is not finite");
      out.push_back(d);
    }
    return out;
  }
  const json& array(const json& v, const std::string& what) const {
    if (!v.is_array()) fail(what + " is not an array");
    return v;
  }
  const json& object(const json& v, const std::string& what) const {
    if (!v.is_object()) fail(what + " is not an object");
    return v;
  }
  AttributeMap attributes(const json& v, const std::string& what) const {
    AttributeMap out;
    for (const auto& [k, e] : object(v, what).items()) out.emplace_back(k, index(e, what + " " + printable(k)));
    return out;
  }

 private:
  const std::string& file_;
  std::string item_;
};

// ---------------------------------------------------------------------------------------------
// Converters, one per top-level array.

class Converter {
 public:
  Converter(Document& doc, const std::string& file) : doc_(doc), file_(file) {}

  void element(const std::string& array, size_t i, const json& v);
  void top_level(const std::string& key, const json& v);

 private:
  void node(size_t i, const json& v);
  void mesh(size_t i, const json& v);
  void skin(size_t i, const json& v);
  void accessor(size_t i, const json& v);
  void view(size_t i, const json& v);
  void buffer(size_t i, const json& v);
  void animation(size_t i, const json& v);
  void warn(const std::string& item, const std::string& problem) {
    doc_.warnings.push_back(at(file_, item) + ": " + problem);
  }

  Document& doc_;
  const std::string& file_;
};

void Converter::element(const std::string& array, size_t i, const json& v) {
  if (array == "nodes") node(i, v);
  else if (array == "meshes") mesh(i, v);
  else if (array == "skins") skin(i, v);
  else if (array == "accessors") accessor(i, v);
  else if (array == "bufferViews") view(i, v);
  else if (array == "buffers") buffer(i, v);
  else if (array == "animations") animation(i, v);
}

void Converter::node(size_t i, const json& v) {
  Reader r(file_, "node " + std::to_string(i));
  NodeDoc n;
  std::string name;
  Transform t;
  bool trs = false;
  for (const auto& [k, e] : v.items()) {
    if (k == "name") name = r.string(e, "name");
    else if (k == "mesh") n.mesh = int32_t(r.index(e, "mesh"));
    else if (k == "skin") n.skin = int32_t(r.index(e, "skin"));
    else if (k == "children") {
      n.child_begin = uint32_t(doc_.children.size());
      for (const json& c : r.array(e, "children")) doc_.children.push_back(int32_t(r.index(c, "child")));
      n.child_count = uint32_t(doc_.children.size() - n.child_begin);
    } else if (k == "translation" || k == "scale") {
      const std::vector<double> d = r.numbers(e, k, 3);
      (k == "translation" ? t.translation : t.scale) = glm::vec3(glm::dvec3(d[0], d[1], d[2]));
      trs = true;
    } else if (k == "rotation") {
      const std::vector<double> d = r.numbers(e, k, 4);
      glm::dquat q = quat_from_xyzw(d[0], d[1], d[2], d[3]);
      const double len = glm::length(q);
      if (!(len > 1e-6)) r.fail("rotation is a zero quaternion");
      t.rotation = glm::quat(q / len);
      trs = true;
    }
  }
  if (auto m = v.find("matrix"); m != v.end()) {
    if (trs) r.fail("has both matrix and translation/rotation/scale");
    const std::vector<double> d = r.numbers(*m, "matrix", 16);
    glm::dmat4 mat;
    for (int c = 0; c < 4; ++c)
      for (int row = 0; row < 4; ++row) mat[c][row] = d[size_t(c * 4 + row)];
    const TrsDecomposition<double> dec = decompose_trs(mat, 1e-6);
    if (dec.projective) r.fail("matrix is not affine (last row is not 0 0 0 1)");
    if (dec.scale.x == 0.0 || dec.scale.y == 0.0 || dec.scale.z == 0.0) {
      warn(r.item(), "matrix is singular; the zero-scale axis is rebuilt orthogonally");
    }
    // glTF requires decomposable node matrices; say so when one is not (its shear is dropped).
    if (dec.shear > 1e-4) {
      warn(r.item(), "matrix has shear that translation/rotation/scale cannot represent (column cosine " +
                         num(dec.shear) + ")");
    }
    t.translation = glm::vec3(dec.translation);
    t.rotation = glm::quat(dec.rotation);
    t.scale = glm::vec3(dec.scale);
  }
  doc_.node_names.push_back(std::move(name));
  doc_.node_rest.push_back(t);
  doc_.nodes.push_back(n);
}

void Converter::mesh(size_t i, const json& v) {
  Reader r(file_, "mesh " + std::to_string(i));
  MeshDoc m;
  if (auto it = v.find("name"); it != v.end()) m.name = r.string(*it, "name");
  auto prims = v.find("primitives");
  if (prims == v.end()) r.fail("has no primitives");
  for (const json& pv : r.array(*prims, "primitives")) {
    Reader pr(file_, r.item() + " primitive " + std::to_string(m.primitives.size()));
    pr.object(pv, "primitive");
    PrimitiveDoc p;
    auto attrs = pv.find("attributes");
    if (attrs == pv.end()) pr.fail("has no attributes");
    p.attributes = pr.attributes(*attrs, "attributes");
    if (auto t = pv.find("targets"); t != pv.end()) p.has_targets = !pr.array(*t, "targets").empty();
    if (auto ind = pv.find("indices"); ind != pv.end()) (void)pr.index(*ind, "indices");
    if (auto mode = pv.find("mode"); mode != pv.end()) {
      if (pr.size(*mode, "mode") > 6) pr.fail("mode " + Reader::show(*mode) + " is not 0..6");
    }
    if (auto ext = pv.find("extensions"); ext != pv.end()) {
      if (auto d = ext->find("KHR_draco_mesh_compression"); d != ext->end()) {
        const std::string what = "KHR_draco_mesh_compression";
        pr.object(*d, what);
        p.has_draco = true;
        auto bv = d->find("bufferView");
        auto da = d->find("attributes");
        if (bv == d->end() || da == d->end()) pr.fail(what + " needs bufferView and attributes");
        p.draco_view = pr.index(*bv, what + " bufferView");
        p.draco_attributes = pr.attributes(*da, what + " attributes");
      }
    }
    m.primitives.push_back(std::move(p));
  }
  doc_.meshes.push_back(std::move(m));
}

void Converter::skin(size_t i, const json& v) {
  Reader r(file_, "skin " + std::to_string(i));
  SkinDoc s;
  auto joints = v.find("joints");
  if (joints == v.end()) r.fail("has no joints");
  for (const json& j : r.array(*joints, "joints")) s.joints.push_back(r.index(j, "joint"));
  if (auto it = v.find("inverseBindMatrices"); it != v.end()) s.inverse_bind = r.index(*it, "inverseBindMatrices");
  if (auto it = v.find("skeleton"); it != v.end()) s.skeleton = r.index(*it, "skeleton");
  doc_.skins.push_back(std::move(s));
}

int component_type(const Reader& r, const json& v, const std::string& what) {
  if (!v.is_number_integer() || component_size(int(std::clamp<int64_t>(v.get<int64_t>(), -1, 65536))) == 0 ||
      v.is_number_unsigned() != (v.get<int64_t>() >= 0)) {
    r.fail("bad " + what + " " + Reader::show(v));
  }
  return int(v.get<int64_t>());
}

void Converter::accessor(size_t i, const json& v) {
  Reader r(file_, "accessor " + std::to_string(i));
  AccessorDoc a;
  auto ct = v.find("componentType");
  auto count = v.find("count");
  auto type = v.find("type");
  if (ct == v.end()) r.fail("has no componentType");
  if (count == v.end()) r.fail("has no count");
  if (type == v.end()) r.fail("has no type");
  a.component = component_type(r, *ct, "component type");
  a.count = r.size(*count, "count");
  if (a.count == 0) r.fail("count is 0");
  static const std::pair<const char*, Type> types[] = {{"SCALAR", Type::Scalar}, {"VEC2", Type::Vec2},
                                                       {"VEC3", Type::Vec3},     {"VEC4", Type::Vec4},
                                                       {"MAT2", Type::Mat2},     {"MAT3", Type::Mat3},
                                                       {"MAT4", Type::Mat4}};
  bool found = false;
  for (const auto& [name, t] : types) {
    if (type->is_string() && type->get_ref<const std::string&>() == name) {
      a.type = t;
      found = true;
    }
  }
  if (!found) r.fail("bad type " + Reader::show(*type));
  if (auto it = v.find("bufferView"); it != v.end()) a.view = r.index(*it, "bufferView");
  if (auto it = v.find("byteOffset"); it != v.end()) a.byte_offset = r.size(*it, "byteOffset");
  if (auto it = v.find("normalized"); it != v.end()) a.normalized = r.boolean(*it, "normalized");
  if (a.normalized && (a.component == kFloat || a.component == kUInt)) {
    r.fail(std::string("normalized is not allowed for ") + component_name(a.component));
  }
  if (a.view < 0 && a.byte_offset != 0) r.fail("byteOffset without a bufferView");
  if (auto sp = v.find("sparse"); sp != v.end()) {
    Reader s(file_, r.item() + " sparse");
    s.object(*sp, "sparse");
    a.has_sparse = true;
    auto sc = sp->find("count");
    auto ind = sp->find("indices");
    auto val = sp->find("values");
    if (sc == sp->end() || ind == sp->end() || val == sp->end()) s.fail("needs count, indices and values");
    a.sparse.count = s.size(*sc, "count");
    s.object(*ind, "indices");
    s.object(*val, "values");
    auto iv = ind->find("bufferView");
    auto ict = ind->find("componentType");
    auto vv = val->find("bufferView");
    if (iv == ind->end() || ict == ind->end() || vv == val->end()) {
      s.fail("indices need bufferView and componentType, values a bufferView");
    }
    a.sparse.indices_view = s.index(*iv, "indices bufferView");
    a.sparse.indices_component = component_type(s, *ict, "indices component type");
    a.sparse.values_view = s.index(*vv, "values bufferView");
    if (auto it = ind->find("byteOffset"); it != ind->end()) a.sparse.indices_offset = s.size(*it, "indices byteOffset");
    if (auto it = val->find("byteOffset"); it != val->end()) a.sparse.values_offset = s.size(*it, "values byteOffset");
  }
  doc_.accessors.push_back(std::move(a));
}

void Converter::view(size_t i, const json& v) {
  Reader r(file_, "bufferView " + std::to_string(i));
  ViewDoc b;
  auto buf = v.find("buffer");
  auto len = v.find("byteLength");
  if (buf == v.end()) r.fail("has no buffer");
  if (len == v.end()) r.fail("has no byteLength");
  b.buffer = r.index(*buf, "buffer");
  b.byte_length = r.size(*len, "byteLength");
  if (b.byte_length == 0) r.fail("byteLength is 0");
  if (auto it = v.find("byteOffset"); it != v.end()) b.byte_offset = r.size(*it, "byteOffset");
  if (auto it = v.find("byteStride"); it != v.end()) {
    b.byte_stride = r.size(*it, "byteStride");
    if (b.byte_stride < 4 || b.byte_stride > 252 || b.byte_stride % 4 != 0) {
      r.fail("byteStride " + std::to_string(b.byte_stride) + " is not a multiple of 4 in 4..252");
    }
  }
  if (auto ext = v.find("extensions"); ext != v.end()) {
    for (const char* name : {"KHR_meshopt_compression", "EXT_meshopt_compression"}) {
      auto m = ext->find(name);
      if (m == ext->end() || b.has_meshopt) continue;
      const std::string what = name;
      r.object(*m, what);
      MeshoptDoc& mo = b.meshopt;
      mo.extension = name;
      for (const char* key : {"buffer", "byteLength", "byteStride", "count", "mode"}) {
        if (!m->contains(key)) r.fail(what + " has no " + key);
      }
      mo.buffer = r.index(m->at("buffer"), what + " buffer");
      mo.byte_length = r.size(m->at("byteLength"), what + " byteLength");
      mo.byte_stride = r.size(m->at("byteStride"), what + " byteStride");
      mo.count = r.size(m->at("count"), what + " count");
      mo.mode = r.string(m->at("mode"), what + " mode");
      if (auto it = m->find("byteOffset"); it != m->end()) mo.byte_offset = r.size(*it, what + " byteOffset");
      if (auto it = m->find("filter"); it != m->end()) mo.filter = r.string(*it, what + " filter");
      if (mo.mode != "ATTRIBUTES" && mo.mode != "TRIANGLES" && mo.mode != "INDICES") {
        r.fail(what + " mode \"" + printable(mo.mode) + "\" is not ATTRIBUTES, TRIANGLES or INDICES");
      }
      if (mo.filter != "NONE" && mo.filter != "OCTAHEDRAL" && mo.filter != "QUATERNION" && mo.filter != "EXPONENTIAL") {
        r.fail(what + " filter \"" + printable(mo.filter) + "\" is not NONE, OCTAHEDRAL, QUATERNION or EXPONENTIAL");
      }
      if (mo.count == 0 || mo.byte_stride == 0 || mo.byte_stride > 256) {
        r.fail(what + " count " + std::to_string(mo.count) + " / byteStride " + std::to_string(mo.byte_stride) +
               " (need count >= 1, byteStride 1..256)");
      }
      b.has_meshopt = true;
    }
  }
  doc_.views.push_back(std::move(b));
}

void Converter::buffer(size_t i, const json& v) {
  Reader r(file_, "buffer " + std::to_string(i));
  BufferDoc b;
  auto len = v.find("byteLength");
  if (len == v.end()) r.fail("has no byteLength");
  b.byte_length = r.size(*len, "byteLength");
  if (b.byte_length == 0) r.fail("byteLength is 0 (must be at least 1)");
  if (auto it = v.find("uri"); it != v.end()) {
    b.has_uri = true;
    b.uri = r.string(*it, "uri");
  }
  if (auto ext = v.find("extensions"); ext != v.end()) {
    for (const char* name : {"EXT_meshopt_compression", "KHR_meshopt_compression"}) {
      if (auto m = ext->find(name); m != ext->end()) {
        r.object(*m, name);
        if (auto f = m->find("fallback"); f != m->end()) b.meshopt_fallback |= r.boolean(*f, std::string(name) + " fallback");
      }
    }
  }
  doc_.buffers.push_back(std::move(b));
}

void Converter::animation(size_t i, const json& v) {
  Reader r(file_, "animation " + std::to_string(i));
  AnimationDoc a;
  if (auto it = v.find("name"); it != v.end()) a.name = r.string(*it, "name");
  auto channels = v.find("channels");
  auto samplers = v.find("samplers");
  if (channels == v.end() || samplers == v.end()) r.fail("needs channels and samplers");
  for (const json& cv : r.array(*channels, "channels")) {
    Reader c(file_, r.item() + " channel " + std::to_string(a.channels.size()));
    c.object(cv, "channel");
    ChannelDoc ch;
    auto s = cv.find("sampler");
    auto t = cv.find("target");
    if (s == cv.end() || t == cv.end()) c.fail("needs sampler and target");
    ch.sampler = c.index(*s, "sampler");
    c.object(*t, "target");
    if (auto n = t->find("node"); n != t->end()) ch.node = c.index(*n, "target node");
    auto p = t->find("path");
    if (p == t->end()) c.fail("has no target path");
    ch.path = c.string(*p, "target path");
    a.channels.push_back(std::move(ch));
  }
  for (const json& sv : r.array(*samplers, "samplers")) {
    Reader s(file_, r.item() + " sampler " + std::to_string(a.samplers.size()));
    s.object(sv, "sampler");
    SamplerDoc smp;
    auto in = sv.find("input");
    auto out = sv.find("output");
    if (in == sv.end() || out == sv.end()) s.fail("needs input and output");
    smp.input = s.index(*in, "input");
    smp.output = s.index(*out, "output");
    if (auto it = sv.find("interpolation"); it != sv.end()) {
      const std::string mode = s.string(*it, "interpolation");
      if (mode == "LINEAR") smp.interpolation = Interpolation::Linear;
      else if (mode == "STEP") smp.interpolation = Interpolation::Step;
      else if (mode == "CUBICSPLINE") smp.interpolation = Interpolation::CubicSpline;
      else s.fail("unknown interpolation \"" + printable(mode) + "\"");
    }
    a.samplers.push_back(smp);
  }
  doc_.animations.push_back(std::move(a));
}

void Converter::top_level(const std::string& key, const json& v) {
  Reader r(file_, key);
  if (key == "extensionsRequired" || key == "extensionsUsed") {
    std::unordered_set<std::string> seen;
    for (const json& e : r.array(v, "value")) {
      const std::string name = r.string(e, "entry");
      if (!seen.insert(name).second) r.fail("lists \"" + printable(name) + "\" twice");
      if (key == "extensionsRequired") doc_.extensions_required.push_back(name);
    }
  } else if (key == "asset") {
    r.object(v, "asset");
    auto ver = v.find("version");
    if (ver == v.end()) r.fail("has no version");
    const std::string s = r.string(*ver, "version");
    if (s.rfind("2.", 0) != 0) r.fail("version \"" + printable(s) + "\" is not 2.x");
    if (auto mv = v.find("minVersion"); mv != v.end()) {
      const std::string m = r.string(*mv, "minVersion");
      if (m != "2.0") r.fail("minVersion \"" + printable(m) + "\" is newer than 2.0");
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The callback: tracks the schema of each open container and converts top-level elements.

class Handler {
 public:
  Handler(Document& doc, const std::string& file) : conv_(doc, file), file_(file) {}

  bool operator()(int depth, json::parse_event_t event, json& parsed) {
    using E = json::parse_event_t;
    if (depth > kMaxJsonDepth + 1 || ((event == E::object_start || event == E::array_start) && depth > kMaxJsonDepth)) {
      throw Error(at(file_, "JSON"), "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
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
        sch_[d] = s;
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
           k == "buffers" || k == "animations";
  }
  static std::string element_name(const std::string& k) {
    if (k == "nodes") return "node";
    if (k == "meshes") return "mesh";
    if (k == "skins") return "skin";
    if (k == "accessors") return "accessor";
    if (k == "bufferViews") return "bufferView";
    if (k == "buffers") return "buffer";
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
    throw Error(at(file, "JSON"), printable(first_line(e.what()), 300));
  }
  return doc;
}

}  // namespace vkskin::io::gltf
