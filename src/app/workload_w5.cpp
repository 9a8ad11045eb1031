// SPDX-License-Identifier: MIT
#include "app/workload_w5.hpp"

#include "vkskin/runtime/scene_gpu.hpp"
#include "app/stats.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/scene/build.hpp"
#include "vkskin/scene/foot_lock.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace vkskin::app {
namespace {

nlohmann::ordered_json summary_json(const Summary& s) { return {{"median", s.median}, {"min", s.min}, {"max", s.max}}; }

// One mode's measured frames.
struct W5Series {
  std::vector<double> frame, agents, pose, cull, skinmat, skin, visible, vertices, vertices_per_s;
};

void record(const gpu::FrameTimings& t, W5Series& s) {
  s.frame.push_back(t.wall_ms);
  s.agents.push_back(t.pre_stage_ms);
  s.pose.push_back(t.sample_ms);
  s.cull.push_back(t.cull_ms);
  s.skinmat.push_back(t.compose_ms);
  s.skin.push_back(t.skin_ms);
  s.visible.push_back(double(t.visible_instances));
  s.vertices.push_back(double(t.vertices));
  // Vertices the frame skinned per second of the frame's wall time.
  s.vertices_per_s.push_back(t.wall_ms > 0.0 ? double(t.vertices) / (t.wall_ms * 1e-3) : 0.0);
}

// The share of each stage in the frame's GPU time (medians of the per-frame shares).
nlohmann::ordered_json shares(const W5Series& s) {
  std::vector<double> a, p, c, m, k;
  for (size_t i = 0; i < s.frame.size(); ++i) {
    const double total = s.agents[i] + s.pose[i] + s.cull[i] + s.skinmat[i] + s.skin[i];
    const double inv = total > 0.0 ? 1.0 / total : 0.0;
    a.push_back(s.agents[i] * inv);
    p.push_back(s.pose[i] * inv);
    c.push_back(s.cull[i] * inv);
    m.push_back(s.skinmat[i] * inv);
    k.push_back(s.skin[i] * inv);
  }
  return {{"agents", summarize(a).median}, {"pose", summarize(p).median}, {"cull", summarize(c).median},
          {"skinning_matrices", summarize(m).median}, {"skin", summarize(k).median}};
}

nlohmann::ordered_json mode_json(const W5Series& s) {
  nlohmann::ordered_json j;
  j["frame_ms"] = summary_json(summarize(s.frame));
  j["visible_agents"] = summary_json(summarize(s.visible));
  j["skinned_vertices"] = summarize(s.vertices).median;
  j["skinned_vertices_per_s"] = summary_json(summarize(s.vertices_per_s));
  j["stage_ms"] = {{"agents", summary_json(summarize(s.agents))},     {"pose", summary_json(summarize(s.pose))},
                   {"cull", summary_json(summarize(s.cull))},         {"skinning_matrices", summary_json(summarize(s.skinmat))},
                   {"skin", summary_json(summarize(s.skin))}};
  j["stage_share"] = shares(s);
  return j;
}

// W5 with foot locking on both legs (thigh, calf, foot; W1 is built straight, so the knee's
// hinge is given: +X) and a look-at on every agent (the head at the next agent, 80 degrees).
scene::Scene make_w5_ik_scene(uint32_t agents) {
  scene::Scene s = scene::make_w5_scene(agents);
  scene::Character& ch = s.characters[0];
  const io::Asset& asset = s.models[0];
  const auto joint = [&asset](const char* name) {
    for (size_t j = 0; j < asset.skeleton.names.size(); ++j) {
      if (asset.skeleton.names[j] == name) return uint32_t(j);
    }
    throw Error("W5", std::string("W1 has no joint ") + name);
  };
  const glm::dvec3 hinges[2] = {{1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}};
  ch.foot_lock = scene::make_foot_lock(
      asset, ch, {{joint("thigh_l"), joint("calf_l"), joint("foot_l")}, {joint("thigh_r"), joint("calf_r"), joint("foot_r")}},
      0.15, 0.98, hinges);
  for (size_t a = 0; a < s.agents.size(); ++a) {
    scene::LookAt l;
    l.joint = joint("head");
    l.forward = {0.0, 0.0, 1.0};
    l.agent = uint32_t((a + 1) % s.agents.size());
    s.agents[a].look_at = l;
  }
  return s;
}

// SPEC 13's bench: the pose stage (sample + compose + IK, GPU timestamps) of W5 with foot
// locking and a look-at on every agent against plain W5, the same frames in the same run
// (alternating, culled with the scene camera), run frame after frame as a scene runs.
nlohmann::ordered_json run_w5_ik(vk::Context& ctx, const BenchArgs& args, uint32_t agents) {
  const scene::Scene plain = scene::make_w5_scene(agents), locked = make_w5_ik_scene(agents);
  const cpu::Frustum wide = scene_frustum(plain);
  gpu::EvaluatorOptions eo;
  eo.compose = args.compose;
  gpu::Evaluator ev_plain(ctx, eo), ev_locked(ctx, eo);
  GpuScene g_plain(ev_plain, plain, true, &wide), g_locked(ev_locked, locked, true, &wide);
  std::vector<double> pose_plain, pose_locked, frame_plain, frame_locked, ik_only, ik_share;
  const uint64_t first = 90;  // 3 s in: most agents walk
  size_t locked_legs = 0;
  for (uint32_t k = 0; k < args.warmup + args.frames; ++k) {
    g_plain.run_frame(first + k);
    g_locked.run_frame(first + k);
    if (k < args.warmup) continue;
    pose_plain.push_back(ev_plain.timings().pose_stage_ms);
    pose_locked.push_back(ev_locked.timings().pose_stage_ms);
    // The IK dispatches' own timestamps, against the rest of the same frame's pose stage: a
    // share that the load of a busy machine changes less than the difference of two runs.
    const double ik = ev_locked.timings().ik_ms, rest = ev_locked.timings().pose_stage_ms - ik;
    ik_only.push_back(ik);
    ik_share.push_back(rest > 0.0 ? ik / rest : 0.0);
    frame_plain.push_back(ev_plain.timings().wall_ms);
    frame_locked.push_back(ev_locked.timings().wall_ms);
  }
  for (size_t a = 0; a < locked.agents.size(); ++a) {
    for (const gpu::FootLockState& f : g_locked.foot_locks(a)) locked_legs += f.locked ? 1 : 0;
  }
  const double without = summarize(pose_plain).median, with = summarize(pose_locked).median;
  nlohmann::ordered_json j;
  j["agents"] = agents;
  j["requests_per_agent"] = 3;
  j["frames"] = {first, first + args.warmup + args.frames};
  j["pose_stage_ms"] = summary_json(summarize(pose_locked));
  j["pose_stage_ms_no_ik"] = summary_json(summarize(pose_plain));
  j["frame_ms"] = summary_json(summarize(frame_locked));
  j["frame_ms_no_ik"] = summary_json(summarize(frame_plain));
  j["ik_stage_ms"] = with - without;
  j["ik_fraction_of_pose"] = without > 0.0 ? (with - without) / without : 0.0;
  j["ik_dispatch_ms"] = summary_json(summarize(ik_only));
  j["ik_dispatch_fraction_of_pose"] = summary_json(summarize(ik_share));
  j["locked_legs_last_frame"] = locked_legs;
  return j;
}

}  // namespace

