// SPDX-License-Identifier: MIT
// vkskin bench: the SPEC section 5 workloads W1, W2 and W3 on the GPU with medians/min/max per
// stage, the CPU reference's time for the same work, the conventional baseline kernel's skin time
// on W1 and the cold start of a fresh process (SPEC section 7 keys).
//
// Measurement rules (also in the printed table and the JSON):
// - frame_ms: host wall time of Evaluator::evaluate(), from its entry (batch checks and table
//   upload, then recording) until the fence signalled; stage_ms are GPU timestamps.
// - skinned_vertices_per_s: vertices of the frame / skin-stage GPU time; joints_per_s: joints of
//   the frame / frame_ms.
// - The CPU reference (double precision, one thread) is timed on kCpuInstancesTimed instances
//   spread evenly over the crowd, kCpuRepetitions times, each repetition scaled to the whole crowd.
// - The baseline kernel skins W1 from the CPU reference's skinning matrices of the last measured
//   frame; its runs alternate with the production frames so that both see the same machine load.
// - cold_start_ms: posix_spawn of this executable (hidden option --cold-start-child: context,
//   evaluator, W1 assets, one frame) until the child exited; median of kColdStartRuns runs after
//   one discarded run that warms Mesa's shader cache. cold_start_cold_cache_ms: one run with
//   MESA_SHADER_CACHE_DISABLE=true.
#include "app/commands.hpp"
#include "app/common.hpp"
#include "vkskin/runtime/evaluate.hpp"
#include "app/gpu_session.hpp"
#include "app/output.hpp"
#include "app/stats.hpp"
#include "app/workload_w4.hpp"
#include "app/workload_w5.hpp"
#include "app/workload_w6.hpp"

#include "vkskin/cpu/layers.hpp"
#include "vkskin/cpu/morph.hpp"
#include "vkskin/cpu/reference.hpp"
#include "vkskin/gpu/baseline_skinner.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

extern char** environ;

