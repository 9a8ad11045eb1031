// SPDX-License-Identifier: MIT
// Element converters of the strict glTF JSON layer. Every type is checked: an index must be a
// JSON integer in 0..2^31-1 (1.0, 0.5, -7 and 2^32+1 are errors, not truncated or dropped),
// offsets/lengths/counts integers in 0..2^64-1.
#include "io/gltf_convert.hpp"

#include "io/detail.hpp"
#include "vkskin/math/quat.hpp"
#include "vkskin/math/rotation.hpp"
#include "vkskin/model/text.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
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

using detail::at;

std::string num(double v) {
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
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
  // n = SIZE_MAX: any length.
  std::vector<double> numbers(const json& v, const std::string& what, size_t n) const {
    if (!v.is_array() || (n != SIZE_MAX && v.size() != n)) {
      fail(what + " is not an array of " + (n == SIZE_MAX ? std::string() : std::to_string(n) + " ") + "numbers");
    }
    std::vector<double> out;
    for (const json& e : v) {
      if (!e.is_number()) fail(what + " contains " + show(e) + ", not a number");
      const double d = e.get<double>();
      if (!std::isfinite(d)) fail(what + " is not finite");
      // Node and mesh numbers are stored as float: 1e300 would become inf and be reported later
      // as a "not finite" rest transform or default weight, far from the field that holds it.
      if (std::abs(d) > double(std::numeric_limits<float>::max())) {
        fail(what + " contains " + show(e) + ", beyond float32 range");
      }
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

int component_type(const Reader& r, const json& v, const std::string& what) {
  if (!v.is_number_integer() || component_size(int(std::clamp<int64_t>(v.get<int64_t>(), -1, 65536))) == 0 ||
      v.is_number_unsigned() != (v.get<int64_t>() >= 0)) {
    r.fail("bad " + what + " " + Reader::show(v));
  }
  return int(v.get<int64_t>());
}

}  // namespace

void Converter::element(const std::string& array, size_t i, const json& v) {
  if (array == "nodes") node(i, v);
  else if (array == "meshes") mesh(i, v);
  else if (array == "skins") skin(i, v);
  else if (array == "accessors") accessor(i, v);
  else if (array == "bufferViews") view(i, v);
  else if (array == "buffers") buffer(i, v);
  else if (array == "animations") animation(i, v);
  else if (array == "images") {
    // Images are never read, so any uri that is not a string is left alone as before.
    if (auto u = v.find("uri"); u != v.end() && u->is_string()) doc_.image_uris.push_back(u->get<std::string>());
  }
  else if (array == "scenes") {
    Reader r(file_, "scene " + std::to_string(i));
    std::vector<int32_t> roots;
    if (auto n = v.find("nodes"); n != v.end()) {
      for (const json& e : r.array(*n, "nodes")) roots.push_back(int32_t(r.index(e, "node")));
    }
    doc_.scenes.push_back(std::move(roots));
  }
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
    } else if (k == "weights") {
      std::vector<float> w;
      for (double d : r.numbers(e, "weights", SIZE_MAX)) w.push_back(float(d));
      doc_.node_weights.emplace_back(int32_t(i), std::move(w));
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
  if (auto it = v.find("weights"); it != v.end()) {
    for (double d : r.numbers(*it, "weights", SIZE_MAX)) m.weights.push_back(float(d));
  }
  auto prims = v.find("primitives");
  if (prims == v.end()) r.fail("has no primitives");
  for (const json& pv : r.array(*prims, "primitives")) {
    Reader pr(file_, r.item() + " primitive " + std::to_string(m.primitives.size()));
    pr.object(pv, "primitive");
    PrimitiveDoc p;
    auto attrs = pv.find("attributes");
    if (attrs == pv.end()) pr.fail("has no attributes");
    p.attributes = pr.attributes(*attrs, "attributes");
    if (auto t = pv.find("targets"); t != pv.end()) {
      for (const json& tv : pr.array(*t, "targets")) {
        p.targets.push_back(pr.attributes(tv, "target " + std::to_string(p.targets.size())));
      }
    }
    if (auto ind = pv.find("indices"); ind != pv.end()) p.indices = pr.index(*ind, "indices");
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
  } else if (key == "scene") {
    doc_.scene = r.index(v, "value");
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

}  // namespace vkskin::io::gltf
