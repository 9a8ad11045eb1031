// SPDX-License-Identifier: MIT
// A scene (SPEC 10): characters (a model with its locomotion blend space) and agents moving along
// paths, as plain data after loading. load_scene() reads and checks a `vkskin-scene/1` file,
// loads every model it names (once per file) and resolves every name to an index; from then on
// nothing is looked up by name and nothing can fail by name.
//
// File format decisions beyond SPEC 10 (docs/scenes.md, "Scenes"): every object is closed (an unknown
// key is an error) and keys appear once; required: `format`, `fps`, `characters` (at least one),
// and `agents` and/or `crowd` (at least one agent in all); a character's `model` and `locomotion`;
// an agent's `character`, `path` and `speed` (with `cruise`); a path's `type` and `points`.
// Defaults: character `forward` [0, 0, 1], `scale` 1, no `idle`, no `feet` (required when a
// locomotion speed is `auto`); agent `start` 0, `phase` 0, `end` "stop", no `layers`; path
// `closed` false; speed `ease_in` 0, `ease_out` 0, `ramp` "linear"; layer `weight` 1, `speed` 1,
// `wrap` "clamp", `mode` "normal", no mask, reference as SPEC 9; crowd see crowd.hpp.
// Clips and joints are named by their name (a clip also by its index, a JSON integer).
#pragma once

#include "vkskin/io/asset.hpp"
#include "vkskin/model/layers.hpp"
#include "vkskin/scene/ik_spec.hpp"
#include "vkskin/scene/limits.hpp"
#include "vkskin/scene/locomotion.hpp"
#include "vkskin/scene/motion.hpp"
#include "vkskin/scene/path.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vkskin::scene {

/// Bounds that keep a scene's memory and the per-frame work proportional to the file.
/// Explicit agents + crowd; memory is held to SPEC 10's budget (limits.hpp) as well.
inline constexpr size_t kMaxAgents = 2 * kMaxCrowdCount;
inline constexpr size_t kMaxAgentLayers = kMaxLayers - 2;  ///< 2 slots are the locomotion blend
inline constexpr uint64_t kMaxSceneFileBytes = 64ull << 20;

struct Character {
  std::string name;
  uint32_t model = 0;            ///< index into Scene::models
  glm::dvec3 forward{0, 0, 1};   ///< model space, as given
  glm::dvec2 forward_xz{0, 1};   ///< its horizontal part, normalized (heading)
  double scale = 1.0;
  BlendSpace locomotion;         ///< sorted by speed; `auto` speeds measured (times scale)
  std::vector<uint32_t> feet;    ///< skeleton joints
  double height = 0.0;           ///< character_height() of the skeleton, model units
  std::vector<JointMask> masks;  ///< the masks its agents' layers use (Layer::mask indexes this)
  std::vector<LayerReference> references;  ///< its agents' layers' explicit references (Layer::reference indexes this)
  std::optional<FootLock> foot_lock;  ///< SPEC 13 (scene/foot_lock.hpp); off by default
};

struct Agent {
  uint32_t character = 0;
  double start = 0.0;
  double phase = 0.0;  ///< p_0 in [0, 1)
  EndMode end = EndMode::Stop;
  Path path;
  SpeedSpec speed;
  MotionProfile motion;       ///< the speed resolved against the path
  std::vector<Layer> layers;  ///< agent layers (clip / mask / reference indices into the character's model / masks / references)
  std::optional<LookAt> look_at;  ///< SPEC 13 (scene/foot_lock.hpp)
};

struct Camera {
  glm::dvec3 eye{0.0};
  glm::dvec3 target{0.0};
  double fov_y_deg = 40.0;
};

struct CrowdSpec {
  uint32_t character = 0;
  size_t count = 0;
  uint64_t seed = 0;
  glm::dvec2 area{0.0};   ///< [w, d], centred on the origin
  size_t path_points = 6;
  glm::dvec2 cruise{1.0, 1.0};  ///< [lo, hi]
  PathType path_type = PathType::CatmullRom;
  SpeedSpec speed;              ///< ease_in / ease_out / ramp of every crowd agent (cruise drawn)
  EndMode end = EndMode::Stop;
  /// SPEC 13: every crowd agent's look-at (docs/ik.md); with look_at_next, crowd agent i looks at
  /// crowd agent (i + 1) mod count, else at look_at's point or file agent.
  std::optional<LookAt> look_at;
  bool look_at_next = false;  ///< the crowd's look-at target is "next"
};

struct Scene {
  std::string file_name;  ///< base name, for messages
  double fps = 30.0;
  std::vector<std::filesystem::path> model_paths;  ///< as resolved, parallel to models
  std::vector<io::Asset> models;
  std::vector<Character> characters;
  std::vector<Agent> agents;  ///< the file's agents, then the crowd's
  size_t crowd_first = 0;     ///< index of the first crowd agent (= agents.size() without a crowd)
  std::optional<CrowdSpec> crowd;
  std::optional<Camera> camera;
  std::vector<io::SourceFile> sources;  ///< load_scene: the scene file, then every model's sources
};

/// Reads, checks and loads a scene file; model paths resolve against its folder. Throws
/// vkskin::Error whose item begins with the file's base name ("plaza.json: agents[12].path.points:
/// needs at least 2 points"); errors of a model name the model file instead ("Fox.glb: ...").
Scene load_scene(const std::filesystem::path& path);

/// The same from text; base_dir is the folder model paths resolve against.
Scene parse_scene(std::string_view text, const std::string& file_name, const std::filesystem::path& base_dir);

/// Scene time of frame n: n / fps.
inline double frame_time(const Scene& scene, uint64_t frame) { return double(frame) / scene.fps; }

/// Throws vkskin::Error("<scene>: <what> N", ...) for a frame beyond SPEC 10's limit (kMaxFrame).
void check_frame(const Scene& scene, uint64_t frame, const std::string& what = "frame");

}  // namespace vkskin::scene