namespace vkskin::app {
namespace {

constexpr uint32_t kCpuInstancesTimed = 64;
constexpr uint32_t kCpuRepetitions = 5;
constexpr uint32_t kColdStartRuns = 3;
constexpr uint32_t kW1Instances = 1024, kW2Instances = 10000, kW3Instances = 1024;
constexpr uint32_t kChecked = 2;  // baseline vs production: first and last instance

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

nlohmann::ordered_json summary_json(const Summary& s) { return {{"median", s.median}, {"min", s.min}, {"max", s.max}}; }

enum class Workload { W1, W2, W3, W4, W5, W6 };
const char* name_of(Workload w) {
  return w == Workload::W1   ? "W1"
         : w == Workload::W2 ? "W2"
         : w == Workload::W3 ? "W3"
         : w == Workload::W4 ? "W4"
         : w == Workload::W5 ? "W5"
                             : "W6";
}

// "W1,W3" -> {W1, W3} in canonical order; anything else is a command-line error.
std::vector<Workload> parse_workloads(const std::string& list) {
  std::vector<Workload> out;
  size_t start = 0;
  while (start <= list.size()) {
    size_t end = list.find(',', start);
    if (end == std::string::npos) end = list.size();
    std::string item = list.substr(start, end - start);
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    for (char& c : item) c = char(std::toupper(static_cast<unsigned char>(c)));
    std::optional<Workload> w;
    if (item == "W1") w = Workload::W1;
    if (item == "W2") w = Workload::W2;
    if (item == "W3") w = Workload::W3;
    if (item == "W4") w = Workload::W4;
    if (item == "W5") w = Workload::W5;
    if (item == "W6") w = Workload::W6;
    if (!w) throw Error("command line: --workloads", "'" + item + "': unknown workload (W1, W2, W3, W4, W5, W6)");
    if (std::find(out.begin(), out.end(), *w) == out.end()) out.push_back(*w);
    start = end + 1;
  }
  std::sort(out.begin(), out.end());
  return out;
}

struct Series {
  std::vector<double> frame, sample, compose, skin, pose, upload, record, submit_wait, baseline_skin;
};

struct WorkloadResult {
  Workload workload = Workload::W1;
  std::string model;
  uint32_t characters = 0;
  size_t joints_per_instance = 0, vertices_per_instance = 0;
  bool skinned = false;
  Series gpu;
  std::vector<double> cpu_frame;
  uint64_t device_memory_bytes = 0;
  uint32_t passes = 0;
  bool dual_quaternion = false;
  std::optional<uint32_t> baseline_bindings;
  double baseline_max_position_difference = 0.0;  // vs the production output, kChecked instances
};

// W1's asset with W6's morph targets on every mesh (SPEC 14).
io::Asset w6_asset(io::Asset asset) {
  for (SkinnedMesh& m : asset.meshes) m = w6_mesh(m);
  return asset;
}

// Skinning matrices of every character's mesh `mesh` at frame `frame`, from the CPU reference.
std::vector<glm::mat4> reference_palettes(const io::Asset& asset, const Clip* clip, size_t mesh, uint32_t characters,
                                          uint32_t frame) {
  std::vector<glm::mat4> out;
  out.reserve(size_t(characters) * asset.meshes[mesh].skin_joints.size());
  for (uint32_t c = 0; c < characters; ++c) {
    const double t = clip ? w1_instance_time(c, frame, clip->duration) : 0.0;
    const cpu::LocalPose pose = cpu::sample_clip(asset.skeleton, clip, t, WrapMode::Clamp);
    const auto world = cpu::compose(asset.skeleton, pose, glm::dmat4(w1_instance_world(c, characters)));
    for (const glm::dmat4& m : cpu::skinning_matrices(asset.meshes[mesh], world)) out.push_back(glm::mat4(m));
  }
  return out;
}

// The CPU reference's time for one whole frame, scaled from kCpuInstancesTimed characters; with
// `layers`, W4's stacks (cpu::sample_layer_stack); with `morph`, W6's weights (morph, then skin).
std::vector<double> time_cpu_reference(const io::Asset& asset, const Clip* clip, uint32_t characters, bool skin,
                                       uint32_t frame, bool layers = false, bool morph = false) {
  std::vector<float> morph_weights;
  if (morph) w6_weights(characters, frame, clip ? clip->duration : 0.0, morph_weights);
  const std::vector<JointMask> masks = layers ? w4_masks(asset.skeleton) : std::vector<JointMask>{};
  const uint32_t timed = std::min(kCpuInstancesTimed, characters);
  // The meshes' input checks run once, as at an upload; each frame checks what it computes.
  std::vector<cpu::CheckedMesh> meshes;
  if (skin) {
    for (const SkinnedMesh& m : asset.meshes) meshes.emplace_back(m);
  }
  std::vector<double> frames;
  size_t sink = 0;  // keeps the work observable
  for (uint32_t rep = 0; rep < kCpuRepetitions; ++rep) {
    const auto start = Clock::now();
    for (uint32_t k = 0; k < timed; ++k) {
      const uint32_t c = uint32_t(uint64_t(k) * characters / timed);
      const double t = clip ? w1_instance_time(c, frame, clip->duration) : 0.0;
      const cpu::LocalPose pose = layers ? cpu::sample_layer_stack(asset.skeleton, asset.clips, masks,
                                                                    w4_stack(c, frame, clip->duration))
                                         : cpu::sample_clip(asset.skeleton, clip, t, WrapMode::Clamp);
      const auto world = cpu::compose(asset.skeleton, pose, glm::dmat4(w1_instance_world(c, characters)));
      sink += world.size();
      if (!skin) continue;
      for (const cpu::CheckedMesh& m : meshes) {
        if (morph) {
          const std::vector<double> w(morph_weights.begin() + size_t(c) * kW6Targets,
                                      morph_weights.begin() + size_t(c + 1) * kW6Targets);
          const cpu::MorphedVertices morphed = cpu::morph_vertices(m.mesh(), w);
          sink += m.linear_blend(cpu::skinning_matrices(m.mesh(), world), &morphed).positions.size();
          continue;
        }
        sink += m.linear_blend(cpu::skinning_matrices(m.mesh(), world)).positions.size();
      }
    }
    frames.push_back(ms_since(start) * double(characters) / timed);
  }
  if (sink == 0) frames.push_back(0.0);  // never: every skeleton has joints
  return frames;
}

WorkloadResult run_workload(vk::Context& ctx, Workload workload, const io::Asset& asset, uint32_t characters,
                            const BenchArgs& args) {
  WorkloadResult r;
  r.workload = workload;
  r.model = asset.file_name;
  r.characters = characters;
  r.joints_per_instance = asset.skeleton.joint_count();
  const bool layered = workload == Workload::W4;
  r.skinned = workload != Workload::W2 && !layered && !asset.meshes.empty();
  r.dual_quaternion = args.dual_quaternion;
  if (r.skinned) {
    for (const SkinnedMesh& m : asset.meshes) r.vertices_per_instance += m.vertex_count();
  }
  const std::optional<size_t> clip_index = resolve_clip(asset, std::nullopt);
  const Clip* clip = clip_index ? &asset.clips[*clip_index] : nullptr;

  // A fresh evaluator per workload, so that device_memory_bytes is this workload's alone.
  gpu::EvaluatorOptions evaluator_options;
  evaluator_options.compose = args.compose;
  evaluator_options.chunk_instances = args.chunk_instances;
  gpu::Evaluator evaluator(ctx, evaluator_options);
  const GpuAsset uploaded = upload_asset(evaluator, asset);
  const size_t per_character = r.skinned ? uploaded.meshes.size() : 1;
  std::vector<gpu::Instance> instances(size_t(characters) * per_character);
  for (uint32_t c = 0; c < characters; ++c) {
    for (size_t m = 0; m < per_character; ++m) {
      gpu::Instance& inst = instances[c * per_character + m];
      inst.skeleton = uploaded.skeleton;
      inst.clip = clip_index ? uploaded.clips[*clip_index] : kNoClip;
      inst.mesh = r.skinned ? uploaded.meshes[m] : kNoMesh;
      inst.world = w1_instance_world(c, characters);
      if (workload == Workload::W6) inst.morph_first = c * kW6Targets;
    }
  }
  std::vector<float> morph_weights;  // W6: per character kW6Targets, rewritten each frame
  // W4: a stack of 4 layer records per character (instance c: records 4c .. 4c + 3).
  std::vector<Layer> layers;
  MaskId mask_ids[2] = {};
  if (layered) {
    const std::vector<JointMask> masks = w4_masks(asset.skeleton);
    for (int k = 0; k < 2; ++k) mask_ids[k] = evaluator.add_mask(uploaded.skeleton, masks[k]);
    layers.resize(size_t(characters) * kW4LayersPerCharacter);
    for (uint32_t c = 0; c < characters; ++c) {
      instances[c].layer_first = c * kW4LayersPerCharacter;
      instances[c].layer_count = kW4LayersPerCharacter;
    }
  }
  gpu::FrameOptions options;
  options.skin_vertices = r.skinned;
  if (args.dual_quaternion) options.skinning = gpu::SkinningMethod::DualQuaternion;
  const uint32_t total_frames = args.warmup + args.frames;
  const uint32_t last_frame = total_frames - 1;

  // The baseline is a linear-blend kernel: it is compared with the linear-blend production kernel.
  std::optional<gpu::BaselineSkinner> baseline;
  if (workload == Workload::W1 && !args.dual_quaternion) {
    baseline.emplace(ctx, asset.meshes[0]);
    baseline->set_palettes(reference_palettes(asset, clip, 0, characters, last_frame), characters);
    r.baseline_bindings = baseline->bindings();
  }

  for (uint32_t frame = 0; frame < total_frames; ++frame) {
    for (uint32_t c = 0; c < characters; ++c) {
      const float t = clip ? float(w1_instance_time(c, frame, clip->duration)) : 0.0f;
      for (size_t m = 0; m < per_character; ++m) instances[c * per_character + m].time = t;
    }
    if (layered) w4_records(uploaded.clips[*clip_index], mask_ids, characters, frame, clip->duration, layers);
    if (workload == Workload::W6) {
      w6_weights(characters, frame, clip ? clip->duration : 0.0, morph_weights);
      options.morph_weights = morph_weights;
    }
    const gpu::Status status = evaluator.evaluate(instances, layers, options);
    if (!status) throw Error(std::string(name_of(workload)) + ": gpu frame " + std::to_string(frame), gpu::describe(status));
    const double baseline_ms = baseline ? baseline->run() : 0.0;
    if (frame < args.warmup) continue;
    const gpu::FrameTimings& t = evaluator.timings();
    r.gpu.frame.push_back(t.wall_ms);
    r.gpu.sample.push_back(t.sample_ms);
    r.gpu.compose.push_back(t.compose_ms);
    r.gpu.skin.push_back(t.skin_ms);
    r.gpu.pose.push_back(t.sample_ms + t.compose_ms);
    r.gpu.upload.push_back(t.upload_ms);
    r.gpu.record.push_back(t.record_ms);
    r.gpu.submit_wait.push_back(t.submit_wait_ms);
    if (baseline) r.gpu.baseline_skin.push_back(baseline_ms);
  }
  r.device_memory_bytes = evaluator.device_memory_bytes();
  r.passes = evaluator.timings().passes;

  if (baseline) {
    // Both kernels skinned the last frame's poses: they must agree, or the comparison is void.
    for (uint32_t k = 0; k < kChecked; ++k) {
      const uint32_t c = k == 0 ? 0 : characters - 1;
      const gpu::SkinnedOutput production = evaluator.skinned_vertices(c * uint32_t(per_character));
      const gpu::BaselineVertices base = baseline->readback(c);
      for (size_t v = 0; v < base.positions.size(); ++v) {
        const glm::vec3 d = glm::abs(base.positions[v] - production.positions[v]);
        r.baseline_max_position_difference =
            std::max(r.baseline_max_position_difference, double(std::max({d.x, d.y, d.z})));
      }
    }
    const double tolerance = 2.0 * 2e-5 * bbox_diagonal(asset.meshes[0]);  // both within SPEC 6 of the reference
    if (!(r.baseline_max_position_difference <= tolerance)) {
      throw Error("W1: baseline kernel", "output differs from the production kernel by " +
                                             std::to_string(r.baseline_max_position_difference));
    }
  }
  r.cpu_frame = time_cpu_reference(asset, clip, characters, r.skinned, last_frame, layered, workload == Workload::W6);
  return r;
}

// Runs `exe bench --cold-start-child` and returns spawn-to-exit milliseconds.
double spawn_cold_start_child(const BenchArgs& args, bool disable_shader_cache) {
  std::vector<std::string> words = {"vkskin", "bench", "--cold-start-child"};
  if (!args.device.device.empty()) words.insert(words.end(), {"--device", args.device.device});
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);

