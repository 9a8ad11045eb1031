#include "io/gltf_writer.hpp"

#include "model/error.hpp"

#include <nlohmann/json.hpp>

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <utility>

namespace vkskin::io {

namespace {

// Sorted keys (std::map) and float32 numbers printed shortest-round-trip: the text is a function
// of the values alone, and a parsed shard re-prints to the same bytes.
using Json = nlohmann::basic_json<std::map, std::vector, std::string, bool, std::int64_t, std::uint64_t, float>;

constexpr int kFloat = 5126, kUShort = 5123, kUInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr uint32_t kGlbMagic = 0x46546C67, kJsonChunk = 0x4E4F534A, kBinChunk = 0x004E4942;

// What a bake file holds before encoding (and what a parsed shard is turned back into).
struct Doc {
  Json accessors = Json::array(), views = Json::array(), meshes = Json::array(), nodes = Json::array(),
       skins = Json::array(), samplers = Json::array(), channels = Json::array(), scene_nodes = Json::array();
  Json extras = Json::object();
  std::string bin;

  size_t add_view(const void* data, size_t bytes, int target) {
    bin.resize((bin.size() + 3) & ~size_t(3), '\0');
    Json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
    if (target != 0) v["target"] = target;
    bin.append(static_cast<const char*>(data), bytes);
    views.push_back(std::move(v));
    return views.size() - 1;
  }
  size_t add_accessor(size_t view, size_t offset, int component, size_t count, const char* type) {
    Json a = {{"bufferView", view}, {"componentType", component}, {"count", count}, {"type", type}};
    if (offset != 0) a["byteOffset"] = offset;
    accessors.push_back(std::move(a));
    return accessors.size() - 1;
  }
};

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
  std::vector<size_t> meshes;  // Asset::meshes entries, one per primitive
};
struct CharacterLayout {
  std::vector<SkinGroup> groups;       // glTF mesh (character's first + g) per group
  size_t first_mesh = 0;
  std::vector<int> skins;              // source skin per character skin slot
  std::vector<size_t> skin_mesh;       // an Asset::meshes entry of each skin (its joints and binds)
  std::vector<size_t> inverse_binds;   // accessor per skin slot
  std::vector<std::pair<int32_t, size_t>> skinned_nodes;  // (skeleton joint, group)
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
      layout.groups.push_back({p.mesh, p.skin, {}});
    }
    SkinGroup& g = layout.groups[it->second];
    if (std::find(g.meshes.begin(), g.meshes.end(), p.mesh_index) == g.meshes.end()) g.meshes.push_back(p.mesh_index);
    if (slot_of.emplace(p.skin, layout.skins.size()).second) {
      layout.skins.push_back(p.skin);
      layout.skin_mesh.push_back(p.mesh_index);
    }
    const int32_t joint = a.joint_of_node.at(size_t(p.node));
    if (seen_node.emplace(std::make_pair(joint, it->second), true).second) layout.skinned_nodes.emplace_back(joint, it->second);
  }
  return layout;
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

std::string dump(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }

void put_u32(std::string& s, uint32_t v) {
  const char b[4] = {char(v & 0xff), char((v >> 8) & 0xff), char((v >> 16) & 0xff), char(v >> 24)};
  s.append(b, 4);
}
uint32_t get_u32(const std::string& s, size_t at) {
  return uint32_t(uint8_t(s[at])) | uint32_t(uint8_t(s[at + 1])) << 8 | uint32_t(uint8_t(s[at + 2])) << 16 |
         uint32_t(uint8_t(s[at + 3])) << 24;
}

// Empty arrays are left out (glTF arrays have at least one element).
std::string encode_glb(const Doc& doc) {
  Json root = Json::object();
  auto put = [&](const char* key, const Json& array) {
    if (!array.empty()) root[key] = array;
  };
  put("accessors", doc.accessors);
  if (!doc.channels.empty()) {
    root["animations"] = Json::array({Json{{"channels", doc.channels}, {"name", "bake"}, {"samplers", doc.samplers}}});
  }
  root["asset"] = {{"extras", {{"vkskin_bake", doc.extras}}}, {"generator", "vkskin bake"}, {"version", "2.0"}};
  put("bufferViews", doc.views);
  root["buffers"] = Json::array({Json{{"byteLength", doc.bin.size()}}});
  put("meshes", doc.meshes);
  put("nodes", doc.nodes);
  root["scene"] = 0;
  Json scene = Json::object();
  if (!doc.scene_nodes.empty()) scene["nodes"] = doc.scene_nodes;
  root["scenes"] = Json::array({scene});
  put("skins", doc.skins);

  std::string json = dump(root);
  json.resize((json.size() + 3) & ~size_t(3), ' ');
  std::string bin = doc.bin;
  bin.resize((bin.size() + 3) & ~size_t(3), '\0');
  std::string out;
  put_u32(out, kGlbMagic);
  put_u32(out, 2);
  put_u32(out, uint32_t(12 + 8 + json.size() + (bin.empty() ? 0 : 8 + bin.size())));
  put_u32(out, uint32_t(json.size()));
  put_u32(out, kJsonChunk);
  out += json;
  if (!bin.empty()) {
    put_u32(out, uint32_t(bin.size()));
    put_u32(out, kBinChunk);
    out += bin;
  }
  return out;
}

