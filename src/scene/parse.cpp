// SPDX-License-Identifier: MIT
// The `vkskin-scene/1` parser: the document, agents (path, speed, layers), crowd and camera.
// Characters and models: parse_character.cpp.
#include "vkskin/model/ik.hpp"
#include "vkskin/scene/crowd.hpp"
#include "vkskin/scene/foot_lock.hpp"
#include "vkskin/io/strict_json.hpp"
#include "scene/parse_detail.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <system_error>

namespace vkskin::scene {

namespace {

using detail::indexed;
using detail::json;
using detail::member;
using detail::Reader;

constexpr const char* kEndNames[] = {"stop", "loop", "pingpong"};
constexpr const char* kRampNames[] = {"linear", "sine", "smoothstep"};
constexpr const char* kPathNames[] = {"polyline", "catmull-rom", "bezier"};
constexpr const char* kModeNames[] = {"normal", "additive"};
constexpr const char* kWrapNames[] = {"clamp", "loop"};

// Rethrows an Error of a library check (its item relative to `where`) in the file's form.
[[noreturn]] void rethrow_at(const Reader& r, const std::string& where, const Error& e) {
  r.fail(e.item().empty() ? where : member(where, e.item()), e.problem());
}

uint32_t find_character(const Reader& r, const json& v, const std::string& where, const Scene& scene) {
  const std::string& name = r.string(v, where);
  for (size_t i = 0; i < scene.characters.size(); ++i) {
    if (scene.characters[i].name == name) return uint32_t(i);
  }
  r.fail(where, "unknown character '" + printable(name) + "'");
}

PathSpec parse_path(const Reader& r, const json& v, const std::string& where) {
  r.object(v, where, {"type", "points", "closed"});
  PathSpec spec;
  spec.type = PathType(r.choice(r.require(v, where, "type"), member(where, "type"), kPathNames));
  const std::string pw = member(where, "points");
  const json& pts = r.require(v, where, "points");
  if (!pts.is_array()) r.fail(pw, "must be an array of [x, y, z] points");
  if (pts.size() > kMaxPathPoints) {
    r.fail(pw, std::to_string(pts.size()) + " points, more than SPEC 10's limit of " + std::to_string(kMaxPathPoints));
  }
  spec.points.reserve(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) spec.points.push_back(r.vec3(pts[i], indexed(pw, i)));
  if (const json* c = Reader::find(v, "closed")) spec.closed = r.boolean(*c, member(where, "closed"));
  return spec;
}

SpeedSpec parse_speed(const Reader& r, const json& v, const std::string& where) {
  r.object(v, where, {"cruise", "ease_in", "ease_out", "ramp"});
  SpeedSpec s;
  s.cruise = r.number_in(r.require(v, where, "cruise"), member(where, "cruise"), kMinCruise, kMaxCruise);
  if (const json* e = Reader::find(v, "ease_in")) s.ease_in = r.duration(*e, member(where, "ease_in"));
  if (const json* e = Reader::find(v, "ease_out")) s.ease_out = r.duration(*e, member(where, "ease_out"));
  if (const json* e = Reader::find(v, "ramp")) s.ramp = Ramp(r.choice(*e, member(where, "ramp"), kRampNames));
  return s;
}

// A character's masks and references, each stored once however many layers ask for it.
struct LayerAssetIndex {
  std::map<std::vector<float>, uint32_t> masks;            // weights -> Character::masks entry
  std::map<std::pair<uint32_t, double>, uint32_t> references;  // (clip, time) -> Character::references entry
};

MaskId add_mask(Character& ch, JointMask mask, LayerAssetIndex& index) {
  const auto it = index.masks.find(mask.weights);
  if (it != index.masks.end()) return MaskId(it->second);
  ch.masks.push_back(std::move(mask));
  const uint32_t k = uint32_t(ch.masks.size() - 1);
  index.masks.emplace(ch.masks.back().weights, k);
  return MaskId(k);
}

ReferenceId add_reference(Character& ch, const LayerReference& reference, LayerAssetIndex& index) {
  const auto [it, added] = index.references.try_emplace({reference.clip.value, reference.time}, uint32_t(ch.references.size()));
  if (added) ch.references.push_back(reference);
  return ReferenceId(it->second);
}

Layer parse_layer(const Reader& r, const json& v, const std::string& where, const io::Asset& asset, Character& ch,
                  LayerAssetIndex& index) {
  r.object(v, where, {"clip", "weight", "mode", "mask", "reference", "speed", "wrap"});
  Layer l;
  l.clip = ClipId(detail::find_clip(r, r.require(v, where, "clip"), member(where, "clip"), asset));
  if (const json* w = Reader::find(v, "weight")) {
    l.weight = r.number(*w, member(where, "weight"));
    if (l.weight < 0.0 || l.weight > 1.0) r.fail(member(where, "weight"), "must be in [0, 1], got " + Reader::format(l.weight));
  }
  if (const json* m = Reader::find(v, "mode")) l.mode = LayerMode(r.choice(*m, member(where, "mode"), kModeNames));
  if (const json* s = Reader::find(v, "speed")) {
    l.speed = r.number(*s, member(where, "speed"));
    if (std::abs(l.speed) > kMaxClipSpeed) {
      r.fail(member(where, "speed"), "must be in [-1000, 1000] (SPEC 10's limit), got " + Reader::format(l.speed));
    }
  }
  if (const json* w = Reader::find(v, "wrap")) l.wrap = WrapMode(r.choice(*w, member(where, "wrap"), kWrapNames));
  if (const json* m = Reader::find(v, "mask")) {
    const std::string mw = member(where, "mask");
    std::vector<MaskEntry> entries;
    if (m->is_string()) {
      entries.push_back({m->get<std::string>(), 1.0f});
    } else if (m->is_object() && !m->empty()) {
      for (const auto& [joint, weight] : m->items()) {
        const double w = r.number(weight, member(mw, printable(joint)));
        if (w < 0.0 || w > 1.0) r.fail(member(mw, printable(joint)), "must be in [0, 1], got " + Reader::format(w));
        entries.push_back({joint, float(w)});
      }
    } else {
      r.fail(mw, "must be a joint name or a non-empty {joint: weight} object");
    }
    for (const MaskEntry& e : entries) detail::find_joint(r, e.joint, mw, asset);  // unknown / ambiguous names
    try {
      l.mask = add_mask(ch, build_joint_mask(asset.skeleton, entries), index);
    } catch (const Error& e) {
      rethrow_at(r, mw, e);
    }
  }
  if (const json* ref = Reader::find(v, "reference")) {
    const std::string rw = member(where, "reference");
    r.object(*ref, rw, {"clip", "time"});
    LayerReference lr;
    lr.clip = ClipId(detail::find_clip(r, r.require(*ref, rw, "clip"), member(rw, "clip"), asset));
    lr.time = r.number(r.require(*ref, rw, "time"), member(rw, "time"));
    l.reference = add_reference(ch, lr, index);
  }
  try {
    validate_layer(l, asset.skeleton, asset.clips, ch.masks, ch.references);
  } catch (const Error& e) {
    rethrow_at(r, where, e);
  }
  return l;
}

// SPEC 13: {target: [x, y, z] | {agent: k}, joint, forward, up, offset, weight, limit_deg}; the
// vectors and weight pass model/ik's checks of an aim request. An agent target is checked once
// every agent exists (check_look_at_targets). A crowd's (next != nullptr) target may also be
// "next", each crowd agent looking at the next one.
LookAt parse_look_at(const Reader& r, const json& v, const std::string& where, const io::Asset& asset,
                     bool* next = nullptr) {
  r.object(v, where, {"target", "joint", "forward", "up", "offset", "weight", "limit_deg"});
  LookAt l;
  const json& target = r.require(v, where, "target");
  const std::string tw = member(where, "target");
  if (next != nullptr && target.is_string()) {
    if (r.string(target, tw) != "next") r.fail(tw, "must be [x, y, z], {\"agent\": k} or \"next\"");
    *next = true;
  } else if (target.is_object()) {
    r.object(target, tw, {"agent"});
    l.agent = uint32_t(r.integer(r.require(target, tw, "agent"), member(tw, "agent"), 0, kMaxAgents - 1));
  } else {
    l.point = r.vec3(target, tw);
  }
  l.joint = detail::find_joint(r, r.string(r.require(v, where, "joint"), member(where, "joint")), member(where, "joint"), asset);
  if (const json* x = Reader::find(v, "forward")) l.forward = r.vec3(*x, member(where, "forward"));
  if (const json* x = Reader::find(v, "up")) l.up = r.vec3(*x, member(where, "up"));
  if (const json* x = Reader::find(v, "offset")) l.offset = r.vec3(*x, member(where, "offset"));
  if (const json* x = Reader::find(v, "weight")) l.weight = r.number(*x, member(where, "weight"));
  if (const json* x = Reader::find(v, "limit_deg")) l.limit_deg = r.number_in(*x, member(where, "limit_deg"), 0.0, 180.0);
  try {
    validate_ik_request(look_at_aim(l), asset.skeleton);
  } catch (const Error& e) {
    r.fail(member(where, e.item()), e.problem());
  }
  return l;
}

void check_look_at_targets(const Reader& r, const Scene& scene) {
  for (size_t i = 0; i < scene.crowd_first; ++i) {
    const std::optional<LookAt>& l = scene.agents[i].look_at;
    if (!l || !l->agent) continue;
    const std::string item = indexed("agents", i) + ".look_at.target.agent";
    if (*l->agent >= scene.agents.size()) {
      r.fail(item, "agent " + std::to_string(*l->agent) + " does not exist (the scene has " +
                       std::to_string(scene.agents.size()) + " agents)");
    }
    if (*l->agent == i) r.fail(item, "an agent cannot look at itself");
  }
}

// The crowd's look-at (SPEC 10's crowd block, docs/ik.md): an agent target must be one of the
// file's agents (a crowd agent would look at itself); "next" needs two crowd agents.
void parse_crowd_look_at(const Reader& r, const json& v, const Scene& scene, CrowdSpec& c) {
  const std::string w = "crowd.look_at";
  c.look_at = parse_look_at(r, v, w, scene.models[scene.characters[c.character].model], &c.look_at_next);
  if (c.look_at->agent && *c.look_at->agent >= scene.agents.size()) {
    r.fail(w + ".target.agent", "agent " + std::to_string(*c.look_at->agent) + " is not one of the file's " +
                                    std::to_string(scene.agents.size()) + " agents (for crowd agents use \"next\")");
  }
  if (c.look_at_next && c.count < 2) r.fail(w + ".target", "\"next\" needs a crowd of at least 2 agents");
}

Agent parse_agent(const Reader& r, const json& v, const std::string& where, Scene& scene,
                  std::vector<LayerAssetIndex>& index) {
  r.object(v, where, {"character", "start", "phase", "end", "path", "speed", "layers", "look_at"});
  Agent a;
  a.character = find_character(r, r.require(v, where, "character"), member(where, "character"), scene);
  Character& ch = scene.characters[a.character];
  const io::Asset& asset = scene.models[ch.model];
  if (const json* s = Reader::find(v, "start")) a.start = r.duration(*s, member(where, "start"));
  if (const json* p = Reader::find(v, "phase")) {
    a.phase = r.number(*p, member(where, "phase"));
    if (a.phase < 0.0 || !(a.phase < 1.0)) r.fail(member(where, "phase"), "must be in [0, 1), got " + Reader::format(a.phase));
  }
  if (const json* e = Reader::find(v, "end")) a.end = EndMode(r.choice(*e, member(where, "end"), kEndNames));
  const std::string pw = member(where, "path");
  PathSpec spec = parse_path(r, r.require(v, where, "path"), pw);
  try {
    a.path = build_path(std::move(spec));
  } catch (const Error& e) {
    rethrow_at(r, pw, e);
  }
  a.speed = parse_speed(r, r.require(v, where, "speed"), member(where, "speed"));
  try {
    a.motion = make_motion_profile(a.speed, a.end, a.start, a.path.length);
  } catch (const Error& e) {
    rethrow_at(r, where, e);
  }
  if (const json* layers = Reader::find(v, "layers")) {
    const std::string lw = member(where, "layers");
    if (!layers->is_array()) r.fail(lw, "must be an array of layers");
    if (layers->size() > kMaxAgentLayers) {
      r.fail(lw, "more than " + std::to_string(kMaxAgentLayers) + " layers (SPEC 9's 8, less the 2 locomotion layers)");
    }
    for (size_t k = 0; k < layers->size(); ++k) {
      a.layers.push_back(parse_layer(r, (*layers)[k], indexed(lw, k), asset, ch, index[a.character]));
    }
  }
  if (const json* look = Reader::find(v, "look_at")) a.look_at = parse_look_at(r, *look, member(where, "look_at"), asset);
  return a;
}

CrowdSpec parse_crowd(const Reader& r, const json& v, const Scene& scene) {
  const std::string w = "crowd";
  r.object(v, w, {"character", "count", "seed", "area", "path_points", "cruise", "path_type", "ease_in", "ease_out",
                  "ramp", "end", "look_at"});
  CrowdSpec c;
  c.character = find_character(r, r.require(v, w, "character"), "crowd.character", scene);
  c.count = size_t(r.integer(r.require(v, w, "count"), "crowd.count", 1, kMaxCrowdCount));
  c.seed = r.integer(r.require(v, w, "seed"), "crowd.seed", 0, UINT64_MAX);
  c.area = r.vec2(r.require(v, w, "area"), "crowd.area");
  // Points stay within SPEC 10's 1e7 m of the origin: |x| <= w / 2, |z| <= d / 2.
  if (!(c.area.x > 0.0) || !(c.area.y > 0.0) || c.area.x > kMaxCoordinate || c.area.y > kMaxCoordinate) {
    r.fail("crowd.area", "both sides must be in (0, 1e7] m, got [" + Reader::format(c.area.x) + ", " +
                             Reader::format(c.area.y) + "]");
  }
  c.path_points = size_t(r.integer(r.require(v, w, "path_points"), "crowd.path_points", 2, kMaxCrowdPathPoints));
  c.cruise = r.vec2(r.require(v, w, "cruise"), "crowd.cruise");
  if (!(c.cruise.x >= kMinCruise) || c.cruise.y < c.cruise.x || c.cruise.y > kMaxCruise) {
    r.fail("crowd.cruise", "must be [lo, hi] with 0.001 <= lo <= hi <= 1000 m/s (SPEC 10's limits)");
  }
  c.speed.cruise = c.cruise.x;
  c.speed.ease_in = 1.0;
  c.speed.ease_out = 1.0;
  c.speed.ramp = Ramp::Sine;
  if (const json* t = Reader::find(v, "path_type")) {
    c.path_type = PathType(r.choice(*t, "crowd.path_type", kPathNames));
    if (c.path_type == PathType::Bezier) r.fail("crowd.path_type", "must be \"polyline\" or \"catmull-rom\"");
  }
  if (const json* e = Reader::find(v, "ease_in")) c.speed.ease_in = r.duration(*e, "crowd.ease_in");
  if (const json* e = Reader::find(v, "ease_out")) c.speed.ease_out = r.duration(*e, "crowd.ease_out");
  if (const json* e = Reader::find(v, "ramp")) c.speed.ramp = Ramp(r.choice(*e, "crowd.ramp", kRampNames));
  if (const json* e = Reader::find(v, "end")) c.end = EndMode(r.choice(*e, "crowd.end", kEndNames));
  if (const json* look = Reader::find(v, "look_at")) parse_crowd_look_at(r, *look, scene, c);
  return c;
}

Camera parse_camera(const Reader& r, const json& v) {
  r.object(v, "camera", {"eye", "target", "fov_y_deg"});
  Camera c;
  c.eye = r.vec3(r.require(v, "camera", "eye"), "camera.eye");
  c.target = r.vec3(r.require(v, "camera", "target"), "camera.target");
  if (const json* f = Reader::find(v, "fov_y_deg")) {
    c.fov_y_deg = r.number(*f, "camera.fov_y_deg");
    if (!(c.fov_y_deg > 0.0 && c.fov_y_deg < 180.0)) r.fail("camera.fov_y_deg", "must be in (0, 180) degrees");
  }
  if (glm::length(c.target - c.eye) == 0.0) r.fail("camera", "eye and target are the same point");
  return c;
}

}  // namespace

Scene parse_scene(std::string_view text, const std::string& file_name, const std::filesystem::path& base_dir) {
  const Reader r{printable(file_name)};
  if (text.size() > kMaxSceneFileBytes) {
    r.fail("", "scene file is " + std::to_string(text.size()) + " bytes, more than the limit of " +
                   std::to_string(kMaxSceneFileBytes));
  }
  const json doc = io::parse_strict_json(text, r.file);
  r.object(doc, "", {"format", "fps", "characters", "agents", "crowd", "camera"});
  Scene scene;
  scene.file_name = file_name;
  const std::string& format = r.string(r.require(doc, "", "format"), "format");
  if (format != "vkskin-scene/1") r.fail("format", "expected \"vkskin-scene/1\", got '" + printable(format) + "'");
  scene.fps = r.number_in(r.require(doc, "", "fps"), "fps", kMinFps, kMaxFps);
  detail::parse_characters(r, r.require(doc, "", "characters"), base_dir, scene);

  const json* agents = Reader::find(doc, "agents");
  const json* crowd = Reader::find(doc, "crowd");
  if (!agents && !crowd) r.fail("", "missing required key 'agents' (or 'crowd')");
  std::vector<LayerAssetIndex> index(scene.characters.size());
  if (agents) {
    if (!agents->is_array()) r.fail("agents", "must be an array of agents");
    if (agents->size() > kMaxAgents) {
      r.fail("agents", std::to_string(agents->size()) + " agents, more than the limit of " + std::to_string(kMaxAgents));
    }
    scene.agents.reserve(agents->size());
    // SPEC 8: what the paths hold is bounded by the file's size, as the JSON document is.
    const size_t budget = 16 * text.size() + (size_t(64) << 20);
    size_t held = 0;
    for (size_t i = 0; i < agents->size(); ++i) {
      scene.agents.push_back(parse_agent(r, (*agents)[i], indexed("agents", i), scene, index));
      held += sizeof(Agent) + path_bytes(scene.agents.back().path);
      if (held > budget) {
        r.fail(indexed("agents", i) + ".path", "the scene's paths need more than 16 x the file's size + 64 MiB of memory");
      }
    }
  }
  scene.crowd_first = scene.agents.size();
  if (crowd) {
    scene.crowd = parse_crowd(r, *crowd, scene);
    if (scene.agents.size() + scene.crowd->count > kMaxAgents) {
      r.fail("crowd.count", std::to_string(scene.agents.size()) + " agents plus a crowd of " +
                                std::to_string(scene.crowd->count) + " is more than the limit of " +
                                std::to_string(kMaxAgents) + " agents");
    }
    try {
      generate_crowd(*scene.crowd, scene.agents);
    } catch (const Error& e) {
      rethrow_at(r, "", e);
    }
  }
  if (scene.agents.empty()) r.fail("agents", "the scene has no agent");
  check_look_at_targets(r, scene);
  if (const json* cam = Reader::find(doc, "camera")) scene.camera = parse_camera(r, *cam);
  return scene;
}

Scene load_scene(const std::filesystem::path& path) {
  const std::string name = path.filename().string();
  const Reader r{printable(name)};
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) r.fail("", "cannot open '" + printable(path.string()) + "': no such file");
  if (!std::filesystem::is_regular_file(status)) r.fail("", "'" + printable(path.string()) + "' is not a regular file");
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) r.fail("", "cannot read its size: " + ec.message());
  if (size > kMaxSceneFileBytes) {
    r.fail("", "scene file is " + std::to_string(size) + " bytes, more than the limit of " +
                   std::to_string(kMaxSceneFileBytes));
  }
  std::ifstream in(path, std::ios::binary);
  std::string text(size_t(size), '\0');
  if (!in || (size > 0 && !in.read(text.data(), std::streamsize(size)))) r.fail("", "cannot read the file");
  std::filesystem::path dir = path.parent_path();
  if (dir.empty()) dir = ".";
  const std::optional<io::SourceFile> source = io::identify_file(path);
  Scene scene = parse_scene(text, name, dir);
  if (source) scene.sources.push_back(*source);
  for (const io::Asset& model : scene.models) scene.sources.insert(scene.sources.end(), model.sources.begin(), model.sources.end());
  return scene;
}

}  // namespace vkskin::scene
