// SPDX-License-Identifier: MIT
#include "vkskin/scene/build.hpp"

#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"
#include "vkskin/model/w1.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace vkskin::scene {

namespace {

std::string format(double d) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", d);
  return buf;
}

std::string entry(size_t i, const char* field) { return "locomotion[" + std::to_string(i) + "]." + field; }

}  // namespace

Character make_character(const Scene& scene, const CharacterSpec& spec, AutoSpeedCache* cache) {
  if (spec.model >= scene.models.size()) throw Error("model", "index out of range");
  const io::Asset& asset = scene.models[spec.model];
  Character ch;
  ch.name = spec.name;
  ch.model = spec.model;
  ch.forward = spec.forward;
  const glm::dvec2 fxz(spec.forward.x, spec.forward.z);
  if (!std::isfinite(glm::length(spec.forward)) || !(glm::length(fxz) > 1e-9 * glm::length(spec.forward))) {
    throw Error("forward", "has no horizontal part (the heading turns it about +Y)");
  }
  ch.forward_xz = glm::normalize(fxz);
  if (!std::isfinite(spec.scale) || !(spec.scale > 0.0)) throw Error("scale", "must be > 0, got " + format(spec.scale));
  ch.scale = spec.scale;
  ch.height = character_height(asset.skeleton);
  for (size_t f = 0; f < spec.feet.size(); ++f) {
    if (spec.feet[f] >= asset.skeleton.joint_count()) {
      throw Error("feet[" + std::to_string(f) + "]", "joint index out of range");
    }
  }
  ch.feet = spec.feet;
  if (spec.locomotion.empty()) throw Error("locomotion", "needs at least one clip");
  for (size_t i = 0; i < spec.locomotion.size(); ++i) {
    const LocomotionSpec& l = spec.locomotion[i];
    if (l.clip >= asset.clips.size()) throw Error(entry(i, "clip"), "clip index out of range");
    const Clip& clip = asset.clips[l.clip];
    LocomotionClip c;
    c.clip = l.clip;
    c.duration = clip.duration;
    if (!(c.duration > 0.0)) throw Error(entry(i, "clip"), "clip '" + printable(clip.name) + "' has zero duration");
    if (l.speed) {
      if (!std::isfinite(*l.speed) || !(*l.speed > 0.0) || *l.speed > kMaxClipSpeed) {
        throw Error(entry(i, "speed"), "must be in (0, 1000] m/s (SPEC 10's limit), got " + format(*l.speed));
      }
      c.speed = *l.speed;
    } else {
      if (ch.feet.empty()) throw Error("feet", "needed by an \"auto\" locomotion speed (missing)");
      c.auto_speed = true;
      try {
        // Measured at scale 1 and scaled: the same bits as measuring at the scale (a / b * scale).
        const AutoSpeedKey key{spec.model, l.clip, ch.feet, ch.forward};
        const auto it = cache != nullptr ? cache->find(key) : AutoSpeedCache::iterator{};
        double unscaled = 0.0;
        if (cache != nullptr && it != cache->end()) {
          unscaled = it->second;
        } else {
          unscaled = auto_root_speed(asset.skeleton, clip, ch.feet, ch.forward, ch.height, 1.0);
          if (cache != nullptr) cache->emplace(key, unscaled);
        }
        c.speed = unscaled * ch.scale;
      } catch (const Error& e) {
        throw Error(entry(i, "speed"), e.what());
      }
      if (!std::isfinite(c.speed) || !(c.speed > 0.0) || c.speed > kMaxClipSpeed) {
        throw Error(entry(i, "speed"), "\"auto\" measures " + format(c.speed) +
                                           " m/s, outside SPEC 10's limit (0, 1000] m/s (check the scale)");
      }
    }
    ch.locomotion.clips.push_back(c);
  }
  std::stable_sort(ch.locomotion.clips.begin(), ch.locomotion.clips.end(),
                   [](const LocomotionClip& a, const LocomotionClip& b) { return a.speed < b.speed; });
  for (size_t i = 1; i < ch.locomotion.clips.size(); ++i) {
    if (!(ch.locomotion.clips[i].speed > ch.locomotion.clips[i - 1].speed)) {
      throw Error("locomotion", "two clips have the same speed " + format(ch.locomotion.clips[i].speed) +
                                    " m/s; a blend space needs distinct speeds");
    }
  }
  if (spec.idle) {
    if (*spec.idle >= asset.clips.size()) throw Error("idle", "clip index out of range");
    ch.locomotion.idle = IdleClip{*spec.idle, asset.clips[*spec.idle].duration};
  }
  return ch;
}

Scene make_w5_scene(size_t count) {
  if (count < 1 || count > kMaxAgents) {
    throw Error("W5", "agent count must be in 1.." + std::to_string(kMaxAgents) + ", got " + std::to_string(count), ErrorCode::Limit);
  }
  vkskin::Character w1 = make_w1_character();
  io::Asset asset;
  asset.file_name = "W1";
  asset.skeleton = std::move(w1.skeleton);
  asset.joint_of_node.resize(asset.skeleton.joint_count());
  for (size_t j = 0; j < asset.joint_of_node.size(); ++j) asset.joint_of_node[j] = int32_t(j);
  asset.clips.push_back(std::move(w1.clip));
  asset.meshes.push_back(std::move(w1.mesh));
  asset.primitives.push_back(io::SkinnedPrimitive{-1, 0, 0, 0, 0});  // no file node
  Scene s;
  s.file_name = "W5";
  s.fps = 30.0;
  s.models.push_back(std::move(asset));
  s.model_paths.emplace_back("W1");
  CharacterSpec spec;
  spec.name = "w1";
  spec.locomotion = {{0, 1.2}, {0, 3.0}};
  s.characters.push_back(make_character(s, spec));
  CrowdSpec crowd;
  crowd.character = 0;
  crowd.count = count;
  crowd.seed = 1;
  crowd.area = {200.0, 200.0};
  crowd.path_points = 6;
  crowd.cruise = {0.8, 3.5};
  crowd.speed = {0.8, 1.0, 1.0, Ramp::Sine};
  s.crowd = crowd;
  s.crowd_first = 0;
  generate_crowd(crowd, s.agents);
  s.camera = Camera{{0.0, 40.0, -120.0}, {0.0, 0.0, 0.0}, 40.0};
  return s;
}

}  // namespace vkskin::scene
