// SPDX-License-Identifier: MIT
#include "vkskin/io/gltf_writer.hpp"

#include "io/detail.hpp"
#include "io/gltf_bake_doc.hpp"
#include "vkskin/model/error.hpp"

#include <nlohmann/json.hpp>

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <utility>

namespace vkskin::io {

static_assert(kMaxBakeFileBytes == detail::kMaxFileBytes, "a bake must be loadable by load_gltf");

namespace {

using namespace bake_doc;

template <class T>
size_t add_array(Doc& doc, const std::vector<T>& values, int component, const char* type, int target) {
  const size_t view = doc.add_view(values.data(), values.size() * sizeof(T), target);
  const size_t per = std::strcmp(type, "SCALAR") == 0 ? 1 : std::strcmp(type, "MAT4") == 0 ? 16 : size_t(type[3] - '0');
  return doc.add_accessor(view, 0, component, values.size() * sizeof(T) / (per * (component == kUShort ? 2 : 4)), type);
}

Json vec_json(const float* v, int n) {
  Json a = Json::array();
  for (int i = 0; i < n; ++i) a.push_back(v[i]);
  return a;
}

void put_trs(Json& node, const Transform& t) {
  if (t.translation != glm::vec3(0.0f)) node["translation"] = vec_json(glm::value_ptr(t.translation), 3);
  const glm::quat& q = t.rotation;
  if (!(q.x == 0.0f && q.y == 0.0f && q.z == 0.0f && q.w == 1.0f)) node["rotation"] = {q.x, q.y, q.z, q.w};
  if (t.scale != glm::vec3(1.0f)) node["scale"] = vec_json(glm::value_ptr(t.scale), 3);
}

bool finite_transform(const Transform& t) {
  const float* p[3] = {glm::value_ptr(t.translation), &t.rotation.x, glm::value_ptr(t.scale)};
  for (int i = 0; i < 3; ++i) {
    for (int c = 0; c < (i == 1 ? 4 : 3); ++c) {
      if (!std::isfinite(p[i][c])) return false;
    }
  }
  return true;
}

// Per character: which glTF mesh each skinned node gets and the skins an agent copies.
struct SkinGroup {
  int source_mesh = -1, source_skin = -1;
  int first_node = -1;         // the node whose primitives the glTF mesh holds
  std::vector<size_t> meshes;  // Asset::meshes entries, one per primitive
};
struct SkinnedNode {
  int32_t joint = 0;  // skeleton joint of the node
  size_t group = 0;
  size_t mesh = 0;    // the node's first Asset::meshes entry (its morph weights, SPEC 14)
};
struct CharacterLayout {
  std::vector<SkinGroup> groups;       // glTF mesh (character's first + g) per group
  size_t first_mesh = 0;
  std::vector<int> skins;              // source skin per character skin slot
  std::vector<size_t> skin_mesh;       // an Asset::meshes entry of each skin (its joints and binds)
  std::vector<size_t> inverse_binds;   // accessor per skin slot
  std::vector<SkinnedNode> skinned_nodes;
  std::vector<size_t> morph_offset;    // per Asset::meshes entry: its first weight in a frame of BakeAgent::morph_weights
  size_t morph_weights = 0;            // morph_weight_count
};

CharacterLayout plan_character(const Asset& a) {
  CharacterLayout layout;
  std::map<std::pair<int, int>, size_t> group_of;
  std::map<int, size_t> slot_of;
  std::map<std::pair<int32_t, size_t>, bool> seen_node;
  for (const SkinnedPrimitive& p : a.primitives) {
    const auto key = std::make_pair(p.mesh, p.skin);
    auto it = group_of.find(key);
    if (it == group_of.end()) {
      it = group_of.emplace(key, layout.groups.size()).first;
      layout.groups.push_back({p.mesh, p.skin, p.node, {}});
    }
    SkinGroup& g = layout.groups[it->second];
    // A mesh with targets has its own Asset::meshes entries per node (its weights are the node's):
    // the glTF mesh holds the first node's, the others share it.
    if (p.node == g.first_node && std::find(g.meshes.begin(), g.meshes.end(), p.mesh_index) == g.meshes.end()) {
      g.meshes.push_back(p.mesh_index);
    }
    if (slot_of.emplace(p.skin, layout.skins.size()).second) {
      layout.skins.push_back(p.skin);
      layout.skin_mesh.push_back(p.mesh_index);
    }
    const int32_t joint = a.joint_of_node.at(size_t(p.node));
    if (seen_node.emplace(std::make_pair(joint, it->second), true).second) {
      layout.skinned_nodes.push_back({joint, it->second, p.mesh_index});
    }
  }
  for (const SkinnedMesh& m : a.meshes) {
    layout.morph_offset.push_back(layout.morph_weights);
    layout.morph_weights += m.morph_targets.size();
  }
  return layout;
}

// SPEC 14: a primitive's targets, dense float deltas (POSITION with the min / max glTF asks for).
Json encode_targets(Doc& doc, const SkinnedMesh& m) {
  Json targets = Json::array();
  const size_t n = m.vertex_count();
  for (const MorphTarget& t : m.morph_targets) {
    Json target = Json::object();
    const auto dense = [&](const std::vector<glm::vec3>& deltas) {
      std::vector<float> out(n * 3, 0.0f);
      for (size_t e = 0; e < t.vertices.size(); ++e) std::memcpy(&out[size_t(t.vertices[e]) * 3], glm::value_ptr(deltas[e]), 12);
      return out;
    };
    const std::vector<float> dp = dense(t.positions);
    target["POSITION"] = add_array(doc, dp, kFloat, "VEC3", kArrayBuffer);
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < dp.size(); ++i) {
      lo[i % 3] = std::min(lo[i % 3], dp[i]);
      hi[i % 3] = std::max(hi[i % 3], dp[i]);
    }
    doc.accessors.back()["min"] = vec_json(lo, 3);
    doc.accessors.back()["max"] = vec_json(hi, 3);
    if (!t.normals.empty() && !m.normals.empty()) target["NORMAL"] = add_array(doc, dense(t.normals), kFloat, "VEC3", kArrayBuffer);
    if (!t.tangents.empty() && !m.tangents.empty()) target["TANGENT"] = add_array(doc, dense(t.tangents), kFloat, "VEC3", kArrayBuffer);
    targets.push_back(std::move(target));
  }
  return targets;
}

// One skinned primitive re-encoded: float attributes, unsigned short joints, weights that sum to
// 1 (in double over their float values, the validator's sum) within 1e-6.
Json encode_primitive(Doc& doc, const SkinnedMesh& m, const std::string& item) {
  const size_t n = m.vertex_count();
  Json attributes = Json::object();
  std::vector<float> pos(n * 3);
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (size_t v = 0; v < n; ++v) {
    std::memcpy(&pos[v * 3], glm::value_ptr(m.positions[v]), 12);
    lo = glm::min(lo, m.positions[v]);
    hi = glm::max(hi, m.positions[v]);
  }
  attributes["POSITION"] = add_array(doc, pos, kFloat, "VEC3", kArrayBuffer);
  doc.accessors.back()["min"] = vec_json(glm::value_ptr(lo), 3);
  doc.accessors.back()["max"] = vec_json(glm::value_ptr(hi), 3);
  // Normals and tangents made unit length (the validator's rule): skinning normalizes its sum,
  // so a uniform scale of the bind normal does not change the result.
  if (!m.normals.empty()) {
    std::vector<float> nor(n * 3);
    for (size_t v = 0; v < n; ++v) {
      const glm::dvec3 d(m.normals[v]);
      const glm::vec3 u = glm::length(d) > 0.0 ? glm::vec3(d / glm::length(d)) : glm::vec3(0.0f, 1.0f, 0.0f);
      std::memcpy(&nor[v * 3], glm::value_ptr(u), 12);
    }
    attributes["NORMAL"] = add_array(doc, nor, kFloat, "VEC3", kArrayBuffer);
  }
  if (!m.tangents.empty()) {
    std::vector<float> tan(n * 4);
    for (size_t v = 0; v < n; ++v) {
      const glm::dvec3 d(glm::vec3(m.tangents[v]));
      const glm::vec3 u = glm::length(d) > 0.0 ? glm::vec3(d / glm::length(d)) : glm::vec3(1.0f, 0.0f, 0.0f);
      const float w = m.tangents[v].w < 0.0f ? -1.0f : 1.0f;
      const float t[4] = {u.x, u.y, u.z, w};
      std::memcpy(&tan[v * 4], t, 16);
    }
    attributes["TANGENT"] = add_array(doc, tan, kFloat, "VEC4", kArrayBuffer);
  }
  const size_t k = m.influences_per_vertex;
  const size_t sets = (k + 3) / 4;
  std::vector<std::vector<uint16_t>> joints(sets, std::vector<uint16_t>(n * 4, 0));
  std::vector<std::vector<float>> weights(sets, std::vector<float>(n * 4, 0.0f));
  std::vector<uint32_t> j(sets * 4);
  std::vector<double> w(sets * 4);
  for (size_t v = 0; v < n; ++v) {
    std::fill(j.begin(), j.end(), 0u);
    std::fill(w.begin(), w.end(), 0.0);
    // Duplicate joints merged into their first slot (the sum is the same), zero slots joint 0.
    double sum = 0.0;
    for (size_t s = 0; s < k; ++s) {
      const uint32_t joint = m.joint_indices[v * k + s];
      const double weight = m.weights[v * k + s];
      size_t at = s;
      for (size_t e = 0; e < s; ++e) {
        if (w[e] > 0.0 && j[e] == joint) at = e;
      }
      if (weight > 0.0) {
        j[at] = joint;
        w[at] += weight;
      }
      sum += weight;
    }
    if (!(sum > 0.0)) throw Error(item + ": vertex " + std::to_string(v), "has no positive weight");
    size_t largest = 0;
    double others = 0.0;
    std::vector<float> f(sets * 4);
    for (size_t s = 0; s < sets * 4; ++s) {
      f[s] = float(w[s] / sum);
      if (f[s] > f[largest]) largest = s;
    }
    for (size_t s = 0; s < sets * 4; ++s) {
      if (s != largest) others += f[s];
    }
    f[largest] = float(1.0 - others);
    for (size_t s = 0; s < sets * 4; ++s) {
      joints[s / 4][v * 4 + s % 4] = f[s] > 0.0f ? uint16_t(j[s]) : uint16_t(0);
      weights[s / 4][v * 4 + s % 4] = f[s] > 0.0f ? f[s] : 0.0f;
    }
  }
  for (size_t s = 0; s < sets; ++s) {
    attributes["JOINTS_" + std::to_string(s)] = add_array(doc, joints[s], kUShort, "VEC4", kArrayBuffer);
    attributes["WEIGHTS_" + std::to_string(s)] = add_array(doc, weights[s], kFloat, "VEC4", kArrayBuffer);
  }
  Json prim = {{"attributes", std::move(attributes)}};
  if (!m.morph_targets.empty()) prim["targets"] = encode_targets(doc, m);
  if (!m.indices.empty()) {
    if (n <= 65535) {
      const std::vector<uint16_t> idx(m.indices.begin(), m.indices.end());
      prim["indices"] = add_array(doc, idx, kUShort, "SCALAR", kElementArrayBuffer);
    } else {
      prim["indices"] = add_array(doc, m.indices, kUInt, "SCALAR", kElementArrayBuffer);
    }
  }
  return prim;
}

// The agent's key values: T, R, S of the agent node, then of each joint; constant channels one key.
// The node's TRS as put_trs writes it, per path (0 T, 1 R as x y z w, 2 S).
std::vector<float> rest_value(const Transform& t, int path) {
  if (path == 0) return {t.translation.x, t.translation.y, t.translation.z};
  if (path == 1) return {t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w};
  return {t.scale.x, t.scale.y, t.scale.z};
}

void add_agent_animation(Doc& doc, const BakeAgent& agent, const Asset& character, const CharacterLayout& layout,
                         size_t frames, size_t node_base, size_t times_all, size_t times_one) {
  const std::vector<Transform>& rest = character.skeleton.rest;
  const size_t joint_count = rest.size();
  std::string values;
  struct Pending {
    size_t node;
    const char* path;
    size_t offset, keys, width;
  };
  std::vector<Pending> pending;
  std::vector<float> buf;
  auto channel = [&](size_t node, int path, const Transform& rest, auto&& get) {
    buf.clear();
    const int width = path == 1 ? 4 : 3;
    glm::quat previous(1.0f, 0.0f, 0.0f, 0.0f);
    for (size_t f = 0; f < frames; ++f) {
      const Transform& t = get(f);
      if (path == 0) buf.insert(buf.end(), {t.translation.x, t.translation.y, t.translation.z});
      if (path == 2) buf.insert(buf.end(), {t.scale.x, t.scale.y, t.scale.z});
      if (path == 1) {
        // Consecutive keys in one hemisphere, so any slerp between them takes the short way.
        glm::quat q = t.rotation;
        if (f > 0 && glm::dot(q, previous) < 0.0f) q = -q;
        previous = q;
        buf.insert(buf.end(), {q.x, q.y, q.z, q.w});
      }
    }
    bool constant = true;
    for (size_t i = size_t(width); i < buf.size() && constant; ++i) constant = buf[i] == buf[i % size_t(width)];
    // A constant channel equal to the node's own TRS is left out: the node keeps it anyway.
    if (constant && std::equal(buf.begin(), buf.begin() + width, rest_value(rest, path).begin())) return;
    const size_t count = constant ? 1 : frames;
    pending.push_back({node, path == 0 ? "translation" : path == 1 ? "rotation" : "scale", values.size(), count, size_t(width)});
    values.append(reinterpret_cast<const char*>(buf.data()), count * size_t(width) * 4);
  };
  for (int path = 0; path < 3; ++path) {
    channel(node_base, path, agent.motion[0], [&](size_t f) -> const Transform& { return agent.motion[f]; });
  }
  for (size_t j = 0; j < joint_count; ++j) {
    for (int path = 0; path < 3; ++path) {
      channel(node_base + 1 + j, path, rest[j], [&](size_t f) -> const Transform& { return agent.joints[f * joint_count + j]; });
    }
  }
  // SPEC 14: each morphed node's weights per frame (glTF: keys x targets scalars), one key when
  // constant, none when that equals the glTF mesh's default weights.
  for (const SkinnedNode& sn : layout.skinned_nodes) {
    const size_t targets = character.meshes[sn.mesh].morph_targets.size();
    if (targets == 0) continue;
    const size_t at = layout.morph_offset[sn.mesh];
    const auto key = [&](size_t f) { return agent.morph_weights.begin() + std::ptrdiff_t(f * layout.morph_weights + at); };
    bool constant = true;
    for (size_t f = 1; f < frames && constant; ++f) constant = std::equal(key(f), key(f) + std::ptrdiff_t(targets), key(0));
    const std::vector<float>& defaults = character.meshes[layout.groups[sn.group].meshes[0]].morph_weights;
    if (constant && std::equal(key(0), key(0) + std::ptrdiff_t(targets), defaults.begin())) continue;
    const size_t count = constant ? 1 : frames;
    pending.push_back({node_base + 1 + size_t(sn.joint), "weights", values.size(), count, targets});
    for (size_t f = 0; f < count; ++f) values.append(reinterpret_cast<const char*>(&*key(f)), targets * 4);
  }
  const size_t view = doc.add_view(values.data(), values.size(), 0);
  for (const Pending& p : pending) {
    const bool weights = std::strcmp(p.path, "weights") == 0;
    const size_t output = doc.add_accessor(view, p.offset, kFloat, weights ? p.keys * p.width : p.keys,
                                           weights ? "SCALAR" : p.width == 4 ? "VEC4" : "VEC3");
    doc.samplers.push_back({{"input", p.keys == 1 ? times_one : times_all}, {"interpolation", "LINEAR"}, {"output", output}});
    doc.channels.push_back({{"sampler", doc.samplers.size() - 1}, {"target", {{"node", p.node}, {"path", p.path}}}});
  }
}

}  // namespace