  const char* cache_variable = "MESA_SHADER_CACHE_DISABLE=";
  std::vector<std::string> env_strings;
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, cache_variable, std::strlen(cache_variable)) != 0) env_strings.emplace_back(*e);
  }
  if (disable_shader_cache) env_strings.push_back(std::string(cache_variable) + "true");
  std::vector<char*> envp;
  for (std::string& e : env_strings) envp.push_back(e.data());
  envp.push_back(nullptr);

  // The child's stdout would corrupt the parent's JSON; its stderr (errors) passes through.
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const auto start = Clock::now();
  const int spawned = posix_spawn(&pid, "/proc/self/exe", &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) throw Error("cold start: /proc/self/exe", std::string("posix_spawn failed: ") + std::strerror(spawned));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw Error("cold start", std::string("waitpid failed: ") + std::strerror(errno));
  }
  const double ms = ms_since(start);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw Error("cold start", "the child process failed (status " + std::to_string(status) + ")");
  }
  return ms;
}

int run_cold_start_child(const BenchArgs& args) {
  GpuSession session(args.device, "W1");
  const io::Asset asset = load_asset_or_w1("");
  const GpuAsset uploaded = upload_asset(session.evaluator(), asset);
  std::vector<gpu::Instance> instances(kW1Instances);
  for (uint32_t c = 0; c < kW1Instances; ++c) {
    instances[c].skeleton = uploaded.skeleton;
    instances[c].clip = uploaded.clips[0];
    instances[c].mesh = uploaded.meshes[0];
    instances[c].time = float(w1_instance_time(c, 0, asset.clips[0].duration));
    instances[c].world = w1_instance_world(c, kW1Instances);
  }
  const gpu::Status status = session.evaluator().evaluate(instances);
  if (!status) throw Error("W1: gpu frame 0", gpu::describe(status));
  return 0;
}

