// SPDX-License-Identifier: MIT
// vkskin scene (SPEC 10): a scene from frame 0 on either backend, with the stage times, foot
// slide and the GPU-vs-CPU check; and `vkskin eval SCENE.json --frame N`, one frame as JSON.
#include "app/commands.hpp"
#include "app/common.hpp"
#include "app/crowd_check.hpp"
#include "app/gpu_session.hpp"
#include "app/json_writer.hpp"
#include "app/output.hpp"
#include "app/parse.hpp"
#include "app/progress.hpp"
#include "vkskin/runtime/scene_gpu.hpp"
#include "app/stats.hpp"

#include "vkskin/cpu/ik.hpp"
#include "vkskin/cpu/layers.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"
#include "vkskin/scene/foot_lock.hpp"
#include "vkskin/scene/locomotion.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace vkskin::app {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point start) { return std::chrono::duration<double, std::milli>(Clock::now() - start).count(); }

struct AgentRange {
  size_t first = 0, end = 0;
};

// --agents A:B, half-open, 0 <= A < B <= agents.
AgentRange parse_agents(const std::optional<std::string>& text, size_t agents, const std::string& file) {
  if (!text) return {0, agents};
  const size_t colon = text->find(':');
  const std::string item = file + ": --agents '" + printable(*text) + "'";
  if (colon == std::string::npos) throw Error(item, "expected A:B (first agent, one past the last)");
  uint64_t a = 0, b = 0;
  try {
    a = parse_count(std::string_view(*text).substr(0, colon), "--agents", 0, UINT64_MAX);
    b = parse_count(std::string_view(*text).substr(colon + 1), "--agents", 0, UINT64_MAX);
  } catch (const Error&) {
    throw Error(item, "A and B must be decimal integers");
  }
  if (a >= b) throw Error(item, "A must be below B (the range is half-open)");
  if (b > agents) throw Error(item, "B is past the last agent: the scene has " + std::to_string(agents) + " agents");
  return {size_t(a), size_t(b)};
}

void check_finite(const SceneAgentResult& r, const std::string& file) {
  const std::string item = file + ": agent " + std::to_string(r.agent);
  auto bad = [](double x) { return !std::isfinite(x); };
  for (int c = 0; c < 4; ++c)
    for (int k = 0; k < 4; ++k)
      if (bad(r.world[c][k])) throw Error(item + ": world", "is not finite");
  if (bad(r.distance) || bad(r.speed) || bad(r.phase)) throw Error(item, "distance, speed or phase is not finite");
  for (double w : r.weights)
    if (bad(w)) throw Error(item + ": weights", "not finite");
  for (size_t n = 0; n < r.node_world.size(); ++n)
    for (int c = 0; c < 4; ++c)
      for (int k = 0; k < 4; ++k)
        if (bad(r.node_world[n][c][k])) throw Error(item + ": node " + std::to_string(n), "world matrix is not finite");
  for (size_t p = 0; p < r.primitives.size(); ++p) {
    for (const std::vector<glm::dvec3>* v : {&r.primitives[p].positions, &r.primitives[p].normals}) {
      for (size_t k = 0; k < v->size(); ++k) {
        const glm::dvec3& x = (*v)[k];
        if (bad(x.x) || bad(x.y) || bad(x.z)) {
          throw Error(item + ": primitive " + std::to_string(p) + ": vertex " + std::to_string(k), "is not finite");
        }
      }
    }
  }
}

void write_matrix(JsonWriter& w, const glm::dmat4& m) {
  w.raw('[');
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      if (c + r > 0) w.raw(',');
      w.number(m[c][r]);
    }
  }
  w.raw(']');
}