size_t morph_weight_count(const Asset& character) {
  size_t n = 0;
  for (const SkinnedMesh& m : character.meshes) n += m.morph_targets.size();
  return n;
}

AgentRange shard_agents(uint32_t shard, uint32_t shard_count, uint32_t total_agents) {
  if (shard_count == 0 || shard >= shard_count) throw Error("--shard", "shard index must be below the shard count");
  return {uint32_t(uint64_t(shard) * total_agents / shard_count), uint32_t(uint64_t(shard + 1) * total_agents / shard_count)};
}

void BakeInput::validate() const {
  if (!(fps > 0.0 && std::isfinite(fps))) throw Error("bake", "fps must be positive and finite");
  if (frame_end <= frame_begin) throw Error("bake", "empty frame range");
  if (uint64_t(agent_begin) + agents.size() > total_agents) throw Error("bake", "agent range exceeds the total");
  const size_t frames = frame_end - frame_begin;
  for (size_t c = 0; c < characters.size(); ++c) {
    for (const SkinnedMesh& m : characters[c].meshes) {
      if (m.skin_joints.size() > 65536) throw Error("bake: character " + std::to_string(c), "a skin has more than 65536 joints");
    }
  }
  for (size_t a = 0; a < agents.size(); ++a) {
    const BakeAgent& agent = agents[a];
    const std::string item = "bake: agent " + std::to_string(agent_begin + a);
    if (agent.character >= characters.size()) throw Error(item, "unknown character");
    const size_t joints = characters[agent.character].skeleton.joint_count();
    if (agent.motion.size() != frames || agent.joints.size() != frames * joints) {
      throw Error(item, "needs one motion transform per frame and one local transform per frame and joint");
    }
    for (const Transform& t : agent.motion) {
      if (!finite_transform(t)) throw Error(item, "motion is not finite");
    }
    for (const Transform& t : agent.joints) {
      if (!finite_transform(t)) throw Error(item, "a joint transform is not finite");
    }
    if (agent.morph_weights.size() != frames * morph_weight_count(characters[agent.character])) {
      throw Error(item, "needs one morph weight per frame and target of its character's meshes");
    }
    for (float w : agent.morph_weights) {
      if (!std::isfinite(w)) throw Error(item, "a morph weight is not finite");
    }
  }
}