struct ColdStart {
  std::vector<double> warm_cache;
  double cold_cache = 0.0;
};

ColdStart measure_cold_start(const BenchArgs& args) {
  ColdStart cs;
  spawn_cold_start_child(args, false);  // fills Mesa's shader cache; discarded
  for (uint32_t k = 0; k < kColdStartRuns; ++k) cs.warm_cache.push_back(spawn_cold_start_child(args, false));
  cs.cold_cache = spawn_cold_start_child(args, true);
  return cs;
}

nlohmann::ordered_json workload_json(const WorkloadResult& r) {
  const Summary frame = summarize(r.gpu.frame);
  const Summary skin = summarize(r.gpu.skin);
  const Summary cpu = summarize(r.cpu_frame);
  const double joints = double(r.joints_per_instance) * r.characters;
  const double vertices = double(r.vertices_per_instance) * r.characters;
  nlohmann::ordered_json j;
  j["model"] = json_text(r.model);
  j["instances"] = r.characters;
  j["joints_per_instance"] = r.joints_per_instance;
  j["vertices_per_instance"] = r.vertices_per_instance;
  j["skinning"] = !r.skinned ? "none" : r.dual_quaternion ? "dual_quaternion" : "linear_blend";
  j["frame_ms"] = summary_json(frame);
  j["stage_ms"] = {{"sample", summary_json(summarize(r.gpu.sample))},
                   {"compose", summary_json(summarize(r.gpu.compose))},
                   {"skin", summary_json(skin)}};
  j["host_ms"] = {{"upload", summary_json(summarize(r.gpu.upload))},
                  {"record", summary_json(summarize(r.gpu.record))},
                  {"submit_wait", summary_json(summarize(r.gpu.submit_wait))}};
  j["joints_per_s"] = summary_json(rate_per_s(joints, frame));
  j["pose_stage_joints_per_s"] = summary_json(rate_per_s(joints, summarize(r.gpu.pose)));
  if (r.skinned) j["skinned_vertices_per_s"] = summary_json(rate_per_s(vertices, skin));
  if (r.baseline_bindings) {
    const Summary baseline = summarize(r.gpu.baseline_skin);
    j["baseline_skin_ms"] = summary_json(baseline);
    j["baseline_skinned_vertices_per_s"] = summary_json(rate_per_s(vertices, baseline));
    j["skin_speedup_vs_baseline"] = skin.median > 0.0 ? baseline.median / skin.median : 0.0;
    j["baseline_bindings"] = *r.baseline_bindings;
    j["baseline_max_position_difference"] = r.baseline_max_position_difference;
  }
  j["cpu_reference_frame_ms"] = summary_json(cpu);
  j["cpu_reference_instances_timed"] = std::min(kCpuInstancesTimed, r.characters);
  j["cpu_reference_repetitions"] = kCpuRepetitions;
  j["gpu_speedup_vs_cpu_reference"] = frame.median > 0.0 ? cpu.median / frame.median : 0.0;
  j["device_memory_bytes"] = r.device_memory_bytes;
  j["passes"] = r.passes;
  return j;
}

