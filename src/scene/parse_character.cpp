// SPDX-License-Identifier: MIT
// Characters of a scene file: the model (path rules of SPEC 10), forward axis, scale, the
// locomotion blend space (with `auto` speeds) and the feet.
#include "vkskin/scene/build.hpp"
#include "vkskin/scene/foot_lock.hpp"
#include "scene/parse_detail.hpp"

#include <algorithm>
#include <cctype>
#include <system_error>

namespace vkskin::scene::detail {

uint32_t find_clip(const Reader& r, const json& v, const std::string& where, const io::Asset& asset) {
  if (asset.clips.empty()) r.fail(where, printable(asset.file_name) + " has no clips");
  if (v.is_number_integer()) {
    return uint32_t(r.integer(v, where, 0, asset.clips.empty() ? 0 : asset.clips.size() - 1));
  }
  const std::string& name = r.string(v, where);
  size_t found = asset.clips.size(), matches = 0;
  for (size_t i = 0; i < asset.clips.size(); ++i) {
    if (asset.clips[i].name == name) {
      if (matches++ == 0) found = i;
    }
  }
  if (matches == 0) r.fail(where, "unknown clip '" + printable(name) + "' in " + printable(asset.file_name));
  if (matches > 1) {
    r.fail(where, "clip name '" + printable(name) + "' is ambiguous in " + printable(asset.file_name) +
                      " (" + std::to_string(matches) + " clips); give its index");
  }
  return uint32_t(found);
}

uint32_t find_joint(const Reader& r, const std::string& name, const std::string& where, const io::Asset& asset) {
  const auto& names = asset.skeleton.names;
  size_t found = names.size(), matches = 0;
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) {
      if (matches++ == 0) found = i;
    }
  }
  if (matches == 0) r.fail(where, "unknown joint '" + printable(name) + "' in " + printable(asset.file_name));
  if (matches > 1) {
    r.fail(where, "joint name '" + printable(name) + "' is ambiguous in " + printable(asset.file_name) + " (" +
                      std::to_string(matches) + " joints)");
  }
  return uint32_t(found);
}

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

bool has_scheme(const std::string& s) {
  // RFC 3986 scheme: ALPHA *( ALPHA / DIGIT / "+" / "-" / "." ) ":" (a drive letter "C:" too).
  if (s.empty() || !std::isalpha(static_cast<unsigned char>(s[0]))) return false;
  for (size_t i = 1; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c == ':') return true;
    if (!std::isalnum(c) && c != '+' && c != '-' && c != '.') return false;
  }
  return false;
}

// SPEC 10: relative to the scene's folder, no absolute path or URI scheme, `..` allowed; the
// target a regular .glb / .gltf / .bvh file.
std::filesystem::path resolve_model(const Reader& r, const std::string& rel, const std::string& where,
                                    const std::filesystem::path& base_dir) {
  std::string quoted(1, '\'');  // not "'" + string: g++ 12 warns falsely (-Wrestrict) on that form
  quoted += printable(rel);
  quoted += '\'';
  if (rel.empty()) r.fail(where, "is empty");
  if (rel.find('\0') != std::string::npos) r.fail(where, quoted + " contains a NUL byte");
  if (rel[0] == '/' || rel[0] == '\\' || std::filesystem::path(rel).is_absolute()) {
    r.fail(where, quoted + " is an absolute path; model paths are relative to the scene's folder");
  }
  if (has_scheme(rel)) r.fail(where, quoted + " has a URI scheme; model paths are relative file paths");
  const std::string ext = lower(std::filesystem::path(rel).extension().string());
  if (ext != ".glb" && ext != ".gltf" && ext != ".bvh") r.fail(where, quoted + " is not a .glb, .gltf or .bvh file");
  const std::filesystem::path full = base_dir / rel;
  std::error_code ec;
  const auto status = std::filesystem::status(full, ec);
  if (ec || !std::filesystem::exists(status)) r.fail(where, quoted + ": no such file");
  if (!std::filesystem::is_regular_file(status)) r.fail(where, quoted + " is not a regular file");
  std::filesystem::path canonical = std::filesystem::weakly_canonical(full, ec);
  return ec ? full : canonical;
}

uint32_t load_model_once(const Reader& r, const std::string& rel, const std::string& where,
                         const std::filesystem::path& base_dir, Scene& scene) {
  const std::filesystem::path path = resolve_model(r, rel, where, base_dir);
  for (size_t i = 0; i < scene.model_paths.size(); ++i) {
    if (scene.model_paths[i] == path) return uint32_t(i);
  }
  scene.models.push_back(io::load_model(path));  // its errors name the model file
  scene.model_paths.push_back(path);
  return uint32_t(scene.models.size() - 1);
}