std::string write_bake_glb(const BakeInput& input) {
  input.validate();
  Doc doc;
  // Character section.
  std::vector<CharacterLayout> layouts;
  for (size_t c = 0; c < input.characters.size(); ++c) {
    const Asset& a = input.characters[c];
    CharacterLayout layout = plan_character(a);
    layout.first_mesh = doc.meshes.size();
    for (const SkinGroup& g : layout.groups) {
      Json primitives = Json::array();
      for (size_t m : g.meshes) {
        primitives.push_back(encode_primitive(doc, a.meshes[m], "bake: character " + std::to_string(c) + " mesh " + std::to_string(m)));
      }
      Json mesh = {{"primitives", std::move(primitives)}};
      if (!a.meshes[g.meshes[0]].name.empty()) mesh["name"] = a.meshes[g.meshes[0]].name;
      const std::vector<float>& defaults = a.meshes[g.meshes[0]].morph_weights;
      if (!defaults.empty()) mesh["weights"] = vec_json(defaults.data(), int(defaults.size()));
      doc.meshes.push_back(std::move(mesh));
    }
    for (size_t mesh_entry : layout.skin_mesh) {
      const std::vector<glm::mat4>& binds = a.meshes[mesh_entry].inverse_bind;
      std::vector<float> flat(binds.size() * 16);
      for (size_t b = 0; b < binds.size(); ++b) std::memcpy(&flat[b * 16], glm::value_ptr(binds[b]), 64);
      layout.inverse_binds.push_back(add_array(doc, flat, kFloat, "MAT4", 0));
    }
    layouts.push_back(std::move(layout));
  }
  const size_t frames = input.frame_end - input.frame_begin;
  std::vector<float> times(frames);
  for (size_t f = 0; f < frames; ++f) times[f] = float(double(input.frame_begin + f) / input.fps);
  auto add_times = [&](size_t count) {
    const std::vector<float> t(times.begin(), times.begin() + ptrdiff_t(count));
    const size_t acc = add_array(doc, t, kFloat, "SCALAR", 0);
    doc.accessors[acc]["min"] = Json::array({t.front()});
    doc.accessors[acc]["max"] = Json::array({t.back()});
    return acc;
  };
  const size_t times_one = add_times(1);
  const size_t times_all = frames > 1 ? add_times(frames) : times_one;
  const size_t character_accessors = doc.accessors.size(), character_views = doc.views.size();
  doc.bin.resize((doc.bin.size() + 3) & ~size_t(3), '\0');
  const size_t character_bytes = doc.bin.size();

  // Agent section.
  for (size_t i = 0; i < input.agents.size(); ++i) {
    const BakeAgent& agent = input.agents[i];
    const Asset& a = input.characters[agent.character];
    const CharacterLayout& layout = layouts[agent.character];
    const Skeleton& sk = a.skeleton;
    const size_t base = doc.nodes.size();
    const size_t skin_base = doc.skins.size();
    for (size_t s = 0; s < layout.skins.size(); ++s) {
      Json joints = Json::array();
      for (int32_t j : a.meshes[layout.skin_mesh[s]].skin_joints) joints.push_back(base + 1 + size_t(j));
      doc.skins.push_back({{"inverseBindMatrices", layout.inverse_binds[s]}, {"joints", std::move(joints)}});
    }
    Json agent_node = {{"name", agent.name}};
    put_trs(agent_node, agent.motion[0]);
    Json roots = Json::array();
    std::vector<Json> joint_nodes(sk.joint_count(), Json::object());
    for (size_t j = 0; j < sk.joint_count(); ++j) {
      if (!sk.names[j].empty()) joint_nodes[j]["name"] = sk.names[j];
      put_trs(joint_nodes[j], sk.rest[j]);
      if (sk.parents[j] < 0) {
        roots.push_back(base + 1 + j);
      } else {
        Json& parent = joint_nodes[size_t(sk.parents[j])];
        if (!parent.contains("children")) parent["children"] = Json::array();
        parent["children"].push_back(base + 1 + j);
      }
    }
    for (const SkinnedNode& sn : layout.skinned_nodes) {
      joint_nodes[size_t(sn.joint)]["mesh"] = layout.first_mesh + sn.group;
      const int source_skin = layout.groups[sn.group].source_skin;
      const size_t slot = size_t(std::find(layout.skins.begin(), layout.skins.end(), source_skin) - layout.skins.begin());
      joint_nodes[size_t(sn.joint)]["skin"] = skin_base + slot;
    }
    if (!roots.empty()) agent_node["children"] = std::move(roots);
    doc.nodes.push_back(std::move(agent_node));
    for (Json& n : joint_nodes) doc.nodes.push_back(std::move(n));
    doc.scene_nodes.push_back(base);
    add_agent_animation(doc, agent, a, layout, frames, base, times_all, times_one);
  }

  doc.extras = {{"agents", {input.agent_begin, input.agent_begin + input.agents.size()}},
                {"character_section", {{"accessors", character_accessors}, {"bufferViews", character_views},
                                       {"bytes", character_bytes}, {"meshes", doc.meshes.size()}}},
                {"format", "vkskin-bake/1"},
                {"fps", float(input.fps)},
                {"frames", {input.frame_begin, input.frame_end}},
                {"scene", input.scene_id},
                {"total_agents", input.total_agents}};
  return encode_glb(doc);
}

}  // namespace vkskin::io
