// SPDX-License-Identifier: MIT
// glTF 2.0 importer: builds the Asset from the lean document (gltf_json.cpp), the loaded buffers
// (gltf_container.cpp) and the checked accessors (gltf_accessors.cpp); animations are in
// gltf_clips.cpp. Each skinned (mesh, primitive, skin) is decoded and validated once however many
// nodes use it (SPEC 8's bounded cost).
#include "io/gltf_importer.hpp"

#include "io/detail.hpp"
#include "io/gltf_compression.hpp"
#include "vkskin/math/quat.hpp"
#include "vkskin/model/text.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <string_view>

namespace vkskin::io::gltf {

namespace {

// extensionsRequired policy (see asset.hpp).
bool implemented_extension(const std::string& e) {
  return e == "KHR_mesh_quantization" || e == "KHR_draco_mesh_compression" || e == "EXT_meshopt_compression" ||
         e == "KHR_meshopt_compression";
}
bool appearance_only_extension(const std::string& e) {
  for (const char* prefix : {"KHR_materials_", "KHR_texture_", "EXT_texture_", "MSFT_texture_", "KHR_lights_",
                             "EXT_lights_"}) {
    if (e.rfind(prefix, 0) == 0) return true;
  }
  return false;
}

}  // namespace

using detail::at;

void Importer::check_extensions() {
  for (const std::string& ext : d_.extensions_required) {
    if (implemented_extension(ext)) continue;
    if (appearance_only_extension(ext)) {
      warn("extensionsRequired", "\"" + printable(ext) + "\" only affects appearance, which vkskin does not render; ignored");
      continue;
    }
    fail("extensionsRequired", "extension \"" + printable(ext) +
                                   "\" is required but not supported (it may change geometry or animation)",
         ErrorCode::Unsupported);
  }
}

// Indices the importer does not otherwise follow (scenes, unskinned primitives) must still point
// at something: a file with a dangling index is not valid glTF.
void Importer::check_references() const {
  auto check = [&](int64_t index, size_t size, const std::string& item, const std::string& what) {
    if (index >= 0 && size_t(index) >= size) {
      fail(item, what + " " + std::to_string(index) + " does not exist (the file has " + std::to_string(size) + ")");
    }
  };
  check(d_.scene, d_.scenes.size(), "scene", "scene");
  for (size_t s = 0; s < d_.scenes.size(); ++s) {
    for (int32_t n : d_.scenes[s]) check(n, d_.nodes.size(), "scene " + std::to_string(s), "node");
  }
  for (size_t m = 0; m < d_.meshes.size(); ++m) {
    for (size_t p = 0; p < d_.meshes[m].primitives.size(); ++p) {
      const PrimitiveDoc& prim = d_.meshes[m].primitives[p];
      const std::string item = "mesh " + std::to_string(m) + " primitive " + std::to_string(p);
      for (const auto& [name, index] : prim.attributes) check(index, d_.accessors.size(), item, printable(name) + " accessor");
      check(prim.indices, d_.accessors.size(), item, "indices accessor");
      for (size_t t = 0; t < prim.targets.size(); ++t) {
        for (const auto& [name, index] : prim.targets[t]) {
          check(index, d_.accessors.size(), item, "target " + std::to_string(t) + " " + printable(name) + " accessor");
        }
      }
      if (prim.has_draco) check(prim.draco_view, d_.views.size(), item, "KHR_draco_mesh_compression bufferView");
    }
  }
}

void Importer::build_nodes() {
  const size_t n = d_.nodes.size();
  if (n > size_t(std::numeric_limits<int32_t>::max())) fail("nodes", "too many nodes");
  Skeleton& sk = asset_.skeleton;
  sk.parents.assign(n, -1);
  for (size_t i = 0; i < n; ++i) {
    const NodeDoc& node = d_.nodes[i];
    const std::string item = "node " + std::to_string(i);
    for (uint32_t k = 0; k < node.child_count; ++k) {
      const int64_t child = d_.children[size_t(node.child_begin) + size_t(k)];
      if (size_t(child) >= n) {
        fail(item, "child " + std::to_string(child) + " does not exist (the file has " + std::to_string(n) + " nodes)");
      }
      if (size_t(child) == i) fail(item, "cyclic node graph: node is its own child");
      if (sk.parents[size_t(child)] != -1) {
        if (sk.parents[size_t(child)] == int32_t(i)) fail(item, "lists child " + std::to_string(child) + " twice");
        fail("node " + std::to_string(child), "has two parents (nodes " + std::to_string(sk.parents[size_t(child)]) +
                                                  " and " + std::to_string(i) + ")");
      }
      sk.parents[size_t(child)] = int32_t(i);
    }
    if (node.mesh >= 0 && size_t(node.mesh) >= d_.meshes.size()) {
      fail(item, "mesh " + std::to_string(node.mesh) + " does not exist (the file has " +
                     std::to_string(d_.meshes.size()) + ")");
    }
    if (node.skin >= 0 && size_t(node.skin) >= d_.skins.size()) {
      fail(item, "skin " + std::to_string(node.skin) + " does not exist (the file has " +
                     std::to_string(d_.skins.size()) + ")");
    }
    if (node.skin >= 0 && node.mesh < 0) fail(item, "has a skin but no mesh");
  }
  // Cycles: with one parent per node, a walk up that takes more than n steps loops forever.
  std::vector<uint8_t> state(n, 0);  // 0 unknown, 1 on the current walk, 2 reaches a root
  std::vector<size_t> walk;
  for (size_t i = 0; i < n; ++i) {
    size_t j = i;
    walk.clear();
    while (state[j] == 0) {
      state[j] = 1;
      walk.push_back(j);
      if (sk.parents[j] < 0) break;
      j = size_t(sk.parents[j]);
    }
    if (state[j] == 1 && sk.parents[j] >= 0) fail("node " + std::to_string(j), "cyclic node graph (node is its own ancestor)");
    for (size_t w : walk) state[w] = 2;
  }
}

void Importer::build_skins() {
  const size_t n = d_.nodes.size();
  skin_nodes_.resize(d_.skins.size());
  skin_inverse_.resize(d_.skins.size());
  std::vector<uint8_t> seen(n, 0);
  for (size_t s = 0; s < d_.skins.size(); ++s) {
    const SkinDoc& skin = d_.skins[s];
    const std::string item = "skin " + std::to_string(s);
    if (skin.joints.empty()) fail(item, "has no joints");
    for (size_t k = 0; k < skin.joints.size(); ++k) {
      const int64_t j = skin.joints[k];
      if (size_t(j) >= n) {
        fail(item, "joint " + std::to_string(k) + " is node " + std::to_string(j) +
                       ", which does not exist (the file has " + std::to_string(n) + " nodes)");
      }
      if (seen[size_t(j)]) fail(item, "node " + std::to_string(j) + " is listed twice as a joint");
      seen[size_t(j)] = 1;
      skin_nodes_[s].push_back(int32_t(j));
    }
    for (int32_t j : skin_nodes_[s]) seen[size_t(j)] = 0;
    if (skin.skeleton >= 0 && size_t(skin.skeleton) >= n) {
      fail(item, "skeleton node " + std::to_string(skin.skeleton) + " does not exist");
    }
    skin_inverse_[s].assign(skin.joints.size(), glm::mat4(1.0f));
    if (skin.inverse_bind >= 0) {
      const AccessorRule rule{{Type::Mat4}, true, {}, {}};
      const std::string use = item + " inverseBindMatrices";
      const AccessorDoc& a = acc_.checked(skin.inverse_bind, use, rule);
      if (a.count != skin.joints.size()) {  // before reading anything
        fail(item, "inverseBindMatrices accessor " + std::to_string(skin.inverse_bind) + " has " +
                       std::to_string(a.count) + " matrices for " + std::to_string(skin.joints.size()) + " joints");
      }
      const AccessorData d = acc_.read(skin.inverse_bind, use, rule);
      for (size_t k = 0; k < d.count; ++k) {
        glm::mat4& mat = skin_inverse_[s][k];
        for (int c = 0; c < 4; ++c)
          for (int r = 0; r < 4; ++r) {
            const double v = d.at(k, c * 4 + r);
            if (!std::isfinite(v)) fail(item, "inverse bind matrix " + std::to_string(k) + " is not finite");
            mat[c][r] = float(v);
          }
      }
    }
  }
}

void Importer::build_meshes() {
  for (size_t i = 0; i < d_.nodes.size(); ++i) {
    const NodeDoc& node = d_.nodes[i];
    if (node.mesh < 0 || node.skin < 0) continue;
    const MeshDoc& mesh = d_.meshes[size_t(node.mesh)];
    for (size_t p = 0; p < mesh.primitives.size(); ++p) build_primitive(int(i), int(node.mesh), int(p), int(node.skin));
  }
  // SPEC 14: then every primitive with morph targets on a node without skin, by node.
  for (size_t i = 0; i < d_.nodes.size(); ++i) {
    const NodeDoc& node = d_.nodes[i];
    if (node.mesh < 0 || node.skin >= 0) continue;
    const MeshDoc& mesh = d_.meshes[size_t(node.mesh)];
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      if (!mesh.primitives[p].targets.empty()) build_primitive(int(i), int(node.mesh), int(p), -1);
    }
  }
}

