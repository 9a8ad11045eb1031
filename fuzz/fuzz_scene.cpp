// SPDX-License-Identifier: MIT
// libFuzzer entry point for the scene parser (vkskin-scene/1, SPEC 10): parses the input as a
// scene file in data/scenes (so that "../models/Fox.glb" resolves to a real model), then
// evaluates the first agents at a few frames (up to the end of the first hour at 30 fps) on the CPU
// reference. Any crash, sanitizer report, leak, hang or exception other than vkskin::Error is a bug.
#include "vkskin/model/error.hpp"
#include "vkskin/scene/evaluate.hpp"
#include "vkskin/scene/scene.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    const vkskin::scene::Scene scene = vkskin::scene::parse_scene(text, "fuzz.json", VKSKIN_FUZZ_SCENE_DIR);
    const size_t agents = std::min<size_t>(scene.agents.size(), 4);
    for (size_t a = 0; a < agents; ++a) {
      for (uint64_t frame : {uint64_t(0), uint64_t(7), uint64_t(90), uint64_t(107999)}) {  // 107,999: the hour
        const double phase = vkskin::scene::agent_phase_at(scene, a, frame);
        const vkskin::scene::AgentFrame af = vkskin::scene::agent_frame(scene, a, frame, phase);
        (void)vkskin::scene::evaluate_agent_pose(scene, af, false);
      }
    }
  } catch (const vkskin::Error&) {
    // expected: a clear error
  }
  return 0;
}