// The agent's key values: T, R, S of the agent node, then of each joint; constant channels one key.
// The node's TRS as put_trs writes it, per path (0 T, 1 R as x y z w, 2 S).
std::vector<float> rest_value(const Transform& t, int path) {
  if (path == 0) return {t.translation.x, t.translation.y, t.translation.z};
  if (path == 1) return {t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w};
  return {t.scale.x, t.scale.y, t.scale.z};
}

void add_agent_animation(Doc& doc, const BakeAgent& agent, const std::vector<Transform>& rest, size_t frames,
                         size_t node_base, size_t times_all, size_t times_one) {
  const size_t joint_count = rest.size();
  std::string values;
  struct Pending {
    size_t node;
    const char* path;
    size_t offset, count;
    bool vec4;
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
    pending.push_back({node, path == 0 ? "translation" : path == 1 ? "rotation" : "scale", values.size(), count, width == 4});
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
  const size_t view = doc.add_view(values.data(), values.size(), 0);
  for (const Pending& p : pending) {
    const size_t output = doc.add_accessor(view, p.offset, kFloat, p.count, p.vec4 ? "VEC4" : "VEC3");
    doc.samplers.push_back({{"input", p.count == 1 ? times_one : times_all}, {"interpolation", "LINEAR"}, {"output", output}});
    doc.channels.push_back({{"sampler", doc.samplers.size() - 1}, {"target", {{"node", p.node}, {"path", p.path}}}});
  }
}

}  // namespace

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
    for (const auto& [joint, group] : layout.skinned_nodes) {
      joint_nodes[size_t(joint)]["mesh"] = layout.first_mesh + group;
      const int source_skin = layout.groups[group].source_skin;
      const size_t slot = size_t(std::find(layout.skins.begin(), layout.skins.end(), source_skin) - layout.skins.begin());
      joint_nodes[size_t(joint)]["skin"] = skin_base + slot;
    }
    if (!roots.empty()) agent_node["children"] = std::move(roots);
    doc.nodes.push_back(std::move(agent_node));
    for (Json& n : joint_nodes) doc.nodes.push_back(std::move(n));
    doc.scene_nodes.push_back(base);
    add_agent_animation(doc, agent, sk.rest, frames, base, times_all, times_one);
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

namespace {

struct Shard {
  std::string name;
  Json root;
  std::string bin;
  Json meta;
  uint64_t begin = 0, end = 0;
};

Shard parse_shard(const std::string& bytes, const std::string& name) {
  Shard s;
  s.name = name;
  auto fail = [&](const std::string& problem) -> Error { return Error(name, "not a vkskin bake: " + problem); };
  if (bytes.size() < 20 || get_u32(bytes, 0) != kGlbMagic || get_u32(bytes, 4) != 2 || get_u32(bytes, 8) != bytes.size()) {
    throw fail("bad GLB header");
  }
  const uint32_t json_len = get_u32(bytes, 12);
  if (get_u32(bytes, 16) != kJsonChunk || uint64_t(json_len) + 20 > bytes.size()) throw fail("bad JSON chunk");
  size_t at = 20 + size_t(json_len);
  if (at < bytes.size()) {
    if (at + 8 > bytes.size()) throw fail("bad BIN chunk");
    const uint32_t bin_len = get_u32(bytes, at);
    if (get_u32(bytes, at + 4) != kBinChunk || uint64_t(at) + 8 + bin_len != bytes.size()) throw fail("bad BIN chunk");
    s.bin = bytes.substr(at + 8, bin_len);
  }
  try {
    s.root = Json::parse(bytes.begin() + 20, bytes.begin() + 20 + json_len);
    s.meta = s.root.at("asset").at("extras").at("vkskin_bake");
    if (s.meta.at("format") != "vkskin-bake/1") throw fail("unknown format");
    s.begin = s.meta.at("agents").at(0).get<uint64_t>();
    s.end = s.meta.at("agents").at(1).get<uint64_t>();
    const uint64_t length = s.root.at("buffers").at(0).at("byteLength").get<uint64_t>();
    if (length > s.bin.size() || s.bin.size() - length > 3) throw fail("buffer length disagrees with the BIN chunk");
    s.bin.resize(size_t(length));
  } catch (const Json::exception& e) {
    throw fail(e.what());
  }
  return s;
}

Json array_of(const Json& root, const char* key) { return root.contains(key) ? root.at(key) : Json::array(); }

Json slice(const Json& array, size_t from, size_t to) {
  Json out = Json::array();
  for (size_t i = from; i < to && i < array.size(); ++i) out.push_back(array[i]);
  return out;
}

void shift(Json& value, uint64_t by) { value = value.get<uint64_t>() + by; }

}  // namespace

