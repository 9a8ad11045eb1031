// Workload W5 (SPEC 12): the 10,000-agent W1 crowd scene (scene::make_w5_scene) on the GPU, the
// agent stage, pose, skinning matrices and skin in one submit per frame. No culling in this
// version: frame_ms and frame_ms_no_culling are the same measurement.
#pragma once

#include "app/stats.hpp"
#include "vk/context.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

namespace vkskin::app {

struct W5Result {
  uint32_t agents = 0, frames = 0;
  size_t joints_per_agent = 0, vertices_per_agent = 0;
  Summary frame_ms, agents_ms, pose_ms, skinmat_ms, skin_ms, vertices_per_s;
  double agent_stage_fraction_of_pose = 0.0;  // medians
  uint64_t device_memory_bytes = 0;
  double setup_ms = 0.0;  // scene generation, upload, planning
};

// `frames` measured frames after `warmup` ones, spread evenly over the scene's 10 s at 30 fps.
W5Result run_w5(vk::Context& ctx, uint32_t frames, uint32_t warmup, uint32_t agents = 10000);
nlohmann::ordered_json w5_json(const W5Result& r);
void print_w5(const W5Result& r);

}  // namespace vkskin::app
