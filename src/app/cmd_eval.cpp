// vkskin eval: one pose of a file, exactly SPEC section 4.
//
// The JSON is streamed: every number of the pose is checked first (SPEC section 8: a non-finite
// number is an error naming its item, and nothing may have been written by then, stdout included),
// then the object is written piece by piece through a small buffer. Numbers and strings come out
// byte for byte as nlohmann's dump() printed them from a DOM before (shortest round-trip doubles
// via nlohmann's own to_chars, strings through json_text and dump()'s escaping), without building
// the DOM or the whole text: a pose costs what the evaluator holds, not ~30x its numbers.
#include "app/commands.hpp"
#include "app/common.hpp"
#include "app/evaluate.hpp"
#include "app/gpu_session.hpp"
#include "app/json_writer.hpp"
#include "app/layers_cli.hpp"
#include "app/output.hpp"

#include "cpu/layers.hpp"
#include "model/error.hpp"

#include <nlohmann/json.hpp>

#include <charconv>
#include <cmath>
#include <cstdio>

namespace vkskin::app {
namespace {

// SPEC section 8: the first non-finite number in SPEC 4 order (nodes, then primitives: positions,
// then normals) is an error naming its item, before anything is written. A mesh shared by several
// primitives is checked once, at its first primitive (the one an error would name).
//
// `Pose` gives nodes(), world(n) (node n's world matrix) and primitives() (parallel to
// Asset::meshes): the GPU's AssetPose or the CPU's StreamedPose.
template <class Pose>
void check_pose(const io::Asset& asset, const std::string& file, const Pose& pose) {
  for (size_t n = 0; n < pose.nodes(); ++n) {
    const glm::dmat4 world = pose.world(n);
    for (int c = 0; c < 4; ++c) {
      for (int r = 0; r < 4; ++r) {
        if (!std::isfinite(world[c][r])) {
          throw Error(file + ": node " + std::to_string(n), "world matrix is not finite");
        }
      }
    }
  }
  const std::vector<PrimitiveResult>& results = pose.primitives();
  std::vector<bool> checked(results.size(), false);
  for (size_t p = 0; p < asset.primitives.size(); ++p) {
    const size_t m = asset.primitives[p].mesh_index;
    if (m >= results.size()) throw Error(file + ": primitive " + std::to_string(p), "has no result");
    if (checked[m]) continue;
    const PrimitiveResult& r = results[m];
    for (const auto& [v, what] : {std::pair{&r.positions, "position"}, std::pair{&r.normals, "normal"}}) {
      for (size_t k = 0; k < v->size(); ++k) {
        const glm::dvec3& x = (*v)[k];
        if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z)) {
          throw Error(file + ": primitive " + std::to_string(p) + ": vertex " + std::to_string(k),
                      std::string(what) + " is not finite");
        }
      }
    }
    checked[m] = true;
  }
}

void write_clip_fields(JsonWriter& w, const io::Asset& asset, std::optional<size_t> clip) {
  w.raw(",\"clip\":");
  if (clip) {
    w.integer(*clip);
  } else {
    w.raw("null");
  }
  // An unnamed animation has a null name, as in the glTF JSON.
  w.raw(",\"clip_name\":");
  if (clip && !asset.clips[*clip].name.empty()) {
    w.string(asset.clips[*clip].name);
  } else {
    w.raw("null");
  }
}

// SPEC section 4, compact, keys in this order, a final newline (what dump_json printed). With
// `layers`, the "layers" echo of the stack (SPEC 9) replaces "clip" and "clip_name".
template <class Pose>
void write_eval_json(JsonWriter& w, const io::Asset& asset, std::optional<size_t> clip, double time, Backend backend,
                     const Pose& pose, const ResolvedLayers* layers) {
  w.raw("{\"model\":");
  w.string(asset.file_name);
  if (layers != nullptr) {
    // A few numbers and names per layer: nlohmann prints them as it prints the rest.
    w.raw(",\"layers\":");
    w.raw(layers_json(asset, *layers).dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace));
  } else {
    write_clip_fields(w, asset, clip);
  }
  w.raw(",\"time\":");
  w.number(time);
  w.raw(backend == Backend::Gpu ? ",\"backend\":\"gpu\"" : ",\"backend\":\"cpu\"");
  w.raw(",\"nodes\":[");
  for (size_t n = 0; n < pose.nodes(); ++n) {
    w.raw(n > 0 ? ",{\"index\":" : "{\"index\":");
    w.integer(n);
    w.raw(",\"name\":");
    w.string(asset.skeleton.names[asset.joint_of_node[n]]);
    w.raw(",\"world\":[");
    const glm::dmat4 world = pose.world(n);
    for (int c = 0; c < 4; ++c) {
      for (int r = 0; r < 4; ++r) {
        if (c + r > 0) w.raw(',');
        w.number(world[c][r]);
      }
    }
    w.raw("]}");
  }
  w.raw("],\"primitives\":[");
  for (size_t p = 0; p < asset.primitives.size(); ++p) {
    const io::SkinnedPrimitive& sp = asset.primitives[p];
    // Primitives sharing a mesh print its one result again.
    const PrimitiveResult& r = pose.primitives()[sp.mesh_index];
    write_primitive(w, sp, r.positions, r.normals, p == 0);
  }
  w.raw("]}\n");
  w.flush();
}