void print_w5(const nlohmann::ordered_json& j) {
  std::printf("W5   %zu agents x %zu joints x %zu vertices (W1), scene camera and a narrow one (fov %g); %zu sample frames of %zu\n",
              size_t(j["agents"]), size_t(j["joints_per_agent"]), size_t(j["vertices_per_agent"]), kW5NarrowFovDeg,
              size_t(j["sample_frames"]), size_t(j["scene_frames"]));
  const auto mode = [](const char* name, const nlohmann::ordered_json& m) {
    const auto row = [name](const char* what, const nlohmann::ordered_json& v, double scale, const char* unit) {
      std::printf("W5   %-14s %-28s %12.3f %12.3f %12.3f  %s\n", name, what, double(v["median"]) * scale,
                  double(v["min"]) * scale, double(v["max"]) * scale, unit);
    };
    row("frame (host wall)", m["frame_ms"], 1.0, "ms");
    row("  agents (GPU)", m["stage_ms"]["agents"], 1.0, "ms");
    row("  pose (GPU)", m["stage_ms"]["pose"], 1.0, "ms");
    row("  cull (GPU)", m["stage_ms"]["cull"], 1.0, "ms");
    row("  skinning matrices (GPU)", m["stage_ms"]["skinning_matrices"], 1.0, "ms");
    row("  skin (GPU)", m["stage_ms"]["skin"], 1.0, "ms");
    row("visible agents", m["visible_agents"], 1.0, "");
    row("skinned vertices/s (wall)", m["skinned_vertices_per_s"], 1e-6, "M/s");
  };
  mode("culled", j["culled"]);
  mode("no culling", j["no_culling"]);
  mode("narrow camera", j["narrow_camera"]);
  if (j.contains("ik")) {
    const nlohmann::ordered_json& k = j["ik"];
    std::printf("W5   IK: foot locks on 2 legs + a look-at per agent: pose stage %.3f ms against %.3f ms without IK, the same "
                "frames: IK %.3f ms = %.1f%% of the pose stage\n",
                double(k["pose_stage_ms"]["median"]), double(k["pose_stage_ms_no_ik"]["median"]), double(k["ik_stage_ms"]),
                100.0 * double(k["ik_fraction_of_pose"]));
    std::printf("W5   IK dispatches' own timestamps: %.3f ms = %.1f%% of the rest of the same frames' pose stage\n",
                double(k["ik_dispatch_ms"]["median"]), 100.0 * double(k["ik_dispatch_fraction_of_pose"]["median"]));
  }
  std::printf("W5   culling pays when frame <= (visible/N + 0.1) x no-culling frame = %.3f ms: measured %.3f ms, %s\n",
              double(j["culling_target_ms"]), double(j["frame_ms"]["median"]), bool(j["culling_pays"]) ? "met" : "not met");
}