const std::vector<float>* Importer::node_weights(int node_index) const {
  auto it = std::lower_bound(d_.node_weights.begin(), d_.node_weights.end(), node_index,
                             [](const auto& entry, int node) { return entry.first < node; });
  return it != d_.node_weights.end() && it->first == node_index ? &it->second : nullptr;
}

// Morph targets of one primitive (SPEC 14), kept sparsely: per target the vertices with a
// non-zero position, normal or tangent delta. A sparse accessor without a bufferView is read
// entry by entry (Accessors::read_rows), so a file's memory follows the entries it holds.
void Importer::build_morph_targets(const PrimitiveDoc& prim, const std::string& item, int node_index, int mesh_index,
                                   SkinnedMesh& mesh) {
  const size_t count = mesh.vertex_count();
  const MeshDoc& md = d_.meshes[size_t(mesh_index)];
  const size_t targets = prim.targets.size();
  for (const PrimitiveDoc& other : md.primitives) {
    if (other.targets.size() != targets) {
      fail(item, "has " + std::to_string(targets) + " morph targets, another primitive of mesh " +
                     std::to_string(mesh_index) + " has " + std::to_string(other.targets.size()) +
                     " (glTF requires the same number)");
    }
  }
  // Default weights: the node's, else the mesh's, else 0 (SPEC 14).
  const std::vector<float>* defaults = node_weights(node_index);
  const char* source = "node ";
  if (defaults == nullptr && !md.weights.empty()) {
    defaults = &md.weights;
    source = "mesh ";
  }
  if (defaults != nullptr && defaults->size() != targets) {
    fail(std::string(source) + std::to_string(defaults == &md.weights ? mesh_index : node_index),
         "weights has " + std::to_string(defaults->size()) + " entries for " + std::to_string(targets) +
             " morph targets");
  }
  mesh.morph_weights = defaults ? *defaults : std::vector<float>(targets, 0.0f);
  mesh.morph_joint = node_index;  // a node index until remap_mesh
  if (targets == 0) return;
  // glTF 2.0 target attributes: float, or KHR_mesh_quantization's normalized (and for POSITION
  // also raw) integers. TANGENT deltas are VEC3.
  const AccessorRule position_rule{{Type::Vec3}, true, kAllInts, kAllInts};
  const AccessorRule direction_rule{{Type::Vec3}, true, kSignedInts, {}};
  const bool normals = !mesh.normals.empty(), tangents = !mesh.tangents.empty();
  std::vector<uint32_t> slot_of(count, UINT32_MAX);  // vertex -> entry of the current target
  std::vector<uint32_t> rows;
  bool warned = false;
  mesh.morph_targets.resize(targets);
  for (size_t t = 0; t < targets; ++t) {
    const std::string titem = item + " target " + std::to_string(t);
    MorphTarget& target = mesh.morph_targets[t];
    std::vector<glm::vec3>* deltas[3] = {&target.positions, &target.normals, &target.tangents};
    bool has[3] = {false, false, false};
    for (const auto& [name, index] : prim.targets[t]) {
      const int which = name == "POSITION" ? 0 : name == "NORMAL" ? 1 : name == "TANGENT" ? 2 : -1;
      if (which < 0 || (which == 1 && !normals) || (which == 2 && !tangents)) {
        // Attributes vkskin does not output (TEXCOORD_n, COLOR_n), or deltas of one the mesh lacks.
        if (!warned) warn(titem, "morph attribute " + printable(name) + " is not used; ignored");
        warned = true;
        continue;
      }
      const std::string use = titem + " " + name;
      const AccessorRule& rule = which == 0 ? position_rule : direction_rule;
      const AccessorDoc& a = acc_.checked(index, use, rule);
      if (a.count != count) {
        fail(titem, name + " accessor " + std::to_string(index) + " has " + std::to_string(a.count) +
                        " elements, POSITION has " + std::to_string(count));
      }
      has[which] = true;
      const AccessorData d = acc_.read_rows(index, use, rule, rows);
      for (size_t e = 0; e < d.count; ++e) {
        const size_t v = rows.empty() ? e : size_t(rows[e]);
        const glm::dvec3 delta(d.at(e, 0), d.at(e, 1), d.at(e, 2));
        if (!std::isfinite(delta.x) || !std::isfinite(delta.y) || !std::isfinite(delta.z)) {
          fail(use, "vertex " + std::to_string(v) + " delta is not finite");
        }
        if (delta == glm::dvec3(0.0)) continue;
        if (slot_of[v] == UINT32_MAX) {
          slot_of[v] = uint32_t(target.vertices.size());
          target.vertices.push_back(uint32_t(v));
          for (auto* list : deltas) list->emplace_back(0.0f);
        }
        (*deltas[which])[slot_of[v]] = glm::vec3(delta);
      }
    }
    // Entries in vertex order; a target without NORMAL / TANGENT keeps no such deltas.
    const size_t m = target.vertices.size();
    std::vector<uint32_t> order(m);
    for (size_t e = 0; e < m; ++e) order[e] = uint32_t(e);
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return target.vertices[a] < target.vertices[b]; });
    MorphTarget sorted;
    for (uint32_t e : order) {
      sorted.vertices.push_back(target.vertices[e]);
      slot_of[target.vertices[e]] = UINT32_MAX;
      sorted.positions.push_back(target.positions[e]);
      if (has[1]) sorted.normals.push_back(target.normals[e]);
      if (has[2]) sorted.tangents.push_back(target.tangents[e]);
    }
    target = std::move(sorted);
    // 4-byte units held per entry (vertex index, 3 floats per delta array), against the budget.
    skinned_slots_ += uint64_t(m) * (1 + 3 * (1 + uint64_t(has[1]) + uint64_t(has[2])));
    if (skinned_slots_ * 4 > derived_budget(acc_.total_bytes())) {
      fail(titem, "morph targets would take " + std::to_string(skinned_slots_ * 4) +
                      " bytes with the meshes, more than this file's size allows (" +
                      std::to_string(derived_budget(acc_.total_bytes())) + ")");
    }
  }
}