// The GPU's pose as read back: float32 world matrices, printed as the doubles they convert to.
struct GpuPoseView {
  const io::Asset& asset;
  const GpuStreamedPose& pose;
  size_t nodes() const { return asset.joint_of_node.size(); }
  glm::dmat4 world(size_t n) const { return glm::dmat4(pose.joint_world.at(size_t(asset.joint_of_node[n]))); }
  const std::vector<PrimitiveResult>& primitives() const { return pose.primitives; }
};

// The CPU's pose: a node's world matrix recomputed on demand unless it is a parent or skin joint.
struct CpuPoseView {
  const io::Asset& asset;
  const StreamedPose& pose;
  size_t nodes() const { return asset.joint_of_node.size(); }
  glm::dmat4 world(size_t n) const { return pose.joints.world(size_t(asset.joint_of_node[n])); }
  const std::vector<PrimitiveResult>& primitives() const { return pose.primitives; }
};

// A pose held whole in file order (a layer stack's, from evaluate_cpu_pose).
struct AssetPoseView {
  const AssetPose& pose;
  size_t nodes() const { return pose.node_world.size(); }
  glm::dmat4 world(size_t n) const { return pose.node_world[n]; }
  const std::vector<PrimitiveResult>& primitives() const { return pose.primitives; }
};

template <class Pose>
void check_and_write(const io::Asset& asset, const std::string& file, std::optional<size_t> clip, double time,
                     Backend backend, const Pose& pose, OutputFile* out, const ResolvedLayers* layers = nullptr) {
  // Everything is checked before the first byte goes out: stdout cannot be taken back.
  if (!std::isfinite(time)) throw Error(file + ": --time", "is not finite");
  check_pose(asset, file, pose);
  JsonWriter writer(out);
  write_eval_json(writer, asset, clip, time, backend, pose, layers);
}

// eval --layer: a layer stack (SPEC 9) on either backend, written as eval_json writes a clip.
int run_eval_layers(const EvalArgs& args, const std::string& file) {
  try {
    std::optional<OutputFile> out;
    if (args.out) out.emplace(*args.out, std::vector<std::string>{args.file});
    io::Asset asset = io::load_model(args.file);
    print_warnings(asset);
    const ResolvedLayers layers = resolve_layers(asset, args.layers, args.time);
    if (args.backend == Backend::Gpu) {
      GpuStreamedPose pose;
      {
        GpuSession session(args.device, asset.file_name);
        const GpuAsset uploaded = upload_asset(session.evaluator(), asset);
        const std::vector<gpu::Layer> records = upload_layer_stack(session.evaluator(), uploaded, layers.stack, layers.masks);
        pose = evaluate_gpu_layers_streamed(session.evaluator(), uploaded, asset, records, args.dual_quaternion);
        session.check_validation(asset.file_name);
      }
      check_and_write(asset, file, std::nullopt, args.time, args.backend, GpuPoseView{asset, pose},
                      out ? &*out : nullptr, &layers);
      if (out) out->commit();
      return 0;
    }
    const cpu::LocalPose local = cpu::sample_layer_stack(asset.skeleton, asset.clips, layers.masks, layers.stack);
    const AssetPose pose = evaluate_cpu_pose(asset, local, args.dual_quaternion);
    check_and_write(asset, file, std::nullopt, args.time, args.backend, AssetPoseView{pose}, out ? &*out : nullptr,
                    &layers);
    if (out) out->commit();
    return 0;
  } catch (...) {
    return report_exception(file);
  }
}

}  // namespace

int run_eval(const EvalArgs& args) {
  const std::string file = file_label(args.file);
  if (is_scene_file(args.file)) return run_eval_scene(args);
  if (args.frame || args.agents) return report_error(file + ": --frame/--agents: only for a scene file (.json)");
  if (!args.layers.empty()) return run_eval_layers(args, file);
  try {
    // Created first: a bad --out fails before any work, and the temporary file it holds is
    // removed when anything below fails.
    std::optional<OutputFile> out;
    if (args.out) out.emplace(*args.out, std::vector<std::string>{args.file});
    io::Asset asset = io::load_model(args.file);
    print_warnings(asset);
    const std::optional<size_t> clip = resolve_clip(asset, args.clip);
    OutputFile* const to = out ? &*out : nullptr;
    if (args.backend == Backend::Gpu) {
      GpuStreamedPose pose;
      {
        GpuSession session(args.device, asset.file_name);
        const GpuAsset uploaded = upload_asset(session.evaluator(), asset);
        pose = evaluate_gpu_streamed(session.evaluator(), uploaded, asset, clip, args.time, args.dual_quaternion);
        session.check_validation(asset.file_name);
      }
      check_and_write(asset, file, clip, args.time, args.backend, GpuPoseView{asset, pose}, to);
    } else {
      const StreamedPose pose = evaluate_cpu_streamed(asset, clip, args.time, args.dual_quaternion);
      check_and_write(asset, file, clip, args.time, args.backend, CpuPoseView{asset, pose}, to);
    }
    if (out) out->commit();
    return 0;
  } catch (...) {
    return report_exception(file);
  }
}

}  // namespace vkskin::app