// SPEC 10's eval object, compact, keys in its order.
void write_scene_json(JsonWriter& w, const scene::Scene& s, uint64_t frame, const std::vector<SceneAgentResult>& agents) {
  w.raw("{\"scene\":");
  w.string(s.file_name);
  w.raw(",\"frame\":");
  w.integer(frame);
  w.raw(",\"time\":");
  w.number(scene::frame_time(s, frame));
  w.raw(",\"agents\":[");
  for (size_t k = 0; k < agents.size(); ++k) {
    const SceneAgentResult& r = agents[k];
    const scene::Character& ch = s.characters[s.agents[r.agent].character];
    const io::Asset& asset = s.models[ch.model];
    w.raw(k > 0 ? ",{\"agent\":" : "{\"agent\":");
    w.integer(r.agent);
    w.raw(",\"world\":");
    write_matrix(w, r.world);
    w.raw(",\"distance\":");
    w.number(r.distance);
    w.raw(",\"speed\":");
    w.number(r.speed);
    w.raw(",\"phase\":");
    w.number(r.phase);
    w.raw(",\"weights\":{");
    for (size_t c = 0; c < r.weights.size(); ++c) {
      if (c > 0) w.raw(',');
      w.string(asset.clips[scene::weight_clip(ch, c)].name);
      w.raw(':');
      w.number(r.weights[c]);
    }
    w.raw("},\"nodes\":[");
    for (size_t n = 0; n < r.node_world.size(); ++n) {
      w.raw(n > 0 ? ",{\"index\":" : "{\"index\":");
      w.integer(n);
      w.raw(",\"name\":");
      w.string(asset.skeleton.names[asset.joint_of_node[n]]);
      w.raw(",\"world\":");
      write_matrix(w, r.node_world[n]);
      w.raw('}');
    }
    w.raw("],\"primitives\":[");
    for (size_t p = 0; p < asset.primitives.size(); ++p) {
      const io::SkinnedPrimitive& sp = asset.primitives[p];
      const PrimitiveResult& pr = r.primitives[p];
      write_primitive(w, sp, pr.positions, pr.normals, pr.morph_weights, p == 0);
    }
    w.raw(']');
    if (ch.foot_lock) {
      // SPEC 13: each locked leg's foot (its ankle) after this frame's step.
      w.raw(",\"feet\":[");
      for (size_t f = 0; f < r.feet.size(); ++f) {
        w.raw(f > 0 ? ",{\"joint\":" : "{\"joint\":");
        w.string(asset.skeleton.names[r.feet[f].joint]);
        w.raw(r.feet[f].locked ? ",\"locked\":true,\"weight\":" : ",\"locked\":false,\"weight\":");
        w.number(r.feet[f].weight);
        w.raw('}');
      }
      w.raw(']');
    }
    w.raw('}');
  }
  w.raw("]}\n");
  w.flush();
}

nlohmann::ordered_json summary_json(const Summary& s) { return {{"median", s.median}, {"min", s.min}, {"max", s.max}}; }

// The feet of every agent, frame after frame, and the agents' speeds (SPEC 10 foot slide).
struct FootTrack {
  std::vector<std::vector<glm::dvec3>> feet;  // per (agent, foot) in agent order: [frame]
  // The same before IK (scenes with foot locking only; empty otherwise): SPEC 10's measure
  // without locking, from the same run.
  std::vector<std::vector<glm::dvec3>> unlocked;
  std::vector<int32_t> foot_leg;  // per (agent, foot): its leg in the character's foot_lock, or -1
  std::vector<std::vector<double>> speed;     // per agent: [frame]
  std::vector<uint32_t> foot_agent, foot_joint;  // per (agent, foot): the agent and the skeleton joint
};

FootTrack make_foot_track(const scene::Scene& s, uint32_t frames) {
  FootTrack t;
  t.speed.resize(s.agents.size());
  const bool locking = std::any_of(s.characters.begin(), s.characters.end(), [](const scene::Character& c) { return c.foot_lock.has_value(); });
  for (size_t a = 0; a < s.agents.size(); ++a) {
    t.speed[a].reserve(frames);
    const scene::Character& ch = s.characters[s.agents[a].character];
    for (uint32_t j : ch.feet) {
      t.foot_agent.push_back(uint32_t(a));
      t.foot_joint.push_back(j);
      t.feet.emplace_back().reserve(frames);
      if (locking) t.unlocked.emplace_back().reserve(frames);
      int32_t leg = -1;
      for (size_t k = 0; ch.foot_lock && k < ch.foot_lock->legs.size(); ++k) {
        if (ch.foot_lock->legs[k].ankle == j) leg = int32_t(k);
      }
      t.foot_leg.push_back(leg);
    }
  }
  return t;
}