void Importer::build_primitive(int node_index, int mesh_index, int prim_index, int skin_index) {
  SkinnedPrimitive sp;
  sp.node = node_index;
  sp.mesh = mesh_index;
  sp.primitive = prim_index;
  sp.skin = skin_index;
  const PrimitiveDoc& prim = d_.meshes[size_t(mesh_index)].primitives[size_t(prim_index)];
  // A morphed primitive has its node's weights (and a morph-only one its node's world): one mesh
  // per node.
  const auto key = std::make_tuple(mesh_index, prim_index, skin_index, prim.targets.empty() ? -1 : node_index);
  if (auto it = mesh_of_.find(key); it != mesh_of_.end()) {
    // Same mesh and skin: SPEC 3 ignores the node's transform, so the skinned result is the same.
    sp.mesh_index = it->second;
    asset_.primitives.push_back(sp);
    return;
  }
  const std::string item = "mesh " + std::to_string(mesh_index) + " primitive " + std::to_string(prim_index);
  const bool skinned = skin_index >= 0;
  const std::string where = item + " (node " + std::to_string(node_index) + ")";
  // Maps, so that a primitive with 10^5 attributes costs no 10^10 name comparisons.
  const std::map<std::string_view, int64_t> attributes(prim.attributes.begin(), prim.attributes.end());
  const std::map<std::string_view, int64_t> draco_attributes(prim.draco_attributes.begin(), prim.draco_attributes.end());
  auto find_in = [](const std::map<std::string_view, int64_t>& m, const std::string& name) -> int64_t {
    auto it = m.find(name);
    return it == m.end() ? -1 : it->second;
  };
  auto attr = [&](const std::string& name) { return find_in(attributes, name); };
  const int pos = int(attr("POSITION"));
  if (pos < 0) fail(item, "has no POSITION attribute");

  // Every JOINTS_n / WEIGHTS_n set, n = 0, 1, ... without gaps.
  size_t sets = 0;
  while (skinned && (attr("JOINTS_" + std::to_string(sets)) >= 0 || attr("WEIGHTS_" + std::to_string(sets)) >= 0)) {
    const std::string js = "JOINTS_" + std::to_string(sets);
    const std::string ws = "WEIGHTS_" + std::to_string(sets);
    if (attr(js) < 0 || attr(ws) < 0) {
      fail(item, "has " + (attr(js) < 0 ? ws : js) + " without " + (attr(js) < 0 ? js : ws));
    }
    if (++sets > 1024) fail(item, "has more than 1024 JOINTS_n/WEIGHTS_n sets");
  }
  for (const auto& [name, index] : prim.attributes) {
    if (!skinned) break;  // a morph-only primitive's JOINTS_n / WEIGHTS_n are not used
    for (const char* prefix : {"JOINTS_", "WEIGHTS_"}) {
      if (name.rfind(prefix, 0) == 0) {
        const std::string rest = name.substr(std::strlen(prefix));
        const bool digits = !rest.empty() && rest.size() < 6 &&
                            std::all_of(rest.begin(), rest.end(), [](char c) { return c >= '0' && c <= '9'; });
        if (!digits || std::to_string(std::stoul(rest)) != rest || std::stoul(rest) >= sets) {
          fail(item, "attribute " + printable(name) + " does not follow JOINTS_0.." +
                         std::to_string(sets == 0 ? 0 : sets - 1) + " without gaps");
        }
      }
    }
  }
  if (skinned && sets == 0) {
    fail(item, "is skinned by skin " + std::to_string(skin_index) + " but has no JOINTS_0/WEIGHTS_0");
  }
  // A morph-only primitive has one influence: its node, weight 1 (SPEC 14: placed by the node's world).
  const size_t slots = skinned ? 4 * sets : 1;

  std::vector<std::string> used{"POSITION"};
  if (attr("NORMAL") >= 0) used.push_back("NORMAL");
  if (attr("TANGENT") >= 0) used.push_back("TANGENT");
  for (size_t s = 0; s < sets; ++s) {
    used.push_back("JOINTS_" + std::to_string(s));
    used.push_back("WEIGHTS_" + std::to_string(s));
  }
  const AccessorRule position_rule{{Type::Vec3}, true, kAllInts, kAllInts};
  const AccessorRule normal_rule{{Type::Vec3}, true, kSignedInts, {}};
  const AccessorRule tangent_rule{{Type::Vec4}, true, kSignedInts, {}};
  const AccessorRule joints_rule{{Type::Vec4}, false, {}, {kUByte, kUShort}};
  const AccessorRule weights_rule{{Type::Vec4}, true, {kUByte, kUShort}, {}};
  auto rule_of = [&](const std::string& name) -> const AccessorRule& {
    if (name == "POSITION") return position_rule;
    if (name == "NORMAL") return normal_rule;
    if (name == "TANGENT") return tangent_rule;
    return name.rfind("JOINTS_", 0) == 0 ? joints_rule : weights_rule;
  };
  const size_t count = size_t(acc_.checked(pos, item + " POSITION", position_rule).count);
  for (const std::string& name : used) {
    const int64_t index = attr(name);
    const AccessorDoc& a = acc_.checked(index, item + " " + name, rule_of(name));
    if (a.count != count) {
      fail(item, name + " accessor " + std::to_string(index) + " has " + std::to_string(a.count) +
                     " elements, POSITION has " + std::to_string(count));
    }
  }
  skinned_slots_ += uint64_t(count) * (slots + 8);
  if (skinned_slots_ > kMaxSkinnedSlots) {
    fail(where, "skinned primitives exceed the limit of " + std::to_string(kMaxSkinnedSlots) +
                    " vertex influence slots in all");
  }

  // KHR_draco_mesh_compression: the attributes it names come from the bitstream, the accessors
  // only give count, type and normalization.
  detail::DracoPrimitive draco;
  std::map<std::string, size_t> draco_slot;
  if (prim.has_draco) {
    std::vector<int> ids;
    uint64_t decoded = 0;
    for (const std::string& name : used) {
      const int64_t id = find_in(draco_attributes, name);
      if (id < 0) continue;
      draco_slot[name] = ids.size();
      ids.push_back(int(id));
      decoded += uint64_t(count) * uint64_t(type_components(d_.accessors[size_t(attr(name))].type)) * 4;
    }
    for (const auto& [name, id] : prim.draco_attributes) {
      if (attr(name) < 0) fail(item, "KHR_draco_mesh_compression attribute " + printable(name) + " has no accessor");
    }
    const std::span<const uint8_t> bytes = acc_.view_bytes(prim.draco_view, item + " KHR_draco_mesh_compression");
    // Indices: at most 3 per point for a triangle list of distinct triangles is not a bound, so
    // bound them by the bitstream instead (one index costs at least a bit).
    decoded += uint64_t(bytes.size()) * 8 * 4;
    if (decoded > decoded_limit(bytes.size())) {
      fail(item, "KHR_draco_mesh_compression: " + std::to_string(count) + " vertices from " +
                     std::to_string(bytes.size()) + " compressed bytes is more than 64x + 64 MiB");
    }
    acc_.add_decoded(decoded, item);
    try {
      draco = detail::decode_draco_primitive(bytes, ids, item);
    } catch (const Error& e) {
      detail::rethrow_with_file(e, file_, "");
    }
    if (draco.point_count != count) {
      fail(item, "KHR_draco_mesh_compression decodes " + std::to_string(draco.point_count) +
                     " points, the accessors say " + std::to_string(count));
    }
    if (draco.attributes.size() != ids.size()) fail(item, "KHR_draco_mesh_compression returned the wrong attributes");
  }
  // (After Draco decoding, whose output counts as bytes read.) Each slot unit is 4 bytes of SkinnedMesh (joint index or weight; 8 units of position, normal,
  // tangent per vertex). Several skins over one big mesh each get their own copy, so bound it.
  if (skinned_slots_ * 4 > derived_budget(acc_.total_bytes())) {
    fail(where, "skinned primitives would take " + std::to_string(skinned_slots_ * 4) +
                    " bytes, more than this file's size allows (" + std::to_string(derived_budget(acc_.total_bytes())) + ")");
  }
  auto get = [&](const std::string& name) -> AccessorData {
    const int64_t index = attr(name);
    const std::string use = item + " " + name;
    auto slot = draco_slot.find(name);
    if (slot == draco_slot.end()) return acc_.read(index, use, rule_of(name));
    const AccessorDoc& a = acc_.checked(index, use, rule_of(name));
    const detail::DracoAttribute& da = draco.attributes[slot->second];
    AccessorData out;
    out.count = count;
    out.components = type_components(a.type);
    if (da.components != out.components || da.values.size() != count * size_t(out.components)) {
      fail(item, "KHR_draco_mesh_compression attribute " + name + " has " + std::to_string(da.components) +
                     " components, accessor " + std::to_string(index) + " has " + std::to_string(out.components));
    }
    out.values.assign(da.values.begin(), da.values.end());
    return out;
  };

  SkinnedMesh mesh;
  mesh.name = d_.meshes[size_t(mesh_index)].name;
  {
    const AccessorData d = get("POSITION");
    mesh.positions.resize(count);
    for (size_t v = 0; v < count; ++v) mesh.positions[v] = glm::vec3(d.at(v, 0), d.at(v, 1), d.at(v, 2));
  }
  if (attr("NORMAL") >= 0) {
    const AccessorData d = get("NORMAL");
    mesh.normals.resize(count);
    for (size_t v = 0; v < count; ++v) mesh.normals[v] = glm::vec3(d.at(v, 0), d.at(v, 1), d.at(v, 2));
  }
  if (attr("TANGENT") >= 0) {
    const AccessorData d = get("TANGENT");
    mesh.tangents.resize(count);
    for (size_t v = 0; v < count; ++v) mesh.tangents[v] = glm::vec4(d.at(v, 0), d.at(v, 1), d.at(v, 2), d.at(v, 3));
  }
  // Indices (drawn by the renderer as a triangle list): Draco's from the bitstream, else the accessor.
  if (prim.has_draco) {
    mesh.indices = std::move(draco.indices);
  } else if (prim.indices >= 0) {
    const AccessorRule indices_rule{{Type::Scalar}, false, {}, {kUByte, kUShort, kUInt}};
    const AccessorData d = acc_.read(prim.indices, item + " indices", indices_rule);
    mesh.indices.resize(d.count);
    for (size_t i = 0; i < d.count; ++i) mesh.indices[i] = uint32_t(d.at(i, 0));
  }
  for (size_t i = 0; i < mesh.indices.size(); ++i) {
    if (mesh.indices[i] >= count) {
      fail(item, "index " + std::to_string(i) + " is vertex " + std::to_string(mesh.indices[i]) + ", POSITION has " +
                     std::to_string(count));
    }
  }
  build_morph_targets(prim, item, node_index, mesh_index, mesh);
  mesh.influences_per_vertex = uint32_t(slots);
  mesh.joint_indices.assign(count * slots, 0);
  mesh.weights.assign(count * slots, skinned ? 0.0f : 1.0f);
  const size_t skin_joint_count = skinned ? skin_nodes_[size_t(skin_index)].size() : 1;
  for (size_t s = 0; s < sets; ++s) {
    const std::string js = "JOINTS_" + std::to_string(s);
    const std::string ws = "WEIGHTS_" + std::to_string(s);
    const AccessorData j = get(js);
    const AccessorData w = get(ws);
    for (size_t v = 0; v < count; ++v) {
      for (int c = 0; c < 4; ++c) {
        const double joint = j.at(v, c);
        const double weight = w.at(v, c);
        if (!std::isfinite(weight) || weight < 0.0) {
          fail(item, ws + " vertex " + std::to_string(v) + " has weight " + num(weight) + " (must be finite and >= 0)");
        }
        if (!(joint >= 0.0 && joint < double(skin_joint_count))) {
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
    if (!(sum > 0.0)) fail(item, "vertex " + std::to_string(v) + " has no positive weight");
  }
  // Node indices for now; remapped later.
  mesh.skin_joints = skinned ? skin_nodes_[size_t(skin_index)] : std::vector<int32_t>{node_index};
  mesh.inverse_bind = skinned ? skin_inverse_[size_t(skin_index)] : std::vector<glm::mat4>{glm::mat4(1.0f)};
  sp.mesh_index = asset_.meshes.size();
  mesh_of_.emplace(key, sp.mesh_index);
  asset_.meshes.push_back(std::move(mesh));
  asset_.primitives.push_back(sp);
}

Asset Importer::run(Document&& doc) {
  asset_.file_name = file_;
  asset_.format = SourceFormat::Gltf;
  asset_.warnings = std::move(doc.warnings);
  check_extensions();
  acc_.check_all();
  check_references();
  build_nodes();
  asset_.skeleton.names = std::move(doc.node_names);
  asset_.skeleton.rest = std::move(doc.node_rest);
  build_skins();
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
  std::vector<bool> done(asset_.meshes.size(), false);
  std::vector<MeshValidation> checked(asset_.meshes.size());
  for (const SkinnedPrimitive& sp : asset_.primitives) {
    const std::string item = "mesh " + std::to_string(sp.mesh) + " primitive " + std::to_string(sp.primitive);
    if (!done[sp.mesh_index]) {
      done[sp.mesh_index] = true;
      try {
        remap_mesh(asset_.meshes[sp.mesh_index], asset_.joint_of_node);
        checked[sp.mesh_index] = validate_mesh(asset_.meshes[sp.mesh_index], asset_.skeleton.joint_count());
      } catch (const Error& e) {
        detail::rethrow_with_file(e, file_, item);
      }
    }
    // SPEC 3: one warning per skinned primitive, shared mesh or not.
    const MeshValidation& v = checked[sp.mesh_index];
    if (v.renormalized_vertices > 0) {
      warn(item + " (node " + std::to_string(sp.node) + ")",
           std::to_string(v.renormalized_vertices) + " vertices have weights that do not sum to 1; renormalized");
    }
    if (v.zero_weight_vertices > 0) {
      warn(item + " (node " + std::to_string(sp.node) + ")",
           std::to_string(v.zero_weight_vertices) + " vertices have all weights zero; weight 1 on their first joint");
    }
  }
  return std::move(asset_);
}

}  // namespace vkskin::io::gltf

namespace vkskin::io {

namespace {

using detail::at;
using namespace gltf;
namespace fs = std::filesystem;

Asset parse(const uint8_t* data, size_t size, const std::string& file, const fs::path& base_dir, bool binary) {
  if (size > detail::kMaxFileBytes) {
    throw Error(at(file, "file"), "is " + std::to_string(size) + " bytes, more than the limit of " +
                                      std::to_string(detail::kMaxFileBytes), ErrorCode::Limit);
  }
  fs::path base;
  if (!base_dir.empty()) {
    std::error_code ec;
    base = fs::weakly_canonical(base_dir, ec);
    if (ec) base.clear();
  }
  GlbChunks glb;
  std::span<const uint8_t> json(data, size);
  if (binary) {
    glb = split_glb(data, size, file);
    json = glb.json;
    // The JSON chunk is padded with spaces; some writers pad with NULs, which JSON does not allow.
    while (!json.empty() && json.back() == 0) json = json.first(json.size() - 1);
  } else if (size >= 4 && std::memcmp(data, "glTF", 4) == 0) {
    throw Error(at(file, "JSON"), "file is a binary glTF (GLB) but has the .gltf extension");
  }
  Document doc = parse_document(json.data(), json.size(), file);
  const BufferSet buffers = load_buffers(doc, binary ? &glb : nullptr, base, file);
  std::vector<SourceFile> sources = buffers.sources;
  for (SourceFile& image : image_sources(doc, base)) sources.push_back(std::move(image));
  Accessors accessors(doc, buffers, file, uint64_t(size) + buffers.bytes_read);
  Importer importer(doc, accessors, file);
  Asset asset = importer.run(std::move(doc));
  asset.sources = std::move(sources);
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
  if (ext != ".glb" && ext != ".gltf") binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  fs::path dir = path.parent_path();
  if (dir.empty()) dir = ".";
  const std::optional<SourceFile> source = identify_file(path);
  Asset asset = parse(bytes.data(), bytes.size(), file, dir, binary);
  if (source) asset.sources.insert(asset.sources.begin(), *source);
  return asset;
}

}  // namespace vkskin::io