nlohmann::ordered_json run_w5(vk::Context& ctx, const BenchArgs& args, uint32_t agents) {
  const auto start = std::chrono::steady_clock::now();
  const scene::Scene s = scene::make_w5_scene(agents);
  const cpu::Frustum wide = scene_frustum(s), narrow = scene_frustum(s, kW5NarrowFovDeg);
  gpu::EvaluatorOptions eo;
  eo.compose = args.compose;
  gpu::Evaluator ev(ctx, eo);
  GpuScene gpu(ev, s, true, &wide);
  const double setup_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  // Sample frames spread evenly over the scene's 10 s; each runs culled, unculled and narrow
  // (the agent stage replays to the frame in its own submit, outside the measured frame).
  const uint32_t total = uint32_t(std::round(10.0 * s.fps));
  const uint32_t samples = args.warmup + args.frames;
  W5Series culled, unculled, narrowed;
  for (uint32_t k = 0; k < samples; ++k) {
    const uint64_t frame = uint64_t(k + 1) * total / (samples + 1);
    const struct {
      const cpu::Frustum* frustum;
      W5Series* series;
    } modes[3] = {{&wide, &culled}, {nullptr, &unculled}, {&narrow, &narrowed}};
    for (const auto& mode : modes) {
      gpu.set_cull(mode.frustum);
      gpu.run_frame(frame);
      if (k >= args.warmup) record(ev.timings(), *mode.series);
    }
  }
  const double n = double(s.agents.size());
  const Summary with = summarize(culled.frame), without = summarize(unculled.frame);
  const double visible = summarize(culled.visible).median;
  nlohmann::ordered_json j;
  j["instances"] = s.agents.size();
  j["agents"] = s.agents.size();
  j["culling"] = true;
  j["joints_per_agent"] = s.models[0].skeleton.joint_count();
  j["vertices_per_agent"] = s.models[0].meshes.empty() ? 0 : s.models[0].meshes[0].vertex_count();
  j["joints_per_instance"] = j["joints_per_agent"];
  j["vertices_per_instance"] = j["vertices_per_agent"];
  j["sample_frames"] = args.frames;
  j["scene_frames"] = total;
  j["frame_ms"] = summary_json(with);
  j["frame_ms_no_culling"] = summary_json(without);
  j["visible_agents"] = visible;
  j["visible_fraction"] = visible / n;
  j["skinned_vertices_per_s"] = summary_json(summarize(culled.vertices_per_s));
  // The keys of the unculled version of W5 (the culled frames' stages).
  j["stage_ms"] = {{"agents", summary_json(summarize(culled.agents))}, {"sample", summary_json(summarize(culled.pose))},
                   {"cull", summary_json(summarize(culled.cull))},     {"compose", summary_json(summarize(culled.skinmat))},
                   {"skin", summary_json(summarize(culled.skin))}};
  const double pose_median = summarize(culled.pose).median;
  j["agent_stage_fraction_of_pose"] = pose_median > 0.0 ? summarize(culled.agents).median / pose_median : 0.0;
  j["device_memory_bytes"] = ev.device_memory_bytes();
  j["setup_ms"] = setup_ms;
  // SPEC 12: culling pays when frame_ms <= (visible / N + 0.1) * frame_ms_no_culling.
  const double target = (visible / n + 0.1) * without.median;
  j["culling_target_ms"] = target;
  j["culling_pays"] = with.median <= target;
  j["culled"] = mode_json(culled);
  j["no_culling"] = mode_json(unculled);
  nlohmann::ordered_json nj = mode_json(narrowed);
  nj["fov_y_deg"] = kW5NarrowFovDeg;
  const double narrow_visible = summarize(narrowed.visible).median;
  nj["visible_fraction"] = narrow_visible / n;
  nj["culling_target_ms"] = (narrow_visible / n + 0.1) * without.median;
  j["narrow_camera"] = nj;
  j["ik"] = run_w5_ik(ctx, args, agents);  // SPEC 13: the IK stage against W5 without IK
  return j;
}

}  // namespace vkskin::app
