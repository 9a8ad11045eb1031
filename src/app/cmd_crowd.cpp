// SPDX-License-Identifier: MIT
// vkskin crowd: the crowd batch (W1 by default, or a file's character), frame after frame, with
// throughput and a GPU-vs-CPU check of the last frame.
#include "app/commands.hpp"
#include "app/common.hpp"
#include "app/crowd_check.hpp"
#include "app/gpu_session.hpp"
#include "app/layers_cli.hpp"
#include "app/output.hpp"
#include "app/progress.hpp"
#include "app/stats.hpp"

#include "vkskin/cpu/layers.hpp"
#include "vkskin/cpu/morph.hpp"
#include "vkskin/cpu/reference.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <unistd.h>

namespace vkskin::app {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

struct FrameRecord {
  std::vector<double> frame_ms, sample_ms, compose_ms, skin_ms;
};

// Crowd layout: character c, frame k: SPEC section 5's time rule and grid, every skinned
// primitive of the character an instance of its own.
struct Crowd {
  uint32_t characters = 0;
  size_t joints = 0;
  size_t vertices_per_character = 0;
  double duration = 0.0;
};

nlohmann::ordered_json summary_json(const Summary& s) { return {{"median", s.median}, {"min", s.min}, {"max", s.max}}; }

}  // namespace

