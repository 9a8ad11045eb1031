// SPDX-License-Identifier: MIT
// The README's C++ example: a model's first clip on the GPU and on the CPU reference, compared.
#include <vkskin/io/asset.hpp>
#include <vkskin/runtime/compare.hpp>
#include <vkskin/runtime/evaluate.hpp>
#include <vkskin/vk/context.hpp>

#include <cstdio>
#include <optional>
#include <string>

int main(int argc, char** argv) try {
  using namespace vkskin;
  const char* file = argc > 1 ? argv[1] : "data/models/CesiumMan.glb";
  const io::Asset asset = io::load_model(file);  // glTF 2.0 (.gltf/.glb) or BVH, validated
  const std::optional<size_t> clip = asset.clips.empty() ? std::nullopt : std::optional<size_t>(0);
  vk::Context context;  // a discrete or integrated GPU, else lavapipe ($VKSKIN_DEVICE picks one)
  gpu::Evaluator evaluator(context);
  const GpuAsset uploaded = upload_asset(evaluator, asset);  // skeleton and meshes, once

  ConformanceReport report;
  for (double time : {0.0, 0.4, 0.8}) {
    const AssetPose gpu = evaluate_gpu(evaluator, uploaded, asset, clip, time);
    const AssetPose cpu = evaluate_cpu(asset, clip, time);  // the double-precision reference
    compare_pose(asset, gpu, cpu, "t=" + std::to_string(time), report);
  }
  std::printf("%s on %s:\n", file, context.device_name().c_str());
  report.print(stdout);  // SPEC 6: worst and mean error per quantity, against its tolerance
  return report.pass() ? 0 : 1;
} catch (const std::exception& e) {  // vkskin::Error: "<item>: <problem>"
  std::fprintf(stderr, "error: %s\n", e.what());
  return 1;
}
