// SPDX-License-Identifier: MIT
// vkskin snapshot SCENE.json (SPEC 11, docs/snapshots.md "Snapshots"): frames of a scene drawn headless.
//
// Per frame, one layered GPU instance per agent and skinned mesh: the agent's world and its SPEC 9
// stack from the scene library (agent_layer_stack: two locomotion slots, then the agent's layers)
// as Layer records; masks (per character) and reference poses (per distinct clip and time)
// are uploaded once. The renderer draws every instance straight from the evaluator's output, one
// colour per agent (render::agent_color). The phases start at A (cursor_at: O(log A) + ramp frames
// per agent) and advance frame by frame (step_scene): --frames A:B costs O(agents x (B - A)).
#include "app/commands.hpp"
#include "app/common.hpp"
#include "vkskin/runtime/evaluate.hpp"
#include "app/gpu_session.hpp"
#include "app/output.hpp"
#include "vkskin/cpu/layers.hpp"

#include "vkskin/model/error.hpp"
#include "vkskin/render/png.hpp"
#include "vkskin/render/renderer.hpp"
#include "vkskin/scene/evaluate.hpp"
#include "vkskin/scene/foot_lock.hpp"
#include "vkskin/scene/scene.hpp"

#include <cstdio>
#include <filesystem>

namespace vkskin::app {

namespace {

// Pictures already in place; removed unless the command succeeds (SPEC 8: no file is left
// behind by a failed command, including the frames before the failure).
struct CommittedFiles {
  std::vector<std::string> paths;
  bool keep = false;
  ~CommittedFiles() {
    if (keep) return;
    std::error_code ignored;
    for (const std::string& p : paths) std::filesystem::remove(p, ignored);
  }
};

// --frame N: --out or the scene's stem + ".png"; --frames A:B: that name without its extension
// + "_%04d.png" per frame.
std::string picture_path(const SnapshotArgs& args, bool several, uint64_t frame) {
  const std::filesystem::path base = args.out ? std::filesystem::path(*args.out)
                                              : std::filesystem::path(std::filesystem::path(args.file).stem().string() + ".png");
  if (!several) return base.string();
  char suffix[32];
  std::snprintf(suffix, sizeof suffix, "_%04llu.png", static_cast<unsigned long long>(frame));
  std::filesystem::path p = base;
  p.replace_extension();
  return p.string() + suffix;
}

// The scene's GPU side: models, their render meshes, the characters' masks and the references.
struct SceneUpload {
  std::vector<GpuAsset> models;
  std::vector<std::vector<uint32_t>> render_meshes;  // per model, per Asset::meshes entry
  std::vector<std::vector<MaskId>> masks;            // per character, per Character::masks entry
  std::vector<std::vector<ReferenceId>> references;  // per character, per Character::references entry
};

SceneUpload upload_scene(const scene::Scene& scene, gpu::Evaluator& evaluator, render::Renderer& renderer) {
  SceneUpload up;
  for (const io::Asset& model : scene.models) {
    up.models.push_back(upload_asset(evaluator, model));
    std::vector<uint32_t>& meshes = up.render_meshes.emplace_back();
    for (const SkinnedMesh& mesh : model.meshes) meshes.push_back(renderer.add_mesh(mesh));
  }
  for (const scene::Character& character : scene.characters) {
    const GpuAsset& model = up.models[character.model];
    std::vector<MaskId>& ids = up.masks.emplace_back();
    for (const JointMask& mask : character.masks) ids.push_back(evaluator.add_mask(model.skeleton, mask));
    std::vector<ReferenceId>& refs = up.references.emplace_back();
    for (const LayerReference& r : character.references) {
      refs.push_back(evaluator.add_reference_pose(model.clips[r.clip.value], r.time));
    }
  }
  return up;
}

void append_records(const SceneUpload& up, uint32_t model, uint32_t character, const LayerStack& stack,
                    std::vector<Layer>& out) {
  for (Layer l : stack.layers) {
    l.clip = up.models[model].clips[l.clip.value];
    if (l.mask != kNoMask) l.mask = up.masks[character].at(l.mask.value);
    if (l.reference != kNoReference) l.reference = up.references[character].at(l.reference.value);
    out.push_back(l);
  }
}

}  // namespace

int run_scene_snapshot(const SnapshotArgs& args) {
  const std::string file = file_label(args.file);
  CommittedFiles committed;
  try {
    if (args.clip) throw Error("command line: --clip", "a scene plays its own clips (use --frame N)");
    if (args.time_given) throw Error("command line: --time", "a scene is drawn at a frame (use --frame N or --frames A:B)");
    const bool several = args.frames.has_value();
    const uint64_t begin = several ? args.frames->first : args.frame.value_or(0);
    const uint64_t end = several ? args.frames->second : begin + 1;
    if (several && args.out && is_stdout_path(*args.out)) {
      throw OutputError("-: --out", "--frames writes one picture per frame, which cannot all go to stdout");
    }
    // Checked before any work: a bad --out fails first.
    for (uint64_t f = begin; f < end; ++f) check_output_path(picture_path(args, several, f), {args.file});

    const scene::Scene scene = scene::load_scene(args.file);
    scene::check_frame(scene, end - 1);
    for (uint64_t f = begin; f < end; ++f) check_output_path(picture_path(args, several, f), scene.sources);
    for (const io::Asset& model : scene.models) print_warnings(model);
    for (const io::Asset& model : scene.models) {
      if (model.meshes.empty()) throw Error(model.file_name, "has no skinned mesh to draw");
    }
    GpuSession session(args.device, scene.file_name);
    gpu::Evaluator& evaluator = session.evaluator();
    render::Renderer renderer(session.context());
    const SceneUpload up = upload_scene(scene, evaluator, renderer);

    gpu::FrameOptions options;
    options.skinning = args.dual_quaternion ? gpu::SkinningMethod::DualQuaternion : gpu::SkinningMethod::LinearBlend;
    render::SnapshotRequest request;
    request.width = args.width;
    request.height = args.height;
    request.grid = args.grid;
    if (args.camera) {
      render::Camera camera;
      camera.eye = glm::vec3(float(args.camera->eye[0]), float(args.camera->eye[1]), float(args.camera->eye[2]));
      camera.target = glm::vec3(float(args.camera->target[0]), float(args.camera->target[1]), float(args.camera->target[2]));
      request.camera = camera;
    } else if (scene.camera) {
      request.camera = render::Camera{glm::vec3(scene.camera->eye), glm::vec3(scene.camera->target), float(scene.camera->fov_y_deg)};
    }

    scene::SceneCursor cursor = scene::cursor_at(scene, begin);
    // Foot locks and look-ats (SPEC 13): the lock state is stepped here on the reference's
    // unlocked pose and the frame's requests go to the evaluator as fixed requests.
    const bool ik_on = scene::scene_has_ik(scene);
    std::vector<std::vector<scene::FootLockState>> locks(scene.agents.size());
    if (ik_on) {
      for (size_t a = 0; a < scene.agents.size(); ++a) locks[a] = scene::foot_locks_before(scene, a, begin);
    }
    std::vector<IkRequest> ik, agent_ik;
    std::vector<gpu::Instance> instances;
    std::vector<Layer> layers;
    std::vector<uint32_t> instance_agent, instance_mesh;
    std::vector<render::DrawItem> items;
    LayerStack stack;
    std::vector<float> morph_weights;           // SPEC 14: the frame's weights, per morphed instance
    std::vector<double> mesh_weights, scratch;  // one mesh's, in double
    for (uint64_t f = begin; f < end; ++f) {
      instances.clear();
      layers.clear();
      morph_weights.clear();
      instance_agent.clear();
      instance_mesh.clear();
      ik.clear();
      for (size_t a = 0; a < scene.agents.size(); ++a) {
        const scene::AgentFrame frame = scene::agent_frame(scene, a, f, cursor.phase[a]);
        scene::agent_layer_stack(scene, frame, stack);
        const uint32_t character = scene.agents[a].character;
        const uint32_t model = scene.characters[character].model;
        agent_ik.clear();
        if (ik_on) {
          const scene::Character& ch = scene.characters[character];
          const io::Asset& asset = scene.models[model];
          const std::vector<glm::dmat4> world = cpu::compose(
              asset.skeleton, cpu::sample_layer_stack(asset.skeleton, asset.clips, ch.masks, stack), frame.world);
          scene::step_foot_locks(scene, frame, world, locks[a], agent_ik);
        }
        const uint32_t first = uint32_t(layers.size());
        append_records(up, model, character, stack, layers);
        for (size_t m = 0; m < scene.models[model].meshes.size(); ++m) {
          gpu::Instance instance;
          instance.skeleton = up.models[model].skeleton;
          instance.mesh = up.models[model].meshes[m];
          instance.world = glm::mat4(frame.world);
          instance.layer_first = first;
          instance.layer_count = uint32_t(stack.layers.size());
          instance.ik_first = uint32_t(ik.size());
          instance.ik_count = uint32_t(agent_ik.size());
          if (const size_t n = scene.models[model].meshes[m].morph_targets.size(); n > 0) {
            // The stack's weights (the scene reference's, rounded to float once).
            mesh_weights.resize(n);
            scratch.resize(2 * n);
            scene::agent_morph_weights(scene, frame, stack, m, mesh_weights, scratch);
            instance.morph_first = uint32_t(morph_weights.size());
            morph_weights.insert(morph_weights.end(), mesh_weights.begin(), mesh_weights.end());
          }
          ik.insert(ik.end(), agent_ik.begin(), agent_ik.end());
          instances.push_back(instance);
          instance_agent.push_back(uint32_t(a));
          instance_mesh.push_back(uint32_t(m));
        }
      }
      options.morph_weights = morph_weights;
      const gpu::Status status = evaluator.evaluate(instances, layers, ik, options);
      if (!status) throw Error(scene.file_name + ": frame " + std::to_string(f) + ": gpu", gpu::describe(status));
      items.clear();
      for (size_t i = 0; i < instances.size(); ++i) {
        const uint32_t model = scene.characters[scene.agents[instance_agent[i]].character].model;
        render::DrawItem item;
        item.mesh = up.render_meshes[model][instance_mesh[i]];
        item.vertices = evaluator.vertex_range(uint32_t(i));
        item.has_normals = !scene.models[model].meshes[instance_mesh[i]].normals.empty();
        item.color = render::agent_color(instance_agent[i]);
        items.push_back(item);
      }
      request.items = items;
      const render::Picture picture = renderer.render(request);
      session.check_validation(scene.file_name);
      const std::string path = picture_path(args, several, f);
      OutputFile out(path, {args.file});
      out.protect(scene.sources);
      out.write(render::encode_png(picture.rgba, picture.width, picture.height));
      out.commit();
      committed.paths.push_back(path);
      scene::step_scene(scene, cursor);
    }
    committed.keep = true;
    return 0;
  } catch (...) {
    return report_exception(file);
  }
}

}  // namespace vkskin::app
