// SPDX-License-Identifier: MIT
// vkskin bake: a scene's agents over frames [A, B) written as one glTF 2.0 binary (SPEC 11,
// docs/bake.md "Baked files"), from the scene library's CPU reference (double precision, rounded to the
// file's float32 once).
//
// Per agent: its phase at A (agent_phase_at: O(log A) + ramp frames), then per frame the closed-form
// agent frame and the SPEC 9 local pose (evaluate_agent_pose without skinning); the agent node
// carries T(position) Ry(heading) S(scale). --shard I/N bakes SPEC 11's agent range only, and the
// shards merge (vkskin merge) into the unsharded bytes: every shard carries the same scene
// identity, frame range and character section.
#include "app/commands.hpp"
#include "app/common.hpp"
#include "app/output.hpp"
#include "app/parse.hpp"

#include "vkskin/io/gltf_writer.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"
#include "vkskin/scene/foot_lock.hpp"
#include "vkskin/scene/evaluate.hpp"
#include "vkskin/scene/scene.hpp"

#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>

namespace vkskin::app {

namespace {

// FNV-1a 64 (Fowler, Noll, Vo) over the bytes of every file the bake depends on.
struct Fnv1a64 {
  uint64_t hash = 0xcbf29ce484222325ull;
  void add(std::string_view bytes) {
    for (unsigned char c : bytes) hash = (hash ^ c) * 0x100000001b3ull;
  }
};

std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(printable(path.filename().string()), "cannot be read again for the scene identity");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// "fnv1a64:<16 hex digits>" of the scene file, then each model file in scene order.
std::string scene_identity(const std::string& scene_path, const scene::Scene& scene) {
  Fnv1a64 h;
  h.add(read_bytes(scene_path));
  for (const auto& model : scene.model_paths) h.add(read_bytes(model));
  char text[32];
  std::snprintf(text, sizeof text, "fnv1a64:%016llx", static_cast<unsigned long long>(h.hash));
  return text;
}

Transform to_transform(const glm::dvec3& t, const glm::dquat& r, const glm::dvec3& s) {
  return {glm::vec3(t), glm::quat(r), glm::vec3(s)};
}

// The agent node's TRS: world = T(position) Ry(heading) S(scale) (scene/motion.hpp), so the
// heading's cosine and sine are the world's first column over the scale.
Transform agent_motion(const scene::AgentFrame& frame, double scale) {
  const double heading = std::atan2(-frame.world[0][2], frame.world[0][0]);
  const glm::dquat ry(std::cos(heading / 2), 0.0, std::sin(heading / 2), 0.0);
  return to_transform(glm::dvec3(frame.world[3]), ry, glm::dvec3(scale));
}

}  // namespace

uint64_t default_bake_end(const scene::Scene& scene) {
  // The frame after the last arrival of a `stop` agent; a loop / pingpong agent counts as
  // arriving after its ramp and one lap of its path at cruise (docs/bake.md "Baked files").
  double last = 0.0;
  for (const scene::Agent& agent : scene.agents) {
    const scene::MotionProfile& m = agent.motion;
    const double end = m.end == scene::EndMode::Stop ? m.end_time : m.start + m.ease_in + m.length / m.cruise;
    last = std::max(last, end);
  }
  const double frames = std::ceil(last * scene.fps - 1e-9);
  return uint64_t(std::min(frames, double(kMaxBakeFrames - 1))) + 1;
}

void parse_frame_range(const std::string& text, uint64_t& begin, uint64_t& end) {
  const size_t colon = text.find(':');
  if (colon == std::string::npos || text.find(':', colon + 1) != std::string::npos) {
    throw bad_option("--frames", text, "expected A:B (frames A to B - 1)");
  }
  const std::string_view view(text);
  begin = parse_count(view.substr(0, colon), "--frames", 0, kMaxBakeFrames - 1);
  end = parse_count(view.substr(colon + 1), "--frames", 1, kMaxBakeFrames);
  if (end <= begin) throw bad_option("--frames", text, "B must be greater than A");
}

void parse_shard(const std::string& text, uint32_t& index, uint32_t& count) {
  const size_t slash = text.find('/');
  if (slash == std::string::npos) throw bad_option("--shard", text, "expected I/N (shard I of N, I in 0..N-1)");
  const std::string_view view(text);
  count = uint32_t(parse_count(view.substr(slash + 1), "--shard", 1, scene::kMaxAgents));
  index = uint32_t(parse_count(view.substr(0, slash), "--shard", 0, UINT32_MAX));
  if (index >= count) throw bad_option("--shard", text, "the shard index must be in 0..N-1");
}

int run_bake(const BakeArgs& args) {
  const std::string file = file_label(args.file);
  try {
    // Created first: a bad --out fails before any work; nothing is left when anything fails.
    OutputFile out(args.out, {args.file});
    const scene::Scene scene = scene::load_scene(args.file);
    out.protect(scene.sources);
    for (const io::Asset& model : scene.models) print_warnings(model);
    const uint64_t begin = args.frames ? args.frames->first : 0;
    const uint64_t end = args.frames ? args.frames->second : default_bake_end(scene);
    scene::check_frame(scene, end - 1, "--frames: last frame");
    const uint32_t total = uint32_t(scene.agents.size());
    if (args.shard_count > total && total > 0) {
      // Allowed (SPEC's ranges give empty shards), but worth saying.
      print_diagnostic("warning", file + ": --shard: " + std::to_string(args.shard_count) +
                                      " shards for " + std::to_string(total) + " agents: some are empty");
    }
    const io::AgentRange range = io::shard_agents(args.shard_index, args.shard_count, total);
    // Every agent's keys are held until the file is written (40 bytes a TRS, as in the file), and
    // a bake vkskin could not load again is of no use: refuse up front, before any work, what would
    // exceed io::kMaxBakeFileBytes rather than run for minutes (SPEC 8; docs/bake.md "Baked files").
    uint64_t key_bytes = 0;
    for (const io::Asset& model : scene.models) {
      for (const SkinnedMesh& m : model.meshes) {
        key_bytes += m.vertex_count() * (64 + 36 * m.morph_targets.size()) + m.indices.size() * 4;  // dense targets
      }
    }
    for (uint32_t a = range.begin; a < range.end; ++a) {
      const scene::Character& character = scene.characters[scene.agents[a].character];
      key_bytes += (end - begin) * ((1 + scene.models[character.model].skeleton.joint_count()) * sizeof(Transform) +
                                    4 * io::morph_weight_count(scene.models[character.model]));
    }
    if (key_bytes > io::kMaxBakeFileBytes) {
      throw Error(file + ": bake", std::to_string(range.end - range.begin) + " agents x " + std::to_string(end - begin) +
                                       " frames would make a file of up to " + std::to_string(key_bytes >> 20) +
                                       " MiB, more than vkskin reads (" + std::to_string(io::kMaxBakeFileBytes >> 20) +
                                       " MiB): use --shard I/N or --frames A:B");
    }

    std::vector<io::BakeAgent> agents;
    agents.reserve(range.end - range.begin);
    for (uint32_t a = range.begin; a < range.end; ++a) {
      const scene::Character& character = scene.characters[scene.agents[a].character];
      const size_t joints = scene.models[character.model].skeleton.joint_count();
      io::BakeAgent baked;
      baked.character = character.model;
      baked.name = "agent " + std::to_string(a);
      baked.motion.reserve(end - begin);
      baked.joints.reserve((end - begin) * joints);
      const scene::PhaseSchedule schedule = scene::phase_schedule(scene, a);
      double phase = scene::agent_phase_at(scene, a, begin, schedule);
      double cruise_phase = begin > schedule.cruise ? scene::agent_phase_at(scene, a, schedule.cruise, schedule) : phase;
      std::vector<scene::FootLockState> locks = scene::foot_locks_before(scene, a, begin);
      const io::Asset& model = scene.models[character.model];
      const size_t morph_weights = io::morph_weight_count(model);
      baked.morph_weights.reserve((end - begin) * morph_weights);
      LayerStack stack;
      std::vector<double> weights, scratch;
      for (uint64_t f = begin; f < end; ++f) {
        const scene::AgentFrame frame = scene::agent_frame(scene, a, f, phase);
        const scene::AgentPose pose = scene::evaluate_agent_pose_ik(scene, frame, locks, false);
        baked.motion.push_back(agent_motion(frame, character.scale));
        for (size_t j = 0; j < joints; ++j) {
          baked.joints.push_back(to_transform(pose.local.translation[j], pose.local.rotation[j], pose.local.scale[j]));
        }
        if (morph_weights > 0) {
          // SPEC 14: the stack's weights, as the scene reference morphs with them.
          scene::agent_layer_stack(scene, frame, stack);
          for (size_t m = 0; m < model.meshes.size(); ++m) {
            const size_t n = model.meshes[m].morph_targets.size();
            weights.resize(n);
            scratch.resize(2 * n);
            scene::agent_morph_weights(scene, frame, stack, m, weights, scratch);
            for (double w : weights) baked.morph_weights.push_back(float(w));
          }
        }
        phase = scene::next_phase(scene, a, schedule, f, phase, cruise_phase);
      }
      agents.push_back(std::move(baked));
    }

    io::BakeInput input;
    input.characters = scene.models;
    input.agents = agents;
    input.agent_begin = range.begin;
    input.total_agents = total;
    input.frame_begin = uint32_t(begin);
    input.frame_end = uint32_t(end);
    input.fps = scene.fps;
    input.scene_id = scene_identity(args.file, scene);
    out.write(io::write_bake_glb(input));
    out.commit();
    return 0;
  } catch (...) {
    return report_exception(file);
  }
}

}  // namespace vkskin::app