// The run's result of workload w, null when it did not run.
const WorkloadResult* find_result(const std::vector<WorkloadResult>& results, Workload w) {
  for (const WorkloadResult& r : results) {
    if (r.workload == w) return &r;
  }
  return nullptr;
}

// SPEC 12: W4's time per joint against W2's in the same run (both 10,000 x 64 joints).
std::optional<double> w4_ratio_to_w2(const std::vector<WorkloadResult>& results) {
  const WorkloadResult *w2 = find_result(results, Workload::W2), *w4 = find_result(results, Workload::W4);
  if (!w2 || !w4) return std::nullopt;
  const double per_joint_w2 = summarize(w2->gpu.frame).median / (double(w2->joints_per_instance) * w2->characters);
  const double per_joint_w4 = summarize(w4->gpu.frame).median / (double(w4->joints_per_instance) * w4->characters);
  return per_joint_w2 > 0.0 ? per_joint_w4 / per_joint_w2 : 0.0;
}

void add_w4_ratio(nlohmann::ordered_json& workloads, const std::vector<WorkloadResult>& results) {
  if (!workloads.contains("W4")) return;
  const std::optional<double> ratio = w4_ratio_to_w2(results);
  workloads["W4"]["layers_per_instance"] = kW4LayersPerCharacter;
  if (ratio) {
    workloads["W4"]["ratio_to_W2"] = *ratio;
  } else {
    workloads["W4"]["ratio_to_W2"] = nullptr;  // W2 not run
  }
}

