// SPDX-License-Identifier: MIT
#version 450
// Measures how a driver bounds shader loops (tests/gpu/loop_budget_test.cpp). gallivm (lavapipe)
// documents one iteration counter "shared between every loop" of a shader: this kernel checks
// whether nested or consecutive loops get more than 65,535 iterations in total per lane.
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) buffer Counts { uint counts[]; };
layout(push_constant) uniform Push {
  uint mode;   // 0: one loop of `outer`; 1: `outer` x `inner` nested; 2: two consecutive loops of `outer`
  uint outer;
  uint inner;
  uint lanes;
} pc;

void main() {
  uint lane = gl_GlobalInvocationID.x;
  if (lane >= pc.lanes) return;
  uint n = 0u;
  // The lane index keeps the bounds non-constant, so that no loop is unrolled or folded.
  uint outer = pc.outer + (lane & 0u);
  if (pc.mode == 0u) {
    for (uint i = 0u; i < outer; ++i) n += 1u;
  } else if (pc.mode == 1u) {
    for (uint i = 0u; i < outer; ++i)
      for (uint k = 0u; k < pc.inner; ++k) n += 1u;
  } else {
    for (uint i = 0u; i < outer; ++i) n += 1u;
    for (uint i = 0u; i < outer; ++i) n += 1u;
  }
  counts[lane] = n;
}