// SPEC 13: `true` (the defaults), `false` (off) or {legs: [[hip, knee, ankle], ...], release, reach,
// follow}.
std::optional<FootLock> parse_foot_lock(const Reader& r, const json& v, const std::string& where, const io::Asset& asset,
                                        const Character& ch) {
  std::vector<std::array<uint32_t, 3>> legs;
  double release = 0.15, reach = 0.98;
  bool follow = false;
  if (v.is_boolean()) {
    if (!v.get<bool>()) return std::nullopt;
  } else {
    r.object(v, where, {"legs", "release", "reach", "follow"});
    if (const json* l = Reader::find(v, "legs")) {
      const std::string lw = member(where, "legs");
      if (!l->is_array() || l->empty() || l->size() > 16) r.fail(lw, "must be an array of 1 to 16 [hip, knee, ankle] joint names");
      for (size_t k = 0; k < l->size(); ++k) {
        const std::string kw = indexed(lw, k);
        const json& leg = (*l)[k];
        if (!leg.is_array() || leg.size() != 3) r.fail(kw, "must be [hip, knee, ankle] (3 joint names)");
        std::array<uint32_t, 3> j{};
        for (size_t e = 0; e < 3; ++e) j[e] = find_joint(r, r.string(leg[e], indexed(kw, e)), indexed(kw, e), asset);
        legs.push_back(j);
      }
    }
    if (const json* x = Reader::find(v, "release")) release = r.duration(*x, member(where, "release"));
    if (const json* x = Reader::find(v, "reach")) reach = r.number_in(*x, member(where, "reach"), 1e-3, 1.0);
    if (const json* x = Reader::find(v, "follow")) follow = r.boolean(*x, member(where, "follow"));
  }
  try {
    FootLock lock = make_foot_lock(asset, ch, legs, release, reach);
    lock.follow = follow;
    return lock;
  } catch (const Error& e) {
    r.fail(member(where, e.item()), e.problem());
  }
}

Character parse_character(const Reader& r, const std::string& name, const json& v, const std::string& where,
                          const std::filesystem::path& base_dir, Scene& scene, AutoSpeedCache& cache) {
  r.object(v, where, {"model", "forward", "scale", "locomotion", "idle", "feet", "foot_lock"});
  CharacterSpec spec;
  spec.name = name;
  const std::string model_where = member(where, "model");
  spec.model = load_model_once(r, r.string(r.require(v, where, "model"), model_where), model_where, base_dir, scene);
  const io::Asset& asset = scene.models[spec.model];
  if (const json* f = Reader::find(v, "forward")) spec.forward = r.vec3(*f, member(where, "forward"));
  if (const json* s = Reader::find(v, "scale")) spec.scale = r.number_above(*s, member(where, "scale"), 0.0);
  if (const json* feet = Reader::find(v, "feet")) {
    const std::string fw = member(where, "feet");
    if (!feet->is_array() || feet->empty()) r.fail(fw, "must be a non-empty array of joint names");
    for (size_t i = 0; i < feet->size(); ++i) {
      spec.feet.push_back(find_joint(r, r.string((*feet)[i], indexed(fw, i)), indexed(fw, i), asset));
    }
  }
  const std::string lw = member(where, "locomotion");
  const json& loco = r.require(v, where, "locomotion");
  if (!loco.is_array() || loco.empty()) r.fail(lw, "must be a non-empty array of {clip, speed}");
  if (loco.size() > 256) r.fail(lw, "more than 256 clips");
  for (size_t i = 0; i < loco.size(); ++i) {
    const std::string ew = indexed(lw, i);
    r.object(loco[i], ew, {"clip", "speed"});
    LocomotionSpec l;
    l.clip = find_clip(r, r.require(loco[i], ew, "clip"), member(ew, "clip"), asset);
    const json& sp = r.require(loco[i], ew, "speed");
    if (sp.is_string()) {
      if (sp.get_ref<const std::string&>() != "auto") r.fail(member(ew, "speed"), "must be a number > 0 or \"auto\"");
    } else {
      l.speed = r.number_above(sp, member(ew, "speed"), 0.0);
    }
    spec.locomotion.push_back(l);
  }
  if (const json* idle = Reader::find(v, "idle"); idle && !idle->is_null()) {
    spec.idle = find_clip(r, *idle, member(where, "idle"), asset);
  }
  Character ch;
  try {
    ch = make_character(scene, spec, &cache);
  } catch (const Error& e) {
    r.fail(member(where, e.item()), e.problem());
  }
  if (const json* lock = Reader::find(v, "foot_lock")) ch.foot_lock = parse_foot_lock(r, *lock, member(where, "foot_lock"), asset, ch);
  return ch;
}

}  // namespace

void parse_characters(const Reader& r, const json& v, const std::filesystem::path& base_dir, Scene& scene) {
  if (!v.is_object() || v.empty()) r.fail("characters", "must be an object with at least one character");
  AutoSpeedCache cache;
  for (const auto& [name, value] : v.items()) {
    const std::string where = "characters." + printable(name);
    scene.characters.push_back(parse_character(r, name, value, where, base_dir, scene, cache));
  }
}

}  // namespace vkskin::scene::detail