// SPEC 14: W6's frame and skin stage against W1's in the same run (medians); nullopt without W1.
struct W6Ratio {
  double frame = 0.0, skin = 0.0;
};
std::optional<W6Ratio> w6_ratio_to_w1(const std::vector<WorkloadResult>& results) {
  const WorkloadResult *w1 = find_result(results, Workload::W1), *w6 = find_result(results, Workload::W6);
  if (!w1 || !w6) return std::nullopt;
  const auto ratio = [](const std::vector<double>& a, const std::vector<double>& b) {
    const double d = summarize(b).median;
    return d > 0.0 ? summarize(a).median / d : 0.0;
  };
  return W6Ratio{ratio(w6->gpu.frame, w1->gpu.frame), ratio(w6->gpu.skin, w1->gpu.skin)};
}

void add_w6_ratio(nlohmann::ordered_json& workloads, const std::vector<WorkloadResult>& results) {
  if (!workloads.contains("W6")) return;
  nlohmann::ordered_json& w6 = workloads["W6"];
  w6["morph_targets"] = kW6Targets;
  w6["nonzero_targets_per_instance"] = kW6ActiveTargets;
  if (const std::optional<W6Ratio> r = w6_ratio_to_w1(results)) {
    w6["frame_ratio_to_W1"] = r->frame;
    w6["skin_ratio_to_W1"] = r->skin;
  } else {
    w6["frame_ratio_to_W1"] = nullptr;  // W1 not run
    w6["skin_ratio_to_W1"] = nullptr;
  }
}

