// vkskin eval: one pose of a file, exactly SPEC section 4.
#include "app/commands.hpp"
#include "app/common.hpp"
#include "app/evaluate.hpp"
#include "app/gpu_session.hpp"
#include "app/layers_cli.hpp"
#include "app/output.hpp"

#include "cpu/layers.hpp"
#include "model/error.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>

namespace vkskin::app {
namespace {

// SPEC section 8: a non-finite number is an error naming its item, never a JSON null.
nlohmann::ordered_json numbers(const std::vector<glm::dvec3>& v, const std::string& item, const char* what) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (size_t k = 0; k < v.size(); ++k) {
    const glm::dvec3& p = v[k];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      throw Error(item + ": vertex " + std::to_string(k), std::string(what) + " is not finite");
    }
    a.push_back(p.x);
    a.push_back(p.y);
    a.push_back(p.z);
  }
  return a;
}

// layers: the "layers" echo of a stack (SPEC 9), which replaces "clip" and "clip_name".
std::string eval_json(const io::Asset& asset, const std::string& file, std::optional<size_t> clip, double time,
                      Backend backend, const AssetPose& pose, const ResolvedLayers* layers = nullptr) {
  nlohmann::ordered_json j;
  j["model"] = json_text(asset.file_name);
  if (layers != nullptr) {
    j["layers"] = layers_json(asset, *layers);
  } else {
    j["clip"] = clip ? nlohmann::ordered_json(*clip) : nlohmann::ordered_json(nullptr);
    // An unnamed animation has a null name, as in the glTF JSON.
    j["clip_name"] = clip && !asset.clips[*clip].name.empty()
                         ? nlohmann::ordered_json(json_text(asset.clips[*clip].name))
                         : nlohmann::ordered_json(nullptr);
  }
  j["time"] = time;
  j["backend"] = backend == Backend::Gpu ? "gpu" : "cpu";
  nlohmann::ordered_json nodes = nlohmann::ordered_json::array();
  for (size_t n = 0; n < pose.node_world.size(); ++n) {
    nlohmann::ordered_json node;
    node["index"] = n;
    node["name"] = json_text(asset.skeleton.names[asset.joint_of_node[n]]);
    nlohmann::ordered_json m = nlohmann::ordered_json::array();
    for (int c = 0; c < 4; ++c) {
      for (int r = 0; r < 4; ++r) {
        const double x = pose.node_world[n][c][r];
        if (!std::isfinite(x)) throw Error(file + ": node " + std::to_string(n), "world matrix is not finite");
        m.push_back(x);
      }
    }
    node["world"] = std::move(m);
    nodes.push_back(std::move(node));
  }
  j["nodes"] = std::move(nodes);
  nlohmann::ordered_json prims = nlohmann::ordered_json::array();
  for (size_t p = 0; p < asset.primitives.size(); ++p) {
    const io::SkinnedPrimitive& sp = asset.primitives[p];
    const PrimitiveResult& r = pose.primitives[sp.mesh_index];
    const std::string item = file + ": primitive " + std::to_string(p);
    nlohmann::ordered_json o;
    o["node"] = sp.node;
    o["mesh"] = sp.mesh;
    o["primitive"] = sp.primitive;
    o["skin"] = sp.skin;
    o["vertex_count"] = r.positions.size();
    o["positions"] = numbers(r.positions, item, "position");
    o["normals"] = r.normals.empty() ? nlohmann::ordered_json(nullptr) : numbers(r.normals, item, "normal");
    prims.push_back(std::move(o));
  }
  j["primitives"] = std::move(prims);
  return dump_json(j, file);
}

// eval --layer: a layer stack (SPEC 9) on the CPU reference, written as eval_json writes a clip.
int run_eval_layers(const EvalArgs& args, const std::string& file) {
  try {
    if (args.backend == Backend::Gpu) {
      throw Error("--layer",
                  "layer stacks are evaluated on the CPU backend only in this version; use --backend cpu");
    }
    std::optional<OutputFile> out;
    if (args.out) out.emplace(*args.out, std::vector<std::string>{args.file});
    io::Asset asset = io::load_model(args.file);
    print_warnings(asset);
    const ResolvedLayers layers = resolve_layers(asset, args.layers, args.time);
    const cpu::LocalPose local = cpu::sample_layer_stack(asset.skeleton, asset.clips, layers.masks, layers.stack);
    const AssetPose pose = evaluate_cpu_pose(asset, local, args.dual_quaternion);
    const std::string json = eval_json(asset, file, std::nullopt, args.time, args.backend, pose, &layers);
    if (out) {
      out->write(json);
      out->commit();
    } else {
      write_stdout(json);
    }
    return 0;
  } catch (...) {
    return report_exception(file);
  }
}

}  // namespace

int run_eval(const EvalArgs& args) {
  const std::string file = file_label(args.file);
  if (!args.layers.empty()) return run_eval_layers(args, file);
  try {
    // Created first: a bad --out fails before any work, and the temporary file it holds is
    // removed when anything below fails.
    std::optional<OutputFile> out;
    if (args.out) out.emplace(*args.out, std::vector<std::string>{args.file});
    io::Asset asset = io::load_model(args.file);
    print_warnings(asset);
    const std::optional<size_t> clip = resolve_clip(asset, args.clip);
    AssetPose pose;
    if (args.backend == Backend::Gpu) {
      GpuSession session(args.device, asset.file_name);
      const GpuAsset uploaded = upload_asset(session.evaluator(), asset);
      pose = evaluate_gpu(session.evaluator(), uploaded, asset, clip, args.time, args.dual_quaternion);
      session.check_validation(asset.file_name);
    } else {
      pose = evaluate_cpu(asset, clip, args.time, args.dual_quaternion);
    }
    const std::string json = eval_json(asset, file, clip, args.time, args.backend, pose);
    if (out) {
      out->write(json);
      out->commit();
    } else {
      write_stdout(json);
    }
    return 0;
  } catch (...) {
    return report_exception(file);
  }
}

}  // namespace vkskin::app
