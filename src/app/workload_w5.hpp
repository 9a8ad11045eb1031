// SPDX-License-Identifier: MIT
// Workload W5 (SPEC 12): the 10,000-agent crowd scene (scene::make_w5_scene) resident on the GPU,
// measured in one run with frustum culling under the scene's camera, without culling, and under
// a narrow camera (fov 15 degrees), frames interleaved so that all three see the same load.
#pragma once

#include "app/commands.hpp"
#include "vkskin/vk/context.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>

namespace vkskin::app {

constexpr uint32_t kW5Agents = 10000;
constexpr double kW5NarrowFovDeg = 15.0;

// Runs W5 (args.warmup + args.frames sample frames spread over the scene's 10 s, each run in the
// three modes) and returns its JSON object (SPEC 12 keys: frame_ms, frame_ms_no_culling,
// visible_agents, skinned_vertices_per_s; more in docs/performance.md).
nlohmann::ordered_json run_w5(vk::Context& ctx, const BenchArgs& args, uint32_t agents = kW5Agents);
void print_w5(const nlohmann::ordered_json& w5);  // the table rows of run_w5's result

}  // namespace vkskin::app