void print_table(const std::string& device, const BenchArgs& args, const ColdStart& cs,
                 const std::vector<WorkloadResult>& results) {
  std::printf("vkskin bench on %s: %u measured frames after %u warm-up frames; medians, min, max over the frames\n",
              printable(device).c_str(), args.frames, args.warmup);
  std::printf("%-4s %-46s %12s %12s %12s  %s\n", "", "per frame", "median", "min", "max", "unit");
  auto row = [](const char* w, const std::string& what, const Summary& s, double scale, const std::string& unit) {
    std::printf("%-4s %-46s %12.3f %12.3f %12.3f  %s\n", w, what.c_str(), s.median * scale, s.min * scale,
                s.max * scale, unit.c_str());
  };
  // One figure, not a distribution: printed in the median column.
  auto value = [](const char* w, const std::string& what, double v, const std::string& unit) {
    std::printf("%-4s %-46s %12.3f %12s %12s  %s\n", w, what.c_str(), v, "", "", unit.c_str());
  };
  const Summary warm = summarize(cs.warm_cache);
  row("", "cold start, Mesa shader cache warm", warm, 1.0, "ms (spawn to exit: context, evaluator, W1, 1 frame)");
  value("", "cold start, shader cache disabled", cs.cold_cache, "ms (1 run)");
  for (const WorkloadResult& r : results) {
    const char* w = name_of(r.workload);
    const double joints = double(r.joints_per_instance) * r.characters;
    const double vertices = double(r.vertices_per_instance) * r.characters;
    const Summary frame = summarize(r.gpu.frame), skin = summarize(r.gpu.skin), cpu = summarize(r.cpu_frame);
    std::string shape = std::to_string(r.characters) + " x " + std::to_string(r.joints_per_instance) + " joints";
    if (r.skinned) shape += " x " + std::to_string(r.vertices_per_instance) + " vertices, " + (args.dual_quaternion ? "DQS" : "LBS");
    else shape += r.workload == Workload::W4 ? ", pose only, 4 layers each" : ", pose only";
    std::printf("%-4s %s (model %s)\n", w, shape.c_str(), r.model.c_str());
    row(w, "frame (host wall, evaluate() call)", frame, 1.0, "ms");
    // gpu::FrameTimings: with the fused scheme "sample" is the sample + compose kernel and
    // "compose" the skinning matrices; otherwise composition and skinning matrices.
    const bool fused = args.compose == gpu::ComposeScheme::InstancePerLane;
    row(w, fused ? "  sample + compose, one kernel (GPU)" : "  sample (GPU timestamps)", summarize(r.gpu.sample), 1.0, "ms");
    row(w, fused ? "  skinning matrices (GPU)" : "  compose + skinning matrices (GPU)", summarize(r.gpu.compose), 1.0,
        "ms");
    if (r.skinned) row(w, "  skin (GPU timestamps)", skin, 1.0, "ms");
    row(w, "  host: upload (checks, tables)", summarize(r.gpu.upload), 1.0, "ms");
    row(w, "  host: record", summarize(r.gpu.record), 1.0, "ms");
    row(w, "  host: submit + wait", summarize(r.gpu.submit_wait), 1.0, "ms");
    row(w, "joints/s (per frame wall)", rate_per_s(joints, frame), 1e-6, "M/s");
    row(w, "joints/s (per sample + compose GPU time)", rate_per_s(joints, summarize(r.gpu.pose)), 1e-6, "M/s");
    if (r.skinned) row(w, "skinned vertices/s (per skin stage)", rate_per_s(vertices, skin), 1e-6, "M/s");
    if (r.baseline_bindings) {
      const Summary baseline = summarize(r.gpu.baseline_skin);
      row(w, "baseline kernel skin (GPU timestamps)", baseline, 1.0, "ms");
      row(w, "  baseline skinned vertices/s", rate_per_s(vertices, baseline), 1e-6, "M/s");
      value(w, "skin speedup vs baseline (medians)", skin.median > 0 ? baseline.median / skin.median : 0, "x");
    }
    row(w, "CPU reference frame (" + std::to_string(std::min(kCpuInstancesTimed, r.characters)) + " instances timed, scaled)",
        cpu, 1.0, "ms (double, 1 thread, " + std::to_string(kCpuRepetitions) + " repetitions)");
    value(w, "GPU speedup vs CPU reference (frame medians)", frame.median > 0 ? cpu.median / frame.median : 0, "x");
    value(w, "device memory", double(r.device_memory_bytes) / 1e6, "MB");
    if (r.workload == Workload::W4) {
      if (const std::optional<double> ratio = w4_ratio_to_w2(results)) value(w, "time per joint / W2's, same run", *ratio, "x");
    }
    if (r.workload == Workload::W6) {
      if (const std::optional<W6Ratio> ratio = w6_ratio_to_w1(results)) {
        value(w, "skin stage / W1's, same run", ratio->skin, "x");
        value(w, "frame / W1's, same run", ratio->frame, "x");
      }
    }
  }
}

}  // namespace

