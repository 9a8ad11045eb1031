// vkskin conform: GPU vs CPU reference on a file (or W1), per-quantity errors (SPEC section 6).
#include "app/commands.hpp"
#include "app/common.hpp"
#include "app/compare.hpp"
#include "app/gpu_session.hpp"
#include "app/layers_cli.hpp"
#include "cpu/layers.hpp"

#include "model/text.hpp"

#include <cstdio>
#include <random>
#include <set>

namespace vkskin::app {
namespace {

// Times that exercise every sampling branch: before the first key, on keys, between keys,
// the end, past the end.
std::vector<double> conformance_times(const Clip& clip) {
  std::set<float> key_times;
  for (const JointTracks& j : clip.joints) {
    for (const std::vector<float>* t : {&j.translation.times, &j.rotation.times, &j.scale.times}) {
      key_times.insert(t->begin(), t->end());
    }
  }
  const double d = clip.duration;
  std::vector<double> times = {-0.25 * d - 0.1, 0.0, 0.137 * d, 0.5 * d, 0.731 * d, d, 1.5 * d + 0.1};
  // A few keys exactly (up to 4, spread over the clip).
  std::vector<float> keys(key_times.begin(), key_times.end());
  for (size_t i = 0; i < 4 && !keys.empty(); ++i) times.push_back(keys[i * (keys.size() - 1) / 3]);
  return times;
}

// --layers random: stack k of seed s has 1-8 layers over the asset's clips, weights 0, 1 or
// between, masks of 1-3 random subtrees with fractional weights, additive layers against the first
// key or an explicit reference, clamp or loop. The same seed gives the same stacks.
ResolvedLayers random_stack(const io::Asset& asset, std::mt19937& rng) {
  auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  auto index = [&](size_t n) { return std::uniform_int_distribution<size_t>(0, n - 1)(rng); };
  ResolvedLayers out;
  const size_t count = 1 + index(kMaxLayers);
  for (size_t k = 0; k < count; ++k) {
    Layer l;
    l.clip = uint32_t(index(asset.clips.size()));
    const double duration = std::max(double(asset.clips[l.clip].duration), 0.1);
    const double u = uniform(0.0, 1.0);
    l.weight = u < 0.2 ? 0.0 : u < 0.4 ? 1.0 : uniform(0.05, 1.0);
    l.time = uniform(-0.2, 1.2) * duration;
    l.wrap = uniform(0.0, 1.0) < 0.5 ? WrapMode::Loop : WrapMode::Clamp;
    if (uniform(0.0, 1.0) < 0.5) {
      std::vector<MaskEntry> entries;
      const size_t joints = asset.skeleton.joint_count();
      for (size_t e = 0, n = 1 + index(3); e < n; ++e) {
        const std::string& name = asset.skeleton.names[index(joints)];
        bool repeated = name.empty();
        for (const MaskEntry& m : entries) repeated = repeated || m.joint == name;
        if (!repeated) entries.push_back({name, e == 0 ? 1.0f : float(uniform(0.0, 1.0))});
      }
      try {
        out.masks.push_back(build_joint_mask(asset.skeleton, entries));
        l.mask = uint32_t(out.masks.size() - 1);
      } catch (const Error&) {
        // an ambiguous joint name: no mask for this layer
      }
    }
    if (uniform(0.0, 1.0) < 0.35) {
      l.mode = LayerMode::Additive;
      if (uniform(0.0, 1.0) < 0.5) {
        const uint32_t rc = uint32_t(index(asset.clips.size()));
        l.reference = LayerReference{rc, uniform(0.0, 1.0) * asset.clips[rc].duration};
      }
    }
    out.stack.layers.push_back(l);
  }
  return out;
}

// The stacks to compare: --layer's at the conformance times of its first clip (layers without
// @TIME take each time), or --layers random's.
std::vector<ResolvedLayers> stacks_to_check(const ConformArgs& args, const io::Asset& asset) {
  std::vector<ResolvedLayers> out;
  if (args.layers_mode) {
    if (asset.clips.empty()) throw Error("--layers random", "the file has no animation");
    std::mt19937 rng(args.seed);
    for (int k = 0; k < 24; ++k) out.push_back(random_stack(asset, rng));
    return out;
  }
  const ResolvedLayers first = resolve_layers(asset, args.layers, 0.0);
  for (double t : conformance_times(asset.clips[first.stack.layers[0].clip])) {
    out.push_back(resolve_layers(asset, args.layers, double(float(t))));
  }
  return out;
}

}  // namespace

int run_conform(const ConformArgs& args) {
  const std::string file = args.file.empty() ? "W1" : file_label(args.file);
  try {
    const io::Asset asset = load_asset_or_w1(args.file);
    print_warnings(asset);
    std::vector<std::optional<size_t>> clips;
    if (args.clip) {
      clips.push_back(resolve_clip(asset, args.clip));
    } else if (asset.clips.empty()) {
      clips.push_back(std::nullopt);
    } else {
      for (size_t c = 0; c < asset.clips.size(); ++c) clips.push_back(c);
    }
    const bool layered = !args.layers.empty() || args.layers_mode.has_value();
    const std::vector<ResolvedLayers> stacks = layered ? stacks_to_check(args, asset) : std::vector<ResolvedLayers>{};
    if (layered) clips.clear();
    GpuSession session(args.device, asset.file_name);
    const GpuAsset uploaded = upload_asset(session.evaluator(), asset);
    ConformanceReport report;
    for (size_t k = 0; k < stacks.size(); ++k) {
      const ResolvedLayers& s = stacks[k];
      const std::vector<gpu::Layer> records = upload_layer_stack(session.evaluator(), uploaded, s.stack, s.masks);
      const AssetPose gpu = evaluate_gpu_layers(session.evaluator(), uploaded, asset, records, args.dual_quaternion);
      // The reference blends the float weights and times the GPU was given.
      LayerStack exact = s.stack;
      for (Layer& l : exact.layers) {
        l.weight = double(float(l.weight));
        l.time = double(float(l.time));
      }
      const AssetPose cpu = evaluate_cpu_pose(asset, cpu::sample_layer_stack(asset.skeleton, asset.clips, s.masks, exact),
                                              args.dual_quaternion);
      compare_pose(asset, gpu, cpu, "stack " + std::to_string(k) + " (" + std::to_string(s.stack.layers.size()) + " layers)",
                   report);
    }
    for (const std::optional<size_t>& clip : clips) {
      const std::vector<double> times = clip ? conformance_times(asset.clips[*clip]) : std::vector<double>{0.0};
      for (double t : times) {
        // Both backends sample the float time the GPU is given.
        const double time = double(float(t));
        const AssetPose gpu = evaluate_gpu(session.evaluator(), uploaded, asset, clip, time, args.dual_quaternion);
        const AssetPose cpu = evaluate_cpu(asset, clip, time, args.dual_quaternion);
        char label[96];
        std::snprintf(label, sizeof label, "clip %s t=%.6g", clip ? std::to_string(*clip).c_str() : "none", time);
        compare_pose(asset, gpu, cpu, label, report);
      }
    }
    session.check_validation(asset.file_name);
    std::printf("vkskin conform: %s on %s, %s%s\n", file.c_str(), printable(session.context().device_name()).c_str(),
                args.dual_quaternion ? "dual quaternion" : "linear blend",
                layered ? (", " + std::to_string(stacks.size()) + " layer stacks").c_str() : "");
    report.print(stdout);
    if (!report.finite()) {
      report_error(file + ": conformance: " + report.non_finite_problem());
      return kExitOutOfTolerance;
    }
    if (!report.pass()) {
      report_error(file + ": conformance: GPU outside the SPEC section 6 tolerances");
      return kExitOutOfTolerance;
    }
    return 0;
  } catch (...) {
    return report_exception(file);
  }
}

}  // namespace vkskin::app