std::string merge_bake_glbs(std::span<const std::string> shards, std::span<const std::string> names) {
  if (shards.empty()) throw Error("merge", "no shard files");
  if (names.size() != shards.size()) throw Error("merge", "one name per shard");
  std::vector<Shard> parsed;
  for (size_t i = 0; i < shards.size(); ++i) parsed.push_back(parse_shard(shards[i], names[i]));
  std::stable_sort(parsed.begin(), parsed.end(), [](const Shard& a, const Shard& b) {
    return a.begin != b.begin ? a.begin < b.begin : a.end < b.end;
  });
  const Shard& first = parsed.front();
  const Json& section = first.meta.at("character_section");
  const size_t ca = section.at("accessors").get<size_t>(), cv = section.at("bufferViews").get<size_t>();
  const size_t cbytes = section.at("bytes").get<size_t>();
  Doc doc;
  try {
    const Json first_accessors = array_of(first.root, "accessors"), first_views = array_of(first.root, "bufferViews");
    doc.meshes = array_of(first.root, "meshes");
    doc.accessors = slice(first_accessors, 0, ca);
    doc.views = slice(first_views, 0, cv);
    if (doc.accessors.size() != ca || doc.views.size() != cv || first.bin.size() < cbytes) {
      throw Error(first.name, "not a vkskin bake: character section counts disagree with the file");
    }
    doc.bin = first.bin.substr(0, cbytes);
    const Json character_accessors = doc.accessors, character_views = doc.views;
    const std::string character_bin = doc.bin;
    uint64_t expected_begin = 0;
    const uint64_t total = first.meta.at("total_agents").get<uint64_t>();
    for (const Shard& s : parsed) {
      for (const char* key : {"scene", "frames", "fps", "total_agents", "character_section"}) {
        if (s.meta.at(key) != first.meta.at(key)) {
          throw Error(s.name, std::string("is from another bake than ") + first.name + " (" + key + " differs)");
        }
      }
      if (array_of(s.root, "meshes") != doc.meshes || slice(array_of(s.root, "accessors"), 0, ca) != character_accessors ||
          slice(array_of(s.root, "bufferViews"), 0, cv) != character_views || s.bin.compare(0, cbytes, character_bin) != 0) {
        throw Error(s.name, std::string("has other characters than ") + first.name);
      }
      if (s.begin < expected_begin) {
        throw Error(s.name, "agents " + std::to_string(s.begin) + ".." + std::to_string(s.end) + " overlap another shard");
      }
      if (s.begin > expected_begin) {
        throw Error(s.name, "agents " + std::to_string(expected_begin) + ".." + std::to_string(s.begin) + " are in no shard");
      }
      if (s.end < s.begin || s.end > total) throw Error(s.name, "bad agent range");
      expected_begin = s.end;

      const uint64_t node_off = doc.nodes.size(), skin_off = doc.skins.size(), sampler_off = doc.samplers.size();
      const uint64_t acc_off = doc.accessors.size() - ca, view_off = doc.views.size() - cv, byte_off = doc.bin.size() - cbytes;
      for (Json n : array_of(s.root, "nodes")) {
        if (n.contains("children")) {
          for (Json& c : n["children"]) shift(c, node_off);
        }
        if (n.contains("skin")) shift(n["skin"], skin_off);
        doc.nodes.push_back(std::move(n));
      }
      for (Json k : array_of(s.root, "skins")) {
        for (Json& j : k["joints"]) shift(j, node_off);
        doc.skins.push_back(std::move(k));
      }
      const Json accessors = array_of(s.root, "accessors"), views = array_of(s.root, "bufferViews");
      for (size_t i = ca; i < accessors.size(); ++i) {
        Json a = accessors[i];
        shift(a["bufferView"], view_off);
        doc.accessors.push_back(std::move(a));
      }
      for (size_t i = cv; i < views.size(); ++i) {
        Json v = views[i];
        shift(v["byteOffset"], byte_off);
        doc.views.push_back(std::move(v));
      }
      if (s.root.contains("animations")) {
        const Json& anim = s.root.at("animations").at(0);
        for (Json sm : anim.at("samplers")) {
          shift(sm["output"], acc_off);
          doc.samplers.push_back(std::move(sm));
        }
        for (Json ch : anim.at("channels")) {
          shift(ch["sampler"], sampler_off);
          shift(ch["target"]["node"], node_off);
          doc.channels.push_back(std::move(ch));
        }
      }
      const Json& scene = s.root.at("scenes").at(0);
      if (scene.contains("nodes")) {
        for (Json n : scene.at("nodes")) {
          shift(n, node_off);
          doc.scene_nodes.push_back(std::move(n));
        }
      }
      doc.bin += s.bin.substr(cbytes);
    }
    if (expected_begin != total) {
      throw Error(parsed.back().name, "agents " + std::to_string(expected_begin) + ".." + std::to_string(total) + " are in no shard");
    }
    doc.extras = first.meta;
    doc.extras["agents"] = {0, total};
  } catch (const Json::exception& e) {
    throw Error("merge", std::string("not a vkskin bake: ") + e.what());
  }
  return encode_glb(doc);
}

}  // namespace vkskin::io