int run_bench(const BenchArgs& args) {
  try {
    if (args.cold_start_child) return run_cold_start_child(args);
    if (args.frames == 0) throw Error("command line: --frames", "must be at least 1");
    // W5 (the scene crowd, app/workload_w5.hpp) runs after the others, with and without culling.
    const std::vector<Workload> workloads = parse_workloads(args.workloads);
    const std::string w3_model = args.w3_model.empty() ? std::string(VKSKIN_DEFAULT_W3_MODEL) : args.w3_model;
    std::optional<io::Asset> w3;
    if (std::find(workloads.begin(), workloads.end(), Workload::W3) != workloads.end()) {
      w3 = io::load_model(w3_model);  // before anything slow: a missing file fails at once
      print_warnings(*w3);
    }

    const ColdStart cold = measure_cold_start(args);
    GpuSession session(args.device, "bench");
    vk::Context& ctx = session.context();
    std::vector<WorkloadResult> results;
    std::optional<nlohmann::ordered_json> w5;  // SPEC 12's crowd scene, with and without culling
    for (Workload w : workloads) {
      if (w == Workload::W5) {
        w5 = run_w5(ctx, args);
      } else if (w == Workload::W3) {
        results.push_back(run_workload(ctx, w, *w3, kW3Instances, args));
      } else {
        const io::Asset asset = w == Workload::W6 ? w6_asset(load_asset_or_w1("")) : load_asset_or_w1("");
        const bool w1_count = w == Workload::W1 || w == Workload::W6;
        results.push_back(run_workload(ctx, w, asset, w1_count ? kW1Instances : kW2Instances, args));  // W2, W4: 10,000
      }
    }
    session.check_validation("bench");

    if (args.json) {
      nlohmann::ordered_json j;
      j["device"] = json_text(ctx.device_name());
      j["compose_scheme"] = args.compose == gpu::ComposeScheme::InstancePerLane          ? "lane"
                            : args.compose == gpu::ComposeScheme::InstancePerLaneTwoPass ? "lane-two-pass"
                                                                                         : "workgroup";
      j["chunk_instances"] = args.chunk_instances;
      j["cold_start_ms"] = summarize(cold.warm_cache).median;
      j["cold_start_cold_cache_ms"] = cold.cold_cache;
      j["cold_start_runs_ms"] = summary_json(summarize(cold.warm_cache));
      j["frames"] = args.frames;
      j["warmup_frames"] = args.warmup;
      j["workloads"] = nlohmann::ordered_json::object();
      for (const WorkloadResult& r : results) j["workloads"][name_of(r.workload)] = workload_json(r);
      add_w4_ratio(j["workloads"], results);
      add_w6_ratio(j["workloads"], results);
      if (w5) j["workloads"]["W5"] = *w5;
      write_stdout(dump_json(j, "bench", 2));
    } else {
      print_table(ctx.device_name(), args, cold, results);
      if (w5) print_w5(*w5);
    }
    return 0;
  } catch (...) {
    return report_exception("bench");
  }
}

}  // namespace vkskin::app
