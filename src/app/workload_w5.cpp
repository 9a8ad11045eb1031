#include "app/workload_w5.hpp"

#include "app/scene_eval.hpp"
#include "gpu/evaluator.hpp"
#include "scene/build.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

namespace vkskin::app {
namespace {

nlohmann::ordered_json summary_json(const Summary& s) { return {{"median", s.median}, {"min", s.min}, {"max", s.max}}; }

}  // namespace

W5Result run_w5(vk::Context& ctx, uint32_t frames, uint32_t warmup, uint32_t agents) {
  const auto start = std::chrono::steady_clock::now();
  const scene::Scene s = scene::make_w5_scene(agents);
  gpu::Evaluator evaluator(ctx);
  GpuScene gpu(evaluator, s);
  W5Result r;
  r.agents = uint32_t(s.agents.size());
  r.frames = frames;
  const io::Asset& asset = s.models[0];
  r.joints_per_agent = asset.skeleton.joint_count();
  for (const SkinnedMesh& m : asset.meshes) r.vertices_per_agent += m.vertex_count();
  r.setup_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  // 10 s at the scene's rate; the measured frames spread over it (the stage steps the phases in
  // between on the device).
  const uint64_t scene_frames = uint64_t(std::llround(10.0 * s.fps));
  const uint32_t total = warmup + frames;
  std::vector<double> frame_ms, agents_ms, pose_ms, skinmat_ms, skin_ms;
  for (uint32_t k = 0; k < total; ++k) {
    const uint64_t frame = total == 1 ? 0 : uint64_t(k) * (scene_frames - 1) / (total - 1);
    gpu.run_frame(frame);
    if (k < warmup) continue;
    const gpu::FrameTimings& t = evaluator.timings();
    frame_ms.push_back(t.wall_ms);
    agents_ms.push_back(t.pre_stage_ms);
    pose_ms.push_back(t.sample_ms);
    skinmat_ms.push_back(t.compose_ms);
    skin_ms.push_back(t.skin_ms);
  }
  r.frame_ms = summarize(frame_ms);
  r.agents_ms = summarize(agents_ms);
  r.pose_ms = summarize(pose_ms);
  r.skinmat_ms = summarize(skinmat_ms);
  r.skin_ms = summarize(skin_ms);
  r.vertices_per_s = rate_per_s(double(gpu.vertices_per_frame()), r.frame_ms);
  r.agent_stage_fraction_of_pose = r.pose_ms.median > 0.0 ? r.agents_ms.median / r.pose_ms.median : 0.0;
  r.device_memory_bytes = evaluator.device_memory_bytes();
  return r;
}

nlohmann::ordered_json w5_json(const W5Result& r) {
  nlohmann::ordered_json j;
  j["instances"] = r.agents;
  j["agents"] = r.agents;
  j["joints_per_instance"] = r.joints_per_agent;
  j["vertices_per_instance"] = r.vertices_per_agent;
  j["culling"] = false;
  j["frame_ms"] = summary_json(r.frame_ms);
  j["frame_ms_no_culling"] = summary_json(r.frame_ms);
  j["stage_ms"] = {{"agents", summary_json(r.agents_ms)},
                   {"sample", summary_json(r.pose_ms)},
                   {"compose", summary_json(r.skinmat_ms)},
                   {"skin", summary_json(r.skin_ms)}};
  j["agent_stage_fraction_of_pose"] = r.agent_stage_fraction_of_pose;
  j["skinned_vertices_per_s"] = summary_json(r.vertices_per_s);
  j["device_memory_bytes"] = r.device_memory_bytes;
  j["setup_ms"] = r.setup_ms;
  return j;
}

void print_w5(const W5Result& r) {
  auto row = [](const std::string& what, const Summary& s, double scale, const std::string& unit) {
    std::printf("%-4s %-46s %12.3f %12.3f %12.3f  %s\n", "W5", what.c_str(), s.median * scale, s.min * scale,
                s.max * scale, unit.c_str());
  };
  std::printf("W5   %u agents x %zu joints x %zu vertices along paths (SPEC 12), no culling\n", r.agents,
              r.joints_per_agent, r.vertices_per_agent);
  row("frame (wall, no culling)", r.frame_ms, 1.0, "ms");
  row("  agents (GPU)", r.agents_ms, 1.0, "ms");
  row("  pose: sample + compose (GPU)", r.pose_ms, 1.0, "ms");
  row("  skinning matrices (GPU)", r.skinmat_ms, 1.0, "ms");
  row("  skin (GPU)", r.skin_ms, 1.0, "ms");
  row("skinned vertices/s", r.vertices_per_s, 1e-6, "M/s");
  std::printf("%-4s %-46s %12.3f %12s %12s  %s\n", "W5", "agent stage / pose stage (medians)",
              r.agent_stage_fraction_of_pose * 100.0, "", "", "%");
  std::printf("%-4s %-46s %12.3f %12s %12s  %s\n", "W5", "device memory", double(r.device_memory_bytes) / 1e6, "", "",
              "MB");
}

}  // namespace vkskin::app
