// SPDX-License-Identifier: MIT
// vkskin: command-line front end (CLI11). See docs/cli.md "Command line".
#include "app/commands.hpp"
#include "app/common.hpp"
#include "app/output.hpp"
#include "app/parse.hpp"

#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"
#include "vkskin/version.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>

using namespace vkskin::app;
using vkskin::Error;
using vkskin::ErrorCode;

namespace {

// Numbers arrive as text and are read by app/parse.hpp: CLI11's conversions are lenient.
struct NumberTexts {
  std::optional<std::string> time, instances, frames, check, bench_frames, warmup, seed, chunk_instances;
  std::optional<std::string> snapshot_time, snapshot_size, snapshot_camera;
  std::optional<std::string> bake_frames, bake_shard, snapshot_frame, snapshot_frames;
  std::optional<std::string> eval_frame, scene_frames, scene_check;
};

void add_device_options(CLI::App* cmd, DeviceArgs& device) {
  cmd->add_option("--device", device.device, "Vulkan device: index or name substring (default: $VKSKIN_DEVICE, else a GPU, else lavapipe)");
  cmd->add_flag("--validate", device.validation, "Enable the Khronos validation layer; any message is an error");
}

// An index is read strictly (no leading zeros, in range); a name is passed on as it is.
void check_device(const DeviceArgs& device) {
  if (looks_like_index(device.device)) parse_count(device.device, "--device", 0, UINT32_MAX);
  const char* env = std::getenv("VKSKIN_DEVICE");
  if (device.device.empty() && env != nullptr && looks_like_index(env)) parse_count(env, "VKSKIN_DEVICE", 0, UINT32_MAX);
}

void check_file_given(CLI::App* cmd, const std::string& file) {
  if (cmd->count("FILE") > 0 && file.empty()) throw Error("\"\"", "FILE: the file name is empty");
}

const std::map<std::string, Backend> kBackends = {{"cpu", Backend::Cpu}, {"gpu", Backend::Gpu}};

int run(int argc, char** argv) {
  CLI::App app{"vkskin: skeletal animation and skinning on Vulkan compute, with a CPU reference"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("vkskin ") + vkskin::kVersion);
  NumberTexts numbers;

  InfoArgs info;
  CLI::App* info_cmd = app.add_subcommand("info", "Skeletons, clips and meshes of a glTF/BVH file");
  info_cmd->add_option("FILE", info.file, "glTF (.gltf/.glb) or BVH file")->required();

  EvalArgs eval;
  CLI::App* eval_cmd = app.add_subcommand("eval", "One pose of a file as JSON (SPEC section 4)");
  eval_cmd->add_option("FILE", eval.file, "glTF (.gltf/.glb) or BVH file")->required();
  CLI::Option* clip_opt = eval_cmd->add_option("--clip", eval.clip, "Animation index or name (default 0)");
  eval_cmd
      ->add_option("--layer", eval.layers,
                   "A layer of a pose stack (SPEC 9), repeatable, at most 8: CLIP[@TIME][*WEIGHT][+additive][~MASKJOINT] "
                   "(TIME defaults to --time, WEIGHT to 1; ~MASKJOINT: that joint's subtree only); either backend")
      ->allow_extra_args(false)
      ->excludes(clip_opt);
  eval_cmd->add_option("--ik", eval.ik,
                       "IK requests (SPEC 13, docs/ik.md): {\"ik\": [{\"type\": \"two_bone\"|\"aim\", ...}]}, applied "
                       "in order to the pose (of --clip or the --layer stack); the output adds \"ik\": [{\"reached\"}]");
  eval_cmd->add_option("--time", numbers.time, "Time in seconds (clamped to the clip); required except for a scene")
      ->allow_extra_args(false);
  eval_cmd->add_option("--frame", numbers.eval_frame, "Scene frame (FILE a .json scene, SPEC 10): time = frame / fps");
  eval_cmd->add_option("--agents", eval.agents, "Scene agents A:B (half-open; default all)");
  eval_cmd->add_option("--backend", eval.backend, "cpu or gpu (default gpu)")
      ->transform(CLI::CheckedTransformer(kBackends, CLI::ignore_case));
  eval_cmd->add_option("--out", eval.out, "Write the JSON here instead of stdout (a regular file; see docs/cli.md)");
  eval_cmd->add_flag("--dqs", eval.dual_quaternion, "Dual quaternion skinning instead of linear blend");
  add_device_options(eval_cmd, eval.device);

  CrowdArgs crowd;
  CLI::App* crowd_cmd = app.add_subcommand("crowd", "Evaluate a crowd for several frames and report throughput");
  crowd_cmd->add_option("FILE", crowd.file, "glTF/BVH file (default: the built-in W1 character)");
  crowd_cmd->add_option("--instances", numbers.instances, "Number of characters, 1 to 4194304 (default 1024)");
  crowd_cmd->add_option("--frames", numbers.frames, "Frames to evaluate, 1 to 1048576 (default 60)");
  crowd_cmd->add_option("--backend", crowd.backend, "gpu or cpu (default gpu)")
      ->transform(CLI::CheckedTransformer(kBackends, CLI::ignore_case));
  crowd_cmd->add_option("--clip", crowd.clip, "Animation index or name (default 0)");
  crowd_cmd->add_option("--layer", crowd.layers,
                        "A layer stack (SPEC 9) for every character, as eval's --layer; character c at frame k "
                        "samples layer times TIME + 0.37 c + k / 60, looping")
      ->excludes("--clip");
  crowd_cmd->add_flag("--dqs", crowd.dual_quaternion, "Dual quaternion skinning instead of linear blend");
  crowd_cmd->add_flag("--json", crowd.json, "Print the summary as one JSON object");
  crowd_cmd->add_option("--out", crowd.out, "Write the last frame's skinned vertices (binary, see docs/cli.md)");
  crowd_cmd->add_option("--check", numbers.check, "Instances of the last frame checked against the CPU reference (default 8, 0 = none)");
  add_device_options(crowd_cmd, crowd.device);

  SceneArgs scene;
  CLI::App* scene_cmd = app.add_subcommand("scene", "Run a scene (SPEC 10): agents along paths, throughput, foot slide, GPU-vs-CPU check");
  scene_cmd->add_option("FILE", scene.file, "Scene file (.json, vkskin-scene/1)")->required();
  scene_cmd->add_option("--frames", numbers.scene_frames, "Frames from frame 0, 1 to 1048576 (default: 10 s of the scene)");
  scene_cmd->add_option("--backend", scene.backend, "gpu or cpu (default gpu)")
      ->transform(CLI::CheckedTransformer(kBackends, CLI::ignore_case));
  scene_cmd->add_option("--check", numbers.scene_check, "Agents of the last frame checked against the CPU reference (default 8, 0 = none)");
  scene_cmd->add_flag("--json", scene.json, "Print the summary as one JSON object");
  scene_cmd->add_option("--out", scene.out, "Write the last frame's skinned vertices (binary, the crowd --out layout)");
  scene_cmd->add_flag("--no-cull", scene.no_cull, "GPU: skin every agent (default: frustum culling with the scene's camera)");
  add_device_options(scene_cmd, scene.device);

  ConformArgs conform;
  CLI::App* conform_cmd = app.add_subcommand("conform", "GPU vs CPU reference error report (SPEC section 6)");
  conform_cmd->add_option("FILE", conform.file, "glTF/BVH file (default: the built-in W1 character)");
  conform_cmd->add_option("--clip", conform.clip, "Animation index or name (default: every animation)");
  conform_cmd->add_flag("--dqs", conform.dual_quaternion, "Dual quaternion skinning instead of linear blend");
  conform_cmd->add_option("--layer", conform.layers, "A layer stack (SPEC 9), as eval's --layer, repeatable")->excludes("--clip");
  conform_cmd->add_option("--layers", conform.layers_mode, "random: random layer stacks (SPEC 9) instead of clips")
      ->check(CLI::IsMember({"random"}))->excludes("--clip")->excludes("--layer");
  conform_cmd->add_option("--ik", conform.ik,
                          "IK requests (SPEC 13) on every clip case: FILE.json (eval's --ik format), or random: "
                          "reachable and unreachable two_bone targets on every chain and aims, seeded by --seed")
      ->excludes("--layer")->excludes("--layers");
  conform_cmd->add_option("--seed", numbers.seed, "Seed of --layers random (default 1)");
  add_device_options(conform_cmd, conform.device);

  BenchArgs bench;
  CLI::App* bench_cmd = app.add_subcommand("bench", "Benchmark workloads W1, W2, W3, W4, W5, W6 (SPEC sections 5, 7, 12 and 14)");
  bench_cmd->add_flag("--json", bench.json, "Print one JSON object (SPEC section 7) instead of the table");
  bench_cmd->add_option("--frames", numbers.bench_frames, "Measured frames per workload, 1 to 10000 (default 7)");
  bench_cmd->add_option("--warmup", numbers.warmup, "Warm-up frames per workload, discarded, 0 to 10000 (default 2)");
  bench_cmd->add_option("--workloads", bench.workloads, "Comma-separated subset of W1,W2,W3,W4,W5,W6 (default W1,W2,W3,W4,W6; W5, the 10,000-agent scene with culling, takes minutes on lavapipe)");
  bench_cmd->add_option("--w3-model", bench.w3_model, "Model of W3 (default: data/models/CesiumMan.glb)");
  const std::map<std::string, vkskin::gpu::ComposeScheme> schemes = {{"lane", vkskin::gpu::ComposeScheme::InstancePerLane},
                                                             {"lane-two-pass", vkskin::gpu::ComposeScheme::InstancePerLaneTwoPass},
                                                             {"workgroup", vkskin::gpu::ComposeScheme::WorkgroupPerInstance}};
  bench_cmd->add_option("--compose", bench.compose, "Pose scheme: lane (default), lane-two-pass or workgroup")
      // No mapping in the help: CLI11 would print the uint8_t enum values as raw bytes (NUL, ^A, ^B).
      ->transform(CLI::CheckedTransformer(schemes, CLI::ignore_case).description(""));
  bench_cmd->add_flag("--dqs", bench.dual_quaternion, "Dual quaternion skinning instead of linear blend");
  bench_cmd->add_option("--chunk-instances", numbers.chunk_instances, "Instances per skinning thread, 1 to 16 (default 16), to compare");
  // The child process whose spawn-to-exit time is cold_start_ms; not for users.
  bench_cmd->add_flag("--cold-start-child", bench.cold_start_child)->group("");
  add_device_options(bench_cmd, bench.device);

  SnapshotArgs snapshot;
  bool snapshot_no_grid = false;
  CLI::App* snapshot_cmd = app.add_subcommand("snapshot", "Draw one pose of a model to a PNG (SPEC section 11)");
  snapshot_cmd->add_option("FILE", snapshot.file, "glTF (.gltf/.glb) file with a skinned mesh, or a scene (.json)")->required();
  snapshot_cmd->add_option("--frame", numbers.snapshot_frame, "Scene frame N (default 0)");
  snapshot_cmd->add_option("--frames", numbers.snapshot_frames, "Scene frames A:B, half-open: one NAME_%04d.png each")->excludes("--frame");
  snapshot_cmd->add_option("--clip", snapshot.clip, "Animation index or name (default 0)");
  snapshot_cmd->add_option("--time", numbers.snapshot_time, "Time in seconds (clamped to the clip; default 0)")->allow_extra_args(false);
  snapshot_cmd->add_option("--size", numbers.snapshot_size, "Picture size WIDTHxHEIGHT (default 1280x720)");
  snapshot_cmd->add_option("--camera", numbers.snapshot_camera, "Camera ex,ey,ez:tx,ty,tz (default: frames every instance)");
  snapshot_cmd->add_option("--out", snapshot.out, "PNG file to write (default: FILE's stem + .png here)");
  snapshot_cmd->add_flag("--dqs", snapshot.dual_quaternion, "Dual quaternion skinning instead of linear blend");
  snapshot_cmd->add_flag("--no-grid", snapshot_no_grid, "Leave out the ground grid");
  add_device_options(snapshot_cmd, snapshot.device);

  MergeArgs merge;
  CLI::App* merge_cmd = app.add_subcommand("merge", "Join bake shards into the unsharded file (SPEC section 11)");
  merge_cmd->add_option("SHARDS", merge.shards, "Shard .glb files of one bake, any order")->required();
  merge_cmd->add_option("--out", merge.out, "The merged .glb")->required();

  BakeArgs bake;
  CLI::App* bake_cmd = app.add_subcommand("bake", "Bake a scene's agents into one glTF binary (SPEC section 11)");
  bake_cmd->add_option("SCENE", bake.file, "Scene file (.json, vkskin-scene/1)")->required();
  bake_cmd->add_option("--out", bake.out, "The .glb to write")->required();
  bake_cmd->add_option("--frames", numbers.bake_frames, "Frames A:B, half-open (default: 0 to the scene's last frame)");
  bake_cmd->add_option("--shard", numbers.bake_shard, "Bake shard I of N only (agents floor(I A / N) to floor((I + 1) A / N))");

  const std::set<std::string> commands = {"info", "eval", "crowd", "scene", "conform", "bench", "snapshot", "merge", "bake"};
  if (argc > 1 && argv[1][0] != '-' && commands.count(argv[1]) == 0) {
    return report_error(std::string("command line: '") + vkskin::printable(argv[1]) +
                        "': unknown command (info, eval, crowd, scene, conform, bench, snapshot, merge, bake; see --help)");
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    app.exit(e);
    close_stdout();
    return 0;
  } catch (const CLI::CallForAllHelp& e) {
    app.exit(e);
    close_stdout();
    return 0;
  } catch (const CLI::CallForVersion& e) {
    app.exit(e);
    close_stdout();
    return 0;
  } catch (const CLI::ParseError& e) {
    return report_error(std::string("command line: ") + e.what());
  }

  // Strict numbers (SPEC section 8), in the ranges the commands support.
  if (numbers.time) eval.time = parse_time(*numbers.time, "--time");
  eval.time_given = numbers.time.has_value();
  if (numbers.eval_frame) eval.frame = parse_count(*numbers.eval_frame, "--frame", 0, UINT32_MAX - 1);
  if (numbers.scene_frames) scene.frames = uint32_t(parse_count(*numbers.scene_frames, "--frames", 1, 1u << 20));
  if (numbers.scene_check) scene.check_agents = uint32_t(parse_count(*numbers.scene_check, "--check", 0, 1u << 22));
  if (numbers.instances) crowd.instances = uint32_t(parse_count(*numbers.instances, "--instances", 1, 1u << 22));
  if (numbers.frames) crowd.frames = uint32_t(parse_count(*numbers.frames, "--frames", 1, 1u << 20));
  if (numbers.seed) conform.seed = uint32_t(parse_count(*numbers.seed, "--seed", 0, UINT32_MAX));
  if (numbers.check) crowd.check_instances = uint32_t(parse_count(*numbers.check, "--check", 0, 1u << 22));
  if (numbers.bench_frames) bench.frames = uint32_t(parse_count(*numbers.bench_frames, "--frames", 1, 10000));
  if (numbers.warmup) bench.warmup = uint32_t(parse_count(*numbers.warmup, "--warmup", 0, 10000));
  if (numbers.chunk_instances) bench.chunk_instances = uint32_t(parse_count(*numbers.chunk_instances, "--chunk-instances", 1, 16));
  if (numbers.snapshot_time) snapshot.time = parse_time(*numbers.snapshot_time, "--time");
  snapshot.time_given = numbers.snapshot_time.has_value();
  if (numbers.snapshot_frame) snapshot.frame = parse_count(*numbers.snapshot_frame, "--frame", 0, kMaxBakeFrames - 1);
  if (numbers.snapshot_frames) {
    snapshot.frames.emplace();
    parse_frame_range(*numbers.snapshot_frames, snapshot.frames->first, snapshot.frames->second);
    if (snapshot.frames->second - snapshot.frames->first > kMaxSnapshotFrames) {
      throw Error("command line: --frames", "'" + *numbers.snapshot_frames + "': at most " +
                                                std::to_string(kMaxSnapshotFrames) + " pictures per command", ErrorCode::Limit);
    }
  }
  if (numbers.snapshot_size) parse_size(*numbers.snapshot_size, snapshot.width, snapshot.height);
  if (numbers.snapshot_camera) snapshot.camera = parse_camera(*numbers.snapshot_camera);
  snapshot.grid = !snapshot_no_grid;
  if (numbers.bake_frames) {
    bake.frames.emplace();
    parse_frame_range(*numbers.bake_frames, bake.frames->first, bake.frames->second);
  }
  if (numbers.bake_shard) parse_shard(*numbers.bake_shard, bake.shard_index, bake.shard_count);
  for (const DeviceArgs* d : {&eval.device, &crowd.device, &scene.device, &conform.device, &bench.device, &snapshot.device}) check_device(*d);
  check_file_given(info_cmd, info.file);
  check_file_given(eval_cmd, eval.file);
  check_file_given(crowd_cmd, crowd.file);
  check_file_given(scene_cmd, scene.file);
  // --time is required for a model; a scene takes --frame instead (run_eval_scene checks both).
  if (eval_cmd->parsed() && !is_scene_file(eval.file) && !eval.time_given) {
    return report_error("command line: --time is required");
  }
  check_file_given(conform_cmd, conform.file);
  check_file_given(snapshot_cmd, snapshot.file);
  if (bake_cmd->count("SCENE") > 0 && bake.file.empty()) throw Error("\"\"", "SCENE: the file name is empty");

  int status = kExitError;
  if (info_cmd->parsed()) status = run_info(info);
  if (eval_cmd->parsed()) status = run_eval(eval);
  if (crowd_cmd->parsed()) status = run_crowd(crowd);
  if (scene_cmd->parsed()) status = run_scene(scene);
  if (conform_cmd->parsed()) status = run_conform(conform);
  if (bench_cmd->parsed()) status = run_bench(bench);
  if (snapshot_cmd->parsed()) status = run_snapshot(snapshot);
  if (merge_cmd->parsed()) status = run_merge(merge);
  if (bake_cmd->parsed()) status = run_bake(bake);
  // A command that printed its result but could not deliver it failed (full disk, closed pipe).
  if (status == 0) close_stdout();
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  reserve_standard_streams();
  install_signal_handlers();
  try {
    return run(argc, argv);
  } catch (...) {
    // Errors raised here name their own item (an option, or the file).
    return report_exception("command line", false);
  }
}
