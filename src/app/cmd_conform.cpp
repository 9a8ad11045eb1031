// vkskin conform: GPU vs CPU reference on a file (or W1), per-quantity errors (SPEC section 6).
#include "app/commands.hpp"
#include "app/common.hpp"
#include "app/compare.hpp"
#include "app/gpu_session.hpp"

#include "model/text.hpp"

#include <cstdio>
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
    GpuSession session(args.device, asset.file_name);
    const GpuAsset uploaded = upload_asset(session.evaluator(), asset);
    ConformanceReport report;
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
    std::printf("vkskin conform: %s on %s, %s\n", file.c_str(), printable(session.context().device_name()).c_str(),
                args.dual_quaternion ? "dual quaternion" : "linear blend");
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