int run_crowd(const CrowdArgs& args) {
  const std::string file = args.file.empty() ? "W1" : file_label(args.file);
  try {
    // Created first: a bad --out fails before the frames run, and a failure (or SIGTERM) removes
    // the temporary file.
    std::optional<OutputFile> out;
    if (args.out) out.emplace(*args.out, std::vector<std::string>{args.file});
    io::Asset asset = load_asset_or_w1(args.file);
    if (out) out->protect(asset.sources);
    print_warnings(asset);
    const std::optional<size_t> clip = resolve_clip(asset, args.clip);
    Crowd crowd;
    crowd.characters = args.instances;
    crowd.joints = asset.skeleton.joint_count();
    for (const SkinnedMesh& m : asset.meshes) crowd.vertices_per_character += m.vertex_count();
    crowd.duration = clip ? asset.clips[*clip].duration : 0.0;
    auto time_of = [&](uint32_t c, uint32_t frame) {
      return crowd.duration > 0.0 ? w1_instance_time(c, frame, crowd.duration) : 0.0;
    };
    // --layer: one stack for every character, its layers offset by the crowd's time rule
    // (TIME + 0.37 c + k / 60, looping), in the float times and weights the GPU is given.
    std::optional<ResolvedLayers> stack;
    if (!args.layers.empty()) stack = resolve_layers(asset, args.layers, 0.0);
    auto character_stack = [&](uint32_t c, uint32_t frame) {
      LayerStack s = stack->stack;
      for (Layer& l : s.layers) {
        l.time = double(float(l.time + 0.37 * c + frame / 60.0));
        l.wrap = WrapMode::Loop;
        l.weight = double(float(l.weight));
      }
      return s;
    };
    // Morph weights (SPEC 14) of character c at a frame, per entry of asset.meshes, sampled as the
    // CPU reference samples them (a layer stack's, or the clip's at the float time the GPU gets).
    // Only models with targets pay for them.
    const bool morphed = std::any_of(asset.meshes.begin(), asset.meshes.end(),
                                     [](const SkinnedMesh& m) { return !m.morph_targets.empty(); });
    auto character_morph = [&](uint32_t c, uint32_t frame) {
      return stack ? layer_morph_weights(asset, stack->masks, character_stack(c, frame))
                   : clip_morph_weights(asset, clip, double(float(time_of(c, frame))));
    };

    FrameRecord rec;
    std::string device_name = "cpu reference (double precision, 1 thread)";
    std::optional<ConformanceReport> check;
    std::vector<CharacterVertices> last_frame;
    Progress progress(args.frames);

    if (args.backend == Backend::Gpu) {
      GpuSession session(args.device, asset.file_name);
      gpu::Evaluator& evaluator = session.evaluator();
      device_name = session.context().device_name();
      GpuAsset uploaded = upload_asset(evaluator, asset);
      const std::vector<MeshId>& mesh_ids = uploaded.meshes;
      const size_t per_character = std::max<size_t>(1, mesh_ids.size());
      std::vector<gpu::Instance> instances(size_t(crowd.characters) * per_character);
      for (uint32_t c = 0; c < crowd.characters; ++c) {
        for (size_t m = 0; m < per_character; ++m) {
          gpu::Instance& inst = instances[c * per_character + m];
          inst.skeleton = uploaded.skeleton;
          inst.clip = clip ? uploaded.clips[*clip] : kNoClip;
          inst.mesh = mesh_ids.empty() ? kNoMesh : mesh_ids[m];
          inst.world = w1_instance_world(c, crowd.characters);
        }
      }
      std::vector<Layer> stack_records, layers;
      if (stack) {
        stack_records = upload_layer_stack(evaluator, uploaded, stack->stack, stack->masks);
        layers.resize(size_t(crowd.characters) * stack_records.size());
        for (uint32_t c = 0; c < crowd.characters; ++c) {
          for (size_t m = 0; m < per_character; ++m) {
            instances[c * per_character + m].layer_first = uint32_t(c * stack_records.size());
            instances[c * per_character + m].layer_count = uint32_t(stack_records.size());
          }
        }
      }
      // Each character's weights: its meshes' targets one after another (Instance::morph_first).
      std::vector<float> morph_weights;
      std::vector<uint32_t> morph_offset(per_character, 0);
      uint32_t targets_per_character = 0;
      if (morphed) {
        for (size_t m = 0; m < asset.meshes.size(); ++m) {
          morph_offset[m] = targets_per_character;
          targets_per_character += uint32_t(asset.meshes[m].morph_targets.size());
        }
        morph_weights.assign(size_t(crowd.characters) * targets_per_character, 0.0f);
        for (uint32_t c = 0; c < crowd.characters; ++c) {
          for (size_t m = 0; m < per_character; ++m) {
            instances[c * per_character + m].morph_first = c * targets_per_character + morph_offset[m];
          }
        }
      }
      gpu::FrameOptions options;
      options.skinning = args.dual_quaternion ? gpu::SkinningMethod::DualQuaternion : gpu::SkinningMethod::LinearBlend;
      options.skin_vertices = !mesh_ids.empty();
      options.morph_weights = morph_weights;
      for (uint32_t frame = 0; frame < args.frames; ++frame) {
        for (uint32_t c = 0; c < crowd.characters; ++c) {
          for (size_t m = 0; m < per_character; ++m) instances[c * per_character + m].time = float(time_of(c, frame));
          if (morphed) {
            const MorphWeights w = character_morph(c, frame);
            for (size_t m = 0; m < w.size(); ++m) {
              for (size_t t = 0; t < w[m].size(); ++t) {
                morph_weights[size_t(c) * targets_per_character + morph_offset[m] + t] = float(w[m][t]);
              }
            }
          }
          if (!stack) continue;
          const LayerStack s = character_stack(c, frame);
          for (size_t k = 0; k < stack_records.size(); ++k) {
            Layer& l = layers[c * stack_records.size() + k];
            l = stack_records[k];
            l.time = float(s.layers[k].time);
            l.wrap = WrapMode::Loop;
          }
        }
        const gpu::Status status = evaluator.evaluate(instances, layers, options);
        if (!status) throw Error(file + ": gpu frame " + std::to_string(frame), gpu::describe(status));
        const gpu::FrameTimings& t = evaluator.timings();
        rec.frame_ms.push_back(t.wall_ms);
        rec.sample_ms.push_back(t.sample_ms);
        rec.compose_ms.push_back(t.compose_ms);
        rec.skin_ms.push_back(t.skin_ms);
        progress.update(frame + 1);
      }
      if (args.check_instances > 0) {
        CharacterPose layered;
        if (stack) {
          layered = [&](size_t c) {
            return cpu::sample_layer_stack(asset.skeleton, asset.clips, stack->masks,
                                           character_stack(uint32_t(c), args.frames - 1));
          };
        }
        CharacterMorph layered_morph;
        if (stack && morphed) layered_morph = [&](size_t c) { return character_morph(uint32_t(c), args.frames - 1); };
        check = check_crowd(evaluator, asset, clip, instances, per_character, args.check_instances,
                            args.dual_quaternion, layered, layered_morph);
      }
      if (args.out.has_value()) last_frame = read_crowd_vertices(evaluator, crowd.characters, per_character);
      session.check_validation(asset.file_name);
    } else {
      const Clip* c = clip ? &asset.clips[*clip] : nullptr;
      for (uint32_t frame = 0; frame < args.frames; ++frame) {
        double sample = 0, compose = 0, skin = 0;
        const auto frame_start = Clock::now();
        const bool keep = frame + 1 == args.frames && args.out.has_value();
        for (uint32_t ch = 0; ch < crowd.characters; ++ch) {
          auto t0 = Clock::now();
          const cpu::LocalPose pose =
              stack ? cpu::sample_layer_stack(asset.skeleton, asset.clips, stack->masks, character_stack(ch, frame))
                    : cpu::sample_clip(asset.skeleton, c, time_of(ch, frame), WrapMode::Clamp);
          sample += ms_since(t0);
          t0 = Clock::now();
          const std::vector<glm::dmat4> world =
              cpu::compose(asset.skeleton, pose, glm::dmat4(w1_instance_world(ch, crowd.characters)));
          compose += ms_since(t0);
          t0 = Clock::now();
          CharacterVertices out;
          const MorphWeights weights = morphed ? character_morph(ch, frame) : MorphWeights{};
          for (size_t mi = 0; mi < asset.meshes.size(); ++mi) {
            const SkinnedMesh& m = asset.meshes[mi];
            const std::vector<glm::dmat4> joints = cpu::skinning_matrices(m, world);
            const cpu::SkinnedVertices v =
                !m.morph_targets.empty() ? cpu::skin_morphed(m, joints, weights[mi], args.dual_quaternion)
                : args.dual_quaternion   ? cpu::skin_dual_quaternion(m, joints)
                                         : cpu::skin_linear_blend(m, joints);
            if (keep) append_vertices(out, v);
          }
          skin += ms_since(t0);
          if (keep) last_frame.push_back(std::move(out));
        }
        rec.frame_ms.push_back(ms_since(frame_start));
        rec.sample_ms.push_back(sample);
        rec.compose_ms.push_back(compose);
        rec.skin_ms.push_back(skin);
        progress.update(frame + 1);
      }
    }

    const Summary frame = summarize(rec.frame_ms);
    const Summary sample = summarize(rec.sample_ms), compose = summarize(rec.compose_ms), skin = summarize(rec.skin_ms);
    const double joints = double(crowd.joints) * crowd.characters;
    const double vertices = double(crowd.vertices_per_character) * crowd.characters;
    const Summary joints_per_s = rate_per_s(joints, frame);
    const Summary vertices_per_s = rate_per_s(vertices, frame);
    const Summary skin_vertices_per_s = rate_per_s(vertices, skin);
    const char* backend = args.backend == Backend::Gpu ? "gpu" : "cpu";

    // A NaN or Inf in the check is reported as the error naming its item: neither the JSON nor
    // the table may show it as a number.
    const std::string non_finite = check ? check->non_finite_problem() : std::string();
    // `--out -` puts the vertices on stdout: the report then goes to stderr.
    std::FILE* const report = args.out && is_stdout_path(*args.out) ? stderr : stdout;
    if (args.json) {
      if (!non_finite.empty()) throw Error(file + ": GPU-vs-CPU check", non_finite);
      nlohmann::ordered_json j;
      j["model"] = json_text(asset.file_name);
      j["backend"] = backend;
      j["device"] = json_text(device_name);
      j["skinning"] = args.dual_quaternion ? "dual_quaternion" : "linear_blend";
      j["instances"] = crowd.characters;
      j["frames"] = args.frames;
      j["joints_per_instance"] = crowd.joints;
      j["vertices_per_instance"] = crowd.vertices_per_character;
      j["frame_ms"] = summary_json(frame);
      j["stage_ms"] = {{"sample", summary_json(sample)}, {"compose", summary_json(compose)}, {"skin", summary_json(skin)}};
      j["joints_per_s"] = summary_json(joints_per_s);
      j["skinned_vertices_per_s"] = summary_json(vertices_per_s);
      j["skin_stage_vertices_per_s"] = summary_json(skin_vertices_per_s);
      if (check) j["check"] = check->to_json();
      write_report(report, dump_json(j, file, 2));
    } else {
      std::fprintf(report, "vkskin crowd: %s, %u instances x %zu joints x %zu vertices, %u frames, backend %s (%s), %s\n",
                  file.c_str(), crowd.characters, crowd.joints, crowd.vertices_per_character, args.frames,
                  backend, printable(device_name).c_str(), args.dual_quaternion ? "dual quaternion" : "linear blend");
      std::fprintf(report, "%-40s %12s %12s %12s\n", "per frame", "median", "min", "max");
      auto row = [report](const char* name, const Summary& s, const char* unit, double scale) {
        std::fprintf(report, "%-40s %12.3f %12.3f %12.3f %s\n", name, s.median * scale, s.min * scale, s.max * scale, unit);
      };
      row("frame (wall)", frame, "ms", 1.0);
      // The GPU samples and composes in one kernel (gpu::FrameTimings), then prepares the
      // skinning matrices.
      const bool gpu = args.backend == Backend::Gpu;
      row(gpu ? "  sample + compose (GPU timestamps)" : "  sample (host clock)", sample, "ms", 1.0);
      row(gpu ? "  skinning matrices (GPU timestamps)" : "  compose (host clock)", compose, "ms", 1.0);
      row(gpu ? "  skin (GPU timestamps)" : "  skin (host clock)", skin, "ms", 1.0);
      row("joints/s", joints_per_s, "M/s", 1e-6);
      row("skinned vertices/s", vertices_per_s, "M/s", 1e-6);
      row("  skin stage alone", skin_vertices_per_s, "M/s", 1e-6);
      if (check) check->print(report);
    }
    if (!non_finite.empty()) throw Error(file + ": GPU-vs-CPU check", non_finite);
    // A failed check fails the command, which then leaves no output file.
    if (check && !check->pass()) throw Error(file + ": GPU-vs-CPU check", "outside the SPEC section 6 tolerances");
    if (out) {
      // The report reached stdout before the file is put in place: a failed command has no file.
      flush_stdout();
      out->write(vertex_bytes(last_frame, file));
      out->commit();
    }
    return 0;
  } catch (...) {
    return report_exception(file);
  }
}

}  // namespace vkskin::app
