// SPDX-License-Identifier: MIT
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
#include "vkskin/runtime/evaluate.hpp"
#include "app/gpu_session.hpp"
#include "app/json_writer.hpp"
#include "app/layers_cli.hpp"
#include "app/output.hpp"

#include "vkskin/cpu/ik.hpp"
#include "vkskin/cpu/layers.hpp"
#include "vkskin/io/ik_file.hpp"
#include "vkskin/model/error.hpp"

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
    for (size_t k = 0; k < r.morph_weights.size(); ++k) {
      if (!std::isfinite(r.morph_weights[k])) {
        throw Error(file + ": primitive " + std::to_string(p) + ": morph weight " + std::to_string(k), "is not finite");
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

// What eval adds to a plain clip's pose: the layer stack it came from, the IK outcome.
struct PoseExtras {
  const ResolvedLayers* layers = nullptr;
  const std::vector<bool>* ik_reached = nullptr;
};

// SPEC section 4, compact, keys in this order, a final newline (what dump_json printed). With
// `layers`, the "layers" echo of the stack (SPEC 9) replaces "clip" and "clip_name"; with IK,
// "ik": [{"reached": bool}] follows "primitives" (SPEC 13).
template <class Pose>
void write_eval_json(JsonWriter& w, const io::Asset& asset, std::optional<size_t> clip, double time, Backend backend,
                     const Pose& pose, PoseExtras extras) {
  const ResolvedLayers* layers = extras.layers;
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
    write_primitive(w, sp, r.positions, r.normals, r.morph_weights, p == 0);
  }
  w.raw("]");
  if (extras.ik_reached != nullptr) {
    w.raw(",\"ik\":[");
    for (size_t k = 0; k < extras.ik_reached->size(); ++k) {
      w.raw(k > 0 ? "," : "");
      w.raw((*extras.ik_reached)[k] ? "{\"reached\":true}" : "{\"reached\":false}");
    }
    w.raw("]");
  }
  w.raw("}\n");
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
                     Backend backend, const Pose& pose, OutputFile* out, PoseExtras extras = {}) {
  // Everything is checked before the first byte goes out: stdout cannot be taken back.
  if (!std::isfinite(time)) throw Error(file + ": --time", "is not finite");
  check_pose(asset, file, pose);
  JsonWriter writer(out);
  write_eval_json(writer, asset, clip, time, backend, pose, extras);
}

// eval --layer and/or --ik: a layer stack (SPEC 9) or a clip, then IK requests (SPEC 13), on
// either backend, written as a plain clip's pose is.
int run_eval_posed(const EvalArgs& args, const std::string& file) {
  try {
    std::optional<OutputFile> out;
    std::vector<std::string> inputs{args.file};
    if (args.ik) inputs.push_back(*args.ik);
    if (args.out) out.emplace(*args.out, inputs);
    io::Asset asset = io::load_model(args.file);
    if (out) out->protect(asset.sources);
    print_warnings(asset);
    std::optional<ResolvedLayers> layers;
    std::optional<size_t> clip;
    if (!args.layers.empty()) {
      layers = resolve_layers(asset, args.layers, args.time);
    } else {
      clip = resolve_clip(asset, args.clip);
    }
    // IK errors name the IK file, not the model.
    const std::string ik_file = args.ik ? file_label(*args.ik) : std::string();
    std::vector<IkRequest> ik;
    if (args.ik) {
      try {
        ik = io::load_ik_requests(*args.ik, asset);
      } catch (const Error& e) {
        return report_error(e.what());
      }
    }
    std::vector<bool> reached;
    const PoseExtras extras{layers ? &*layers : nullptr, args.ik ? &reached : nullptr};
    OutputFile* const to = out ? &*out : nullptr;
    if (args.backend == Backend::Gpu) {
      GpuStreamedPose pose;
      {
        GpuSession session(args.device, asset.file_name);
        GpuAsset uploaded = upload_asset(session.evaluator(), asset);
        const std::vector<Layer> records =
            layers ? upload_layer_stack(session.evaluator(), uploaded, layers->stack, layers->masks) : std::vector<Layer>{};
        const MorphWeights weights = layers ? layer_morph_weights(asset, layers->masks, layers->stack)
                                            : clip_morph_weights(asset, clip, args.time);
        try {
          pose = evaluate_gpu_ik_streamed(session.evaluator(), uploaded, asset, clip, args.time, records, weights, ik,
                                          args.dual_quaternion, reached);
        } catch (const Error& e) {
          if (e.item().rfind("ik request ", 0) == 0) return report_error(ik_file + ": " + e.what());
          throw;
        }
        session.check_validation(asset.file_name);
      }
      check_and_write(asset, file, clip, args.time, args.backend, GpuPoseView{asset, pose}, to, extras);
      if (out) out->commit();
      return 0;
    }
    PoseInput input;
    input.clip = clip;
    input.time = args.time;
    if (layers) {
      input.layers = &layers->stack;
      input.masks = layers->masks;
    }
    input.ik = ik;
    input.dual_quaternion = args.dual_quaternion;
    AssetPose pose;
    try {
      pose = evaluate_cpu(asset, input, &reached);
    } catch (const Error& e) {
      if (e.item().rfind("ik request ", 0) == 0) return report_error(ik_file + ": " + e.what());
      throw;
    }
    check_and_write(asset, file, clip, args.time, args.backend, AssetPoseView{pose}, to, extras);
    if (out) out->commit();
    return 0;
  } catch (...) {
    return report_exception(file);
  }
}

}  // namespace

void check_rest_pose(const io::Asset& asset, const std::string& file) {
  const StreamedPose pose = evaluate_cpu_streamed(asset, std::nullopt, 0.0);
  check_pose(asset, file, CpuPoseView{asset, pose});
}

int run_eval(const EvalArgs& args) {
  const std::string file = file_label(args.file);
  if (is_scene_file(args.file)) return run_eval_scene(args);
  if (args.frame || args.agents) return report_error(file + ": --frame/--agents: only for a scene file (.json)");
  if (!args.layers.empty() || args.ik) return run_eval_posed(args, file);
  try {
    // Created first: a bad --out fails before any work, and the temporary file it holds is
    // removed when anything below fails.
    std::optional<OutputFile> out;
    if (args.out) out.emplace(*args.out, std::vector<std::string>{args.file});
    io::Asset asset = io::load_model(args.file);
    if (out) out->protect(asset.sources);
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