scene::FootSlide foot_slide(const scene::Scene& s, const FootTrack& t, bool unlocked = false) {
  scene::FootSlideSamples samples;
  const auto& track = unlocked ? t.unlocked : t.feet;
  for (size_t f = 0; f < track.size(); ++f) {
    const scene::Character& ch = s.characters[s.agents[t.foot_agent[f]].character];
    scene::collect_foot_slide(track[f], t.speed[t.foot_agent[f]], s.fps, scene::plant_tolerance(ch), samples);
  }
  return scene::summarize_foot_slide(samples);
}

nlohmann::ordered_json foot_slide_json(const scene::FootSlide& slide) {
  return {{"median_mps", slide.median_mps},         {"p95_mps", slide.p95_mps},
          {"median_fraction", slide.median_fraction}, {"p95_fraction", slide.p95_fraction},
          {"samples", slide.samples},                 {"fraction_samples", slide.fraction_samples}};
}

size_t uniform_vertices(const scene::Scene& s, const std::string& file) {
  size_t per_agent = SIZE_MAX;
  for (const scene::Agent& a : s.agents) {
    size_t v = 0;
    for (const SkinnedMesh& m : s.models[s.characters[a.character].model].meshes) v += m.vertex_count();
    if (per_agent != SIZE_MAX && v != per_agent) throw Error(file + ": --out", "agents have different vertex counts");
    per_agent = v;
  }
  return per_agent;
}

}  // namespace

bool is_scene_file(const std::string& file) {
  if (file.size() < 5) return false;
  std::string ext = file.substr(file.size() - 5);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".json";
}

int run_eval_scene(const EvalArgs& args) {
  const std::string file = file_label(args.file);
  try {
    if (args.time_given) throw Error(file + ": --time", "a scene is evaluated at --frame N (time = N / fps)");
    if (args.clip || !args.layers.empty()) throw Error(file + ": --clip/--layer", "not used with a scene");
    if (args.dual_quaternion) throw Error(file + ": --dqs", "scenes skin with linear blend");
    if (!args.frame) throw Error(file + ": --frame", "is required for a scene");
    std::optional<OutputFile> out;
    if (args.out) out.emplace(*args.out, std::vector<std::string>{args.file});
    const scene::Scene s = scene::load_scene(args.file);
    scene::check_frame(s, *args.frame, "--frame");
    if (out) out->protect(s.sources);
    const AgentRange range = parse_agents(args.agents, s.agents.size(), file);
    std::vector<SceneAgentResult> results;
    if (args.backend == Backend::Gpu) {
      GpuSession session(args.device, s.file_name);
      // Only the agents asked for are uploaded and run.
      GpuScene gpu(session.evaluator(), s, true, nullptr, range.first, range.end);
      gpu.run_frame(*args.frame);
      const std::vector<gpu::AgentState> states = gpu.states();
      for (size_t a = range.first; a < range.end; ++a) results.push_back(gpu_scene_agent(s, gpu, states[a - gpu.agent_first()], a));
      session.check_validation(s.file_name);
    } else {
      for (size_t a = range.first; a < range.end; ++a) results.push_back(cpu_scene_agent(s, a, *args.frame));
    }
    for (const SceneAgentResult& r : results) check_finite(r, file);
    JsonWriter writer(out ? &*out : nullptr);
    write_scene_json(writer, s, *args.frame, results);
    if (out) out->commit();
    return 0;
  } catch (...) {
    return report_exception(file);
  }
}

