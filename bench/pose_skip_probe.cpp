// SPDX-License-Identifier: MIT
// vkskin_pose_skip_probe: what skipping the pose of culled agents could save in W5 (issue 17), on
// the CPU reference, no device. Per sample frame and agent: culled by the bound the GPU culls with
// after the pose (cpu::linear_blend_bounds of the posed joints), and culled by the bound a pre-pose
// test would have (cpu::pose_free_bounds of the locomotion clips' key maxima about the agent's
// world), both against the scene camera's frustum (vkskin::scene_frustum). Only the second set
// could skip its pose; the first is what the post-pose cull culls today.
//
//   vkskin_pose_skip_probe [--agents N] [--frames F]   (defaults: W5's 10,000 agents, 5 frames)
#include "vkskin/cpu/bounds.hpp"
#include "vkskin/model/bounds.hpp"
#include "vkskin/runtime/scene_gpu.hpp"
#include "vkskin/scene/build.hpp"
#include "vkskin/scene/evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

int main(int argc, char** argv) {
  using namespace vkskin;
  try {
    size_t agents = 10000;
    uint64_t frames = 5;
    for (int i = 1; i + 1 < argc; i += 2) {
      const std::string a = argv[i];
      if (a == "--agents") {
        agents = std::stoul(argv[i + 1]);
      } else if (a == "--frames") {
        frames = std::stoul(argv[i + 1]);
      } else {
        std::fprintf(stderr, "usage: vkskin_pose_skip_probe [--agents N] [--frames F]\n");
        return 2;
      }
    }
    const scene::Scene s = scene::make_w5_scene(agents);
    const cpu::Frustum frustum = scene_frustum(s);
    const scene::Character& ch = s.characters[0];
    const io::Asset& asset = s.models[ch.model];
    const MeshBounds mesh = compute_mesh_bounds(asset.meshes[0]);
    // A normal blend of the locomotion clips keeps every joint's translation and scale within the
    // largest of the clips' (convex combinations): the limits are the clips' maxima.
    cpu::PoseLimits limits = cpu::clip_pose_limits(asset.skeleton, &asset.clips[ch.locomotion.clips[0].clip]);
    for (const scene::LocomotionClip& c : ch.locomotion.clips) {
      const cpu::PoseLimits l = cpu::clip_pose_limits(asset.skeleton, &asset.clips[c.clip]);
      for (size_t j = 0; j < l.translation.size(); ++j) {
        limits.translation[j] = std::max(limits.translation[j], l.translation[j]);
        limits.scale[j] = std::max(limits.scale[j], l.scale[j]);
      }
    }
    const uint64_t total = uint64_t(std::llround(10.0 * s.fps));
    for (uint64_t k = 0; k < frames; ++k) {
      const uint64_t frame = (k + 1) * total / (frames + 1);  // as the W5 bench spreads its samples
      size_t posed_culled = 0, free_culled = 0, free_not_posed = 0;
      double radius_ratio = 0.0;
      for (size_t a = 0; a < s.agents.size(); ++a) {
        // The agent's world does not depend on its phase; its pose does, through the blend, and
        // the posed bound is taken on phase 0 (the pose-free bound holds at every phase).
        const scene::AgentFrame af = scene::agent_frame(s, a, frame, 0.0);
        const scene::AgentPose pose = scene::evaluate_agent_pose(s, af, false);
        const cpu::InstanceBounds posed = cpu::linear_blend_bounds(mesh, pose.joint_world);
        const cpu::InstanceBounds free = cpu::pose_free_bounds(asset.skeleton, mesh, limits, af.world);
        const bool posed_out = !cpu::bounds_in_frustum(frustum, posed);
        const bool free_out = !cpu::bounds_in_frustum(frustum, free);
        posed_culled += posed_out ? 1 : 0;
        free_culled += free_out ? 1 : 0;
        free_not_posed += free_out && !posed_out ? 1 : 0;  // must stay 0: the pose-free bound holds
        radius_ratio += free.sphere.radius / posed.sphere.radius;
      }
      const double n = double(s.agents.size());
      std::printf("frame %llu: culled after the pose %.4f, by the pose-free bound %.4f (culled by it but not after the pose: "
                  "%zu), pose-free / posed sphere radius %.2f\n",
                  static_cast<unsigned long long>(frame), posed_culled / n, free_culled / n, free_not_posed,
                  radius_ratio / n);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: vkskin_pose_skip_probe: %s\n", e.what());
    return 1;
  }
}
