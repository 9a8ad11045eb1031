// SPDX-License-Identifier: MIT
// The vkskin subcommands. Each returns the process exit status; errors are printed by
// report_error (one line, SPEC section 8). main() has parsed every number strictly (app/parse.hpp)
// and closes stdout, checking it, after a command succeeded.
#pragma once

#include "vkskin/gpu/evaluator.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace vkskin::io {
struct Asset;
}

namespace vkskin::scene {
struct Scene;
}

namespace vkskin::app {

enum class Backend { Cpu, Gpu };

struct DeviceArgs {
  std::string device;       // --device, else VKSKIN_DEVICE, else the default choice
  bool validation = false;  // --validate: Khronos validation layer, messages on stderr
};

struct InfoArgs {
  std::string file;
};
int run_info(const InfoArgs& args);
// What eval checks of a pose (SPEC 8: finite, float32-representable world matrices, skinning
// matrices and vertices), on the rest pose: info validates as eval does. Throws vkskin::Error.
void check_rest_pose(const io::Asset& asset, const std::string& file);

struct EvalArgs {
  std::string file;
  std::optional<std::string> clip;
  std::vector<std::string> layers;  // --layer SPEC..., a layer stack (SPEC 9) instead of --clip
  std::optional<std::string> ik;    // --ik FILE.json: IK requests (SPEC 13) applied to the pose
  double time = 0.0;
  Backend backend = Backend::Gpu;
  std::optional<std::string> out;  // none: stdout
  bool dual_quaternion = false;
  DeviceArgs device;
  // A scene file (SPEC 10, FILE ending in .json): --frame N [--agents A:B] instead of --time.
  bool time_given = false;
  std::optional<uint64_t> frame;
  std::optional<std::string> agents;  // "A:B", half-open
};
int run_eval(const EvalArgs& args);
bool is_scene_file(const std::string& file);  // a .json file: eval reads it as a scene
int run_eval_scene(const EvalArgs& args);     // cmd_scene.cpp

struct SceneArgs {
  std::string file;
  std::optional<uint32_t> frames;  // default: 10 s of the scene's frames
  Backend backend = Backend::Gpu;
  uint32_t check_agents = 8;  // GPU-vs-CPU check of this many agents of the last frame
  bool json = false;
  std::optional<std::string> out;  // last frame's skinned vertices, the `crowd --out` layout
  bool no_cull = false;  // GPU: culling is on with the scene's camera unless this is set (or no camera)
  DeviceArgs device;
};
int run_scene(const SceneArgs& args);

struct CrowdArgs {
  std::string file;  // empty: the built-in W1 character
  uint32_t instances = 1024;
  uint32_t frames = 60;
  Backend backend = Backend::Gpu;
  std::optional<std::string> clip;
  std::vector<std::string> layers;  // --layer SPEC...: one stack for every character (SPEC 9)
  bool dual_quaternion = false;
  bool json = false;
  std::optional<std::string> out;  // last frame's skinned vertices (binary, docs/cli.md "crowd --out")
  uint32_t check_instances = 8;  // GPU-vs-CPU check on this many instances of the last frame
  DeviceArgs device;
};
int run_crowd(const CrowdArgs& args);

struct ConformArgs {
  std::string file;  // empty: W1
  std::optional<std::string> clip;
  std::vector<std::string> layers;  // --layer SPEC...: that stack (SPEC 9) at the clip's conformance times
  std::optional<std::string> layers_mode;  // --layers random: random stacks
  uint32_t seed = 1;                       // --seed of --layers random (and of --ik random)
  std::optional<std::string> ik;           // --ik FILE.json | random: IK requests (SPEC 13) on every clip case
  bool dual_quaternion = false;
  DeviceArgs device;
};
int run_conform(const ConformArgs& args);

struct BenchArgs {
  bool json = false;
  uint32_t frames = 7;   // measured frames per workload
  uint32_t warmup = 2;   // frames run first and discarded
  std::string workloads = "W1,W2,W3,W4,W6";  // W5 (the scene crowd, SPEC 12) on request
  std::string w3_model;  // empty: data/models/CesiumMan.glb of the source tree
  gpu::ComposeScheme compose = gpu::ComposeScheme::InstancePerLane;  // --compose, to compare schemes
  uint32_t chunk_instances = 16;  // --chunk-instances: gpu::EvaluatorOptions::chunk_instances
  bool dual_quaternion = false;
  bool cold_start_child = false;  // hidden: the child process that cold_start_ms times
  DeviceArgs device;
};
int run_bench(const BenchArgs& args);

// --camera ex,ey,ez:tx,ty,tz: six strict decimal numbers; eye == target is an error.
struct CameraText {
  double eye[3], target[3];
};
CameraText parse_camera(const std::string& text);

inline constexpr uint64_t kMaxSnapshotFrames = 100000;  // pictures of one `snapshot --frames`
struct SnapshotArgs {
  std::string file;
  std::optional<std::string> clip;
  double time = 0.0;
  uint32_t width = 1280, height = 720;
  std::optional<CameraText> camera;  // none: framing every instance
  std::optional<std::string> out;     // none: <file stem>.png in the current folder
  bool dual_quaternion = false;
  bool grid = true;  // --no-grid clears it
  DeviceArgs device;
  // A scene (.json): --frame N (default 0) or --frames A:B (name_%04d.png each); not --clip/--time.
  bool time_given = false;
  std::optional<uint64_t> frame;
  std::optional<std::pair<uint64_t, uint64_t>> frames;
};
int run_snapshot(const SnapshotArgs& args);
int run_scene_snapshot(const SnapshotArgs& args);  // run_snapshot of a .json file (scene_snapshot.cpp)
// --size WxH: two decimal integers >= 1 (the device's limit is checked by the renderer).
void parse_size(const std::string& text, uint32_t& width, uint32_t& height);

struct MergeArgs {
  std::vector<std::string> shards;  // bake shard files (vkskin bake --shard I/N), any order
  std::string out;
};
int run_merge(const MergeArgs& args);

// Frames of one bake at most (a bake holds every key in memory; docs/bake.md "Baked files").
inline constexpr uint64_t kMaxBakeFrames = uint64_t(1) << 20;
struct BakeArgs {
  std::string file;  // the scene (.json)
  std::string out;
  std::optional<std::pair<uint64_t, uint64_t>> frames;  // --frames A:B; none: 0 to default_bake_end
  uint32_t shard_index = 0, shard_count = 1;            // --shard I/N
};
int run_bake(const BakeArgs& args);
// --frames A:B: decimal integers, 0 <= A < B <= kMaxBakeFrames.
void parse_frame_range(const std::string& text, uint64_t& begin, uint64_t& end);
// --shard I/N: N in 1..kMaxAgents, I in 0..N-1.
void parse_shard(const std::string& text, uint32_t& index, uint32_t& count);
// One past the scene's last frame: the frame after every agent has arrived (docs/scenes.md).
uint64_t default_bake_end(const scene::Scene& scene);

}  // namespace vkskin::app