int run_scene(const SceneArgs& args) {
  const std::string file = file_label(args.file);
  try {
    std::optional<OutputFile> out;
    if (args.out) out.emplace(*args.out, std::vector<std::string>{args.file});
    const scene::Scene s = scene::load_scene(args.file);
    if (out) out->protect(s.sources);
    const uint32_t frames = args.frames ? *args.frames : uint32_t(std::max(1.0, std::round(10.0 * s.fps)));
    if (frames > 0) scene::check_frame(s, frames - 1, "--frames: last frame");
    if (args.out) uniform_vertices(s, file);
    std::vector<double> frame_ms, agents_ms, pose_ms, skinmat_ms, skin_ms, cull_ms, visible_agents, skinned;
    std::string device_name = "cpu reference (double precision, 1 thread)";
    const bool culling = args.backend == Backend::Gpu && !args.no_cull && s.camera.has_value();
    std::optional<cpu::Frustum> frustum;
    FootTrack feet = make_foot_track(s, frames);
    std::optional<ConformanceReport> check;
    AgentStateErrors state_errors;
    std::vector<CharacterVertices> last_frame;
    uint64_t vertices = 0;
    Progress progress(frames);

    if (args.backend == Backend::Gpu) {
      GpuSession session(args.device, s.file_name);
      device_name = session.context().device_name();
      // Culling with the scene's camera (docs/gpu.md, "Culling and LOD"); the last frame runs unculled
      // when the check or --out needs every agent's vertices.
      if (culling) frustum = scene_frustum(s);
      GpuScene gpu(session.evaluator(), s, true, frustum ? &*frustum : nullptr);
      vertices = gpu.vertices_per_frame();
      std::vector<gpu::Evaluator::JointRef> refs;
      for (size_t f = 0; f < feet.feet.size(); ++f) refs.push_back({gpu.first_instance(feet.foot_agent[f]), feet.foot_joint[f]});
      std::vector<glm::mat4> foot_world(refs.size());
      for (uint32_t frame = 0; frame < frames; ++frame) {
        const bool uncull = frustum && frame + 1 == frames && (args.check_agents > 0 || args.out);
        if (uncull) gpu.set_cull(nullptr);
        gpu.run_frame(frame);
        const gpu::FrameTimings& t = session.evaluator().timings();
        if (frustum && !uncull) {
          size_t seen = 0;
          for (size_t a = 0; a < s.agents.size(); ++a) {
            const size_t meshes = s.models[s.characters[s.agents[a].character].model].meshes.size();
            bool any = false;
            for (size_t m = 0; m < meshes; ++m) any = any || !session.evaluator().culled(gpu.first_instance(a) + uint32_t(m));
            seen += any ? 1 : 0;
          }
          visible_agents.push_back(double(seen));
          cull_ms.push_back(t.cull_ms);
          skinned.push_back(double(t.vertices));
        }
        frame_ms.push_back(t.wall_ms);
        agents_ms.push_back(t.pre_stage_ms);
        pose_ms.push_back(t.sample_ms);
        skinmat_ms.push_back(t.compose_ms);
        skin_ms.push_back(t.skin_ms);
        if (!refs.empty()) {
          session.evaluator().read_joints(refs, foot_world);
          const std::vector<gpu::AgentState> states = gpu.states();
          for (size_t f = 0; f < refs.size(); ++f) feet.feet[f].push_back(glm::dvec3(foot_world[f][3]));
          for (size_t f = 0; f < feet.unlocked.size(); ++f) {
            // A locked leg's ankle before IK is in its lock record; any other foot is not moved by a lock.
            const int32_t leg = feet.foot_leg[f];
            feet.unlocked[f].push_back(leg < 0 ? feet.feet[f].back()
                                               : glm::dvec3(session.evaluator().resident_foot_lock(refs[f].instance, uint32_t(leg)).unlocked_end));
          }
          for (size_t a = 0; a < s.agents.size(); ++a) feet.speed[a].push_back(states[a].speed);
        }
        progress.update(frame + 1);
      }
      // Culled frames skin only the visible agents' vertices: the rate counts those (median frame).
      if (!skinned.empty()) vertices = uint64_t(summarize(skinned).median);
      if (args.check_agents > 0) check = check_scene_agents(s, gpu, frames - 1, args.check_agents, &state_errors);
      if (args.out) {
        for (size_t a = 0; a < s.agents.size(); ++a) {
          CharacterVertices cv;
          const size_t meshes = s.models[s.characters[s.agents[a].character].model].meshes.size();
          for (size_t m = 0; m < meshes; ++m) {
            const gpu::SkinnedOutput v = session.evaluator().skinned_vertices(gpu.first_instance(a) + uint32_t(m));
            cv.positions.insert(cv.positions.end(), v.positions.begin(), v.positions.end());
            cv.normals.insert(cv.normals.end(), v.normals.begin(), v.normals.end());
          }
          last_frame.push_back(std::move(cv));
        }
      }
      session.check_validation(s.file_name);
    } else {
      scene::SceneCursor cursor = scene::start_scene(s);
      LayerStack stack;
      std::vector<std::vector<scene::FootLockState>> locks(s.agents.size());
      for (size_t a = 0; a < s.agents.size(); ++a) locks[a] = scene::initial_foot_locks(s, a);
      std::vector<IkRequest> requests;
      std::vector<glm::dmat4> unlocked;
      for (uint32_t frame = 0; frame < frames; ++frame) {
        double agents = 0, pose = 0, skin = 0;
        const auto frame_start = Clock::now();
        const bool keep = frame + 1 == frames && args.out.has_value();
        size_t foot = 0;
        for (size_t a = 0; a < s.agents.size(); ++a) {
          const scene::Character& ch = s.characters[s.agents[a].character];
          const io::Asset& asset = s.models[ch.model];
          auto t0 = Clock::now();
          const scene::AgentFrame af = scene::agent_frame(s, a, frame, cursor.phase[a]);
          scene::agent_layer_stack(s, af, stack);
          agents += ms_since(t0);
          t0 = Clock::now();
          cpu::LocalPose local = cpu::sample_layer_stack(asset.skeleton, asset.clips, ch.masks, stack);
          std::vector<glm::dmat4> world = cpu::compose(asset.skeleton, local, af.world);
          if (!feet.unlocked.empty()) unlocked = world;
          requests.clear();
          scene::step_foot_locks(s, af, world, locks[a], requests);
          if (!requests.empty()) cpu::apply_ik(asset.skeleton, local, world, requests, af.world);
          pose += ms_since(t0);
          t0 = Clock::now();
          CharacterVertices cv;
          for (const SkinnedMesh& m : asset.meshes) {
            const cpu::SkinnedVertices v = cpu::skin_linear_blend(m, cpu::skinning_matrices(m, world));
            if (keep) append_vertices(cv, v);
          }
          skin += ms_since(t0);
          if (keep) last_frame.push_back(std::move(cv));
          for (uint32_t j : ch.feet) {
            if (!feet.unlocked.empty()) feet.unlocked[foot].push_back(glm::dvec3(unlocked[j][3]));
            feet.feet[foot++].push_back(glm::dvec3(world[j][3]));
          }
          feet.speed[a].push_back(af.motion.speed);
        }
        const auto t0 = Clock::now();
        scene::step_scene(s, cursor);
        agents += ms_since(t0);
        frame_ms.push_back(ms_since(frame_start));
        agents_ms.push_back(agents);
        pose_ms.push_back(pose);
        skinmat_ms.push_back(0.0);
        skin_ms.push_back(skin);
        progress.update(frame + 1);
      }
      for (const scene::Agent& a : s.agents) {
        for (const SkinnedMesh& m : s.models[s.characters[a.character].model].meshes) vertices += m.vertex_count();
      }
    }

    const scene::FootSlide slide = foot_slide(s, feet);
    const Summary frame = summarize(frame_ms), agents = summarize(agents_ms), pose = summarize(pose_ms);
    const Summary skinmat = summarize(skinmat_ms), skin = summarize(skin_ms);
    const Summary agents_per_s = rate_per_s(double(s.agents.size()), frame);
    const Summary vertices_per_s = rate_per_s(double(vertices), frame);
    const bool gpu = args.backend == Backend::Gpu;
    const Summary visible = summarize(visible_agents.empty() ? std::vector<double>{double(s.agents.size())} : visible_agents);
    const std::string non_finite = check ? check->non_finite_problem() : std::string();
    if (!non_finite.empty()) throw Error(file + ": GPU-vs-CPU check", non_finite);
    if (check && !state_errors.finite) throw Error(file + ": GPU-vs-CPU check: " + state_errors.worst, "not finite");
    // `--out -` puts the vertices on stdout: the report then goes to stderr.
    std::FILE* const report = args.out && is_stdout_path(*args.out) ? stderr : stdout;
    if (args.json) {
      nlohmann::ordered_json j;
      j["scene"] = json_text(s.file_name);
      j["backend"] = gpu ? "gpu" : "cpu";
      j["device"] = json_text(device_name);
      j["agents"] = s.agents.size();
      j["frames"] = frames;
      j["fps"] = s.fps;
      j["frame_ms"] = summary_json(frame);
      j["stage_ms"] = {{"agents", summary_json(agents)},
                       {"sample", summary_json(pose)},
                       {"compose", summary_json(skinmat)},
                       {"skin", summary_json(skin)}};
      if (frustum) j["stage_ms"]["cull"] = summary_json(summarize(cull_ms));
      j["culling"] = frustum.has_value();
      j["visible_agents"] = summary_json(visible);
      j["agents_per_s"] = summary_json(agents_per_s);
      j["skinned_vertices_per_s"] = summary_json(vertices_per_s);
      j["foot_slide"] = foot_slide_json(slide);
      if (!feet.unlocked.empty()) j["foot_slide_unlocked"] = foot_slide_json(foot_slide(s, feet, true));
      if (check) {
        j["check"] = check->to_json();
        j["agent_state"] = {{"agents", state_errors.agents},         {"frame", frames - 1},
                            {"distance_m", state_errors.distance},   {"speed_mps", state_errors.speed},
                            {"translation_m", state_errors.translation}, {"rotation", state_errors.rotation},
                            {"phase", state_errors.phase},            {"phase_tolerance", phase_tolerance(frames - 1)},
                            {"weights", state_errors.weight},         {"worst_ratio_to_limit", state_errors.worst_ratio},
                            {"pass", state_errors.pass()}};
      }
      write_report(report, dump_json(j, file, 2));
    } else {
      std::fprintf(report, "vkskin scene: %s, %zu agents, %u frames at %g fps, backend %s (%s)\n", printable(s.file_name).c_str(),
                  s.agents.size(), frames, s.fps, gpu ? "gpu" : "cpu", printable(device_name).c_str());
      std::fprintf(report, "%-40s %12s %12s %12s\n", "per frame", "median", "min", "max");
      auto row = [report](const char* name, const Summary& v, const char* unit, double scale) {
        std::fprintf(report, "%-40s %12.3f %12.3f %12.3f %s\n", name, v.median * scale, v.min * scale, v.max * scale, unit);
      };
      row("frame (wall)", frame, "ms", 1.0);
      row(gpu ? "  agents (GPU timestamps)" : "  agents (host clock)", agents, "ms", 1.0);
      row(gpu ? "  pose: sample + compose (GPU)" : "  pose: sample + compose (host)", pose, "ms", 1.0);
      if (frustum) row("  cull (GPU)", summarize(cull_ms), "ms", 1.0);
      if (gpu) row("  skinning matrices (GPU)", skinmat, "ms", 1.0);
      row(gpu ? "  skin (GPU timestamps)" : "  skin (host clock)", skin, "ms", 1.0);
      row(frustum ? "visible agents (culled frames)" : "visible agents (no culling)", visible, "", 1.0);
      row("agents/s", agents_per_s, "M/s", 1e-6);
      row("skinned vertices/s", vertices_per_s, "M/s", 1e-6);
      std::fprintf(report, "foot slide (%zu planted samples): median %.4f m/s, p95 %.4f m/s; of the agent's speed: median %.4f, "
                  "p95 %.4f\n",
                  slide.samples, slide.median_mps, slide.p95_mps, slide.median_fraction, slide.p95_fraction);
      if (!feet.unlocked.empty()) {
        const scene::FootSlide u = foot_slide(s, feet, true);
        std::fprintf(report, "foot slide without locking, same run (%zu planted samples): median %.4f m/s, p95 %.4f m/s; of the "
                    "agent's speed: median %.4f, p95 %.4f\n",
                    u.samples, u.median_mps, u.p95_mps, u.median_fraction, u.p95_fraction);
      }
      if (check) {
        std::fprintf(report, "agent state after %u frames (%zu agents): distance %.2e m, speed %.2e m/s, world %.2e m / %.2e, "
                    "phase %.2e (limit %.2e), weights %.2e  %s\n",
                    frames - 1, state_errors.agents, state_errors.distance, state_errors.speed, state_errors.translation,
                    state_errors.rotation, state_errors.phase, phase_tolerance(frames - 1), state_errors.weight,
                    state_errors.pass() ? "ok" : ("FAIL at " + state_errors.worst).c_str());
        check->print(report);
      }
    }
    if (check && (!check->pass() || !state_errors.pass())) {
      throw Error(file + ": GPU-vs-CPU check", "outside the SPEC section 6 tolerances");
    }
    if (out) {
      flush_stdout();
      out->write(vertex_bytes(last_frame, file));
      out->commit();
    }
    return 0;
  } catch (...) {
    return report_exception(file);
  }
}

}  // namespace vkskin::app
