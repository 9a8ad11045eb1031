// SPDX-License-Identifier: MIT
// The `vkskin` Python module (docs/python.md): load a model, evaluate an instance table on the CPU
// reference or the GPU evaluator (a clip or a layer stack per instance, then IK requests), run
// scenes, take snapshots. Results are numpy arrays that the module fills with one memcpy per
// instance block (no Python objects per element). The work itself runs without the GIL; a Gpu
// serializes its own calls.
//
// Loaded files reach the GPU through the library's runtime layer (vkskin/runtime/: upload_asset,
// evaluate_cpu, read_gpu_pose, GpuScene, cpu_scene_agent, gpu_scene_agent).
#include "vkskin/runtime/evaluate.hpp"
#include "vkskin/runtime/scene_gpu.hpp"

#include "vkskin/gpu/evaluator.hpp"
#include "vkskin/io/asset.hpp"
#include "vkskin/io/ik_file.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/layers.hpp"
#include "vkskin/render/png.hpp"
#include "vkskin/render/renderer.hpp"
#include "vkskin/scene/evaluate.hpp"
#include "vkskin/scene/scene.hpp"
#include "vkskin/vk/context.hpp"
#include "vkskin/vk/error.hpp"
#include "vkskin/version.hpp"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <glm/glm.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace py = pybind11;

namespace vkskin::python {

namespace {

static_assert(sizeof(glm::dvec3) == 3 * sizeof(double) && sizeof(glm::dmat4) == 16 * sizeof(double));

Error invalid(const std::string& item, const std::string& problem) {
  return Error(item, problem, ErrorCode::InvalidArgument);
}

// ---- inputs ----------------------------------------------------------------------------------

struct Model {
  std::shared_ptr<const io::Asset> asset;
};

struct Scene {
  std::shared_ptr<const scene::Scene> scene;
};

// The instance table of evaluate_cpu / Gpu.evaluate: per instance a clip (asset index, or nullopt
// for the rest pose), a time and a root transform. Scalars broadcast to the longest column.
struct InstanceTable {
  std::vector<std::optional<size_t>> clip;
  std::vector<double> time;
  std::vector<glm::dmat4> world;
  size_t size() const { return time.size(); }
};

std::optional<size_t> clip_by_name(const io::Asset& asset, const std::string& name) {
  for (size_t c = 0; c < asset.clips.size(); ++c) {
    if (asset.clips[c].name == name) return c;
  }
  throw invalid(asset.file_name + ": clip '" + name + "'", "no clip of that name");
}

std::optional<size_t> clip_by_index(const io::Asset& asset, long long index) {
  if (index == -1) return std::nullopt;
  if (index < 0 || size_t(index) >= asset.clips.size()) {
    throw invalid(asset.file_name + ": clip " + std::to_string(index),
                  "no such clip (the file has " + std::to_string(asset.clips.size()) + "; -1 is the rest pose)");
  }
  return size_t(index);
}

// clip: None (clip 0, the rest pose in a file without animation, as `vkskin eval`), an index, a
// name, or a sequence / array of indices (-1: rest pose).
std::vector<std::optional<size_t>> parse_clips(const io::Asset& asset, const py::object& clip) {
  if (clip.is_none()) return {asset.clips.empty() ? std::nullopt : std::optional<size_t>(0)};
  if (py::isinstance<py::str>(clip)) return {clip_by_name(asset, clip.cast<std::string>())};
  if (py::isinstance<py::int_>(clip)) return {clip_by_index(asset, clip.cast<long long>())};
  const auto indices = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(clip);
  if (!indices || indices.ndim() != 1) throw invalid("clip", "expected None, an index, a name or a 1-D array of indices");
  std::vector<std::optional<size_t>> out;
  for (py::ssize_t i = 0; i < indices.shape(0); ++i) out.push_back(clip_by_index(asset, indices.at(i)));
  return out;
}

std::vector<double> parse_times(const py::object& time) {
  const auto t = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(time);
  if (!t || t.ndim() > 1) throw invalid("time", "expected a number or a 1-D array of seconds");
  std::vector<double> out(t.data(), t.data() + t.size());
  for (size_t i = 0; i < out.size(); ++i) {
    if (!std::isfinite(out[i])) throw invalid("time[" + std::to_string(i) + "]", "is not finite");
  }
  return out;
}

// world: None (identity), a 4x4 matrix or an N x 4 x 4 stack, numpy's row-major convention
// (world @ [x, y, z, 1]); glm stores columns, hence the transpose.
std::vector<glm::dmat4> parse_worlds(const py::object& world) {
  if (world.is_none()) return {glm::dmat4(1.0)};
  const auto w = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(world);
  const bool one = w && w.ndim() == 2 && w.shape(0) == 4 && w.shape(1) == 4;
  const bool stack = w && w.ndim() == 3 && w.shape(1) == 4 && w.shape(2) == 4;
  if (!one && !stack) throw invalid("world", "expected a 4 x 4 matrix or an N x 4 x 4 array");
  const size_t n = one ? 1 : size_t(w.shape(0));
  std::vector<glm::dmat4> out(n);
  const double* p = w.data();
  for (size_t i = 0; i < n; ++i) {
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) {
        const double x = p[16 * i + 4 * size_t(r) + size_t(c)];
        if (!std::isfinite(x)) throw invalid("world[" + std::to_string(i) + "]", "has a non-finite element");
        out[i][c][r] = x;
      }
    }
    if (out[i][0][3] != 0.0 || out[i][1][3] != 0.0 || out[i][2][3] != 0.0 || out[i][3][3] != 1.0) {
      throw invalid("world[" + std::to_string(i) + "]", "is not affine (last row must be 0 0 0 1)");
    }
  }
  return out;
}

InstanceTable make_table(const io::Asset& asset, const py::object& time, const py::object& clip, const py::object& world) {
  InstanceTable t{parse_clips(asset, clip), parse_times(time), parse_worlds(world)};
  const size_t n = std::max({t.clip.size(), t.time.size(), t.world.size()});
  auto broadcast = [n](auto& column, const char* name) {
    if (column.size() == n) return;
    if (column.size() != 1) {
      throw invalid(name, std::to_string(column.size()) + " entries for " + std::to_string(n) + " instances");
    }
    column.assign(n, column.front());
  };
  if (n == 0) throw invalid("time", "no instances (an empty array)");
  broadcast(t.clip, "clip");
  broadcast(t.time, "time");
  broadcast(t.world, "world");
  return t;
}

// A layer stack (SPEC 9) shared by every instance of a table: per layer a dict with "clip" (index
// or name, required), "time" (default: the instance's time), "speed", "wrap" ("clamp" | "loop"),
// "weight", "mode" ("normal" | "additive"), "mask" (a joint name, its subtree at weight 1, or a
// dict {joint name: weight}, SPEC 9's entries) and "reference" (additive only: {"clip", "time"}).
// Unknown keys are errors: a misspelt "wieght" must not be ignored.
struct LayerInput {
  LayerStack stack;                  // times of the layers without "time" are set per instance
  std::vector<JointMask> masks;      // Layer::mask indexes these
  std::vector<bool> time_given;      // parallel to stack.layers
  LayerStack at(double instance_time) const {
    LayerStack out = stack;
    for (size_t k = 0; k < out.layers.size(); ++k) {
      if (!time_given[k]) out.layers[k].time = instance_time;
    }
    return out;
  }
};

size_t layer_clip(const io::Asset& asset, const py::handle& value, const std::string& item) {
  if (py::isinstance<py::str>(value)) {
    const std::string name = value.cast<std::string>();
    for (size_t c = 0; c < asset.clips.size(); ++c) {
      if (asset.clips[c].name == name) return c;
    }
    throw invalid(item, "no clip named '" + name + "'");
  }
  if (PyIndex_Check(value.ptr()) && !py::isinstance<py::bool_>(value)) {  // int or a numpy integer
    const long long index = py::reinterpret_borrow<py::object>(value).cast<long long>();
    if (index < 0 || size_t(index) >= asset.clips.size()) {
      throw invalid(item, "no clip " + std::to_string(index) + " (the file has " + std::to_string(asset.clips.size()) + ")");
    }
    return size_t(index);
  }
  throw invalid(item, "expected a clip index or name");
}

double layer_number(const py::handle& value, const std::string& item) {
  // int, float or a numpy scalar; not a bool, a string or an array.
  const bool number = (PyIndex_Check(value.ptr()) || PyFloat_Check(value.ptr()) ||
                       py::isinstance(value, py::module_::import("numpy").attr("floating"))) &&
                      !py::isinstance<py::bool_>(value);
  if (!number) throw invalid(item, "expected a number");
  const double x = py::reinterpret_borrow<py::object>(value).cast<double>();
  if (!std::isfinite(x)) throw invalid(item, "is not finite");
  return x;
}

std::string layer_text(const py::handle& value, const std::string& item) {
  if (!py::isinstance<py::str>(value)) throw invalid(item, "expected a string");
  return value.cast<std::string>();
}

JointMask layer_mask(const io::Asset& asset, const py::handle& value, const std::string& item) {
  std::vector<MaskEntry> entries;
  if (py::isinstance<py::str>(value)) {
    entries.push_back({value.cast<std::string>(), 1.0f});
  } else if (py::isinstance<py::dict>(value)) {
    for (const auto& [joint, weight] : value.cast<py::dict>()) {
      const std::string name = layer_text(joint, item + ": joint");
      entries.push_back({name, float(layer_number(weight, item + ": '" + name + "'"))});
    }
  } else {
    throw invalid(item, "expected a joint name or a dict {joint: weight}");
  }
  try {
    return build_joint_mask(asset.skeleton, entries);
  } catch (const Error& e) {
    throw invalid(item, e.problem());
  }
}

std::optional<LayerInput> parse_layers(const io::Asset& asset, const py::object& layers) {
  if (layers.is_none()) return std::nullopt;
  if (!py::isinstance<py::list>(layers) && !py::isinstance<py::tuple>(layers)) {
    throw invalid("layers", "expected a list of dicts");
  }
  const py::sequence list = layers.cast<py::sequence>();
  if (list.size() == 0 || list.size() > kMaxLayers) {
    throw Error("layers", std::to_string(list.size()) + " layers; expected 1 to " + std::to_string(kMaxLayers),
                list.size() == 0 ? ErrorCode::InvalidArgument : ErrorCode::Limit);
  }
  LayerInput out;
  for (size_t k = 0; k < list.size(); ++k) {
    const std::string item = asset.file_name + ": layers[" + std::to_string(k) + "]";
    if (!py::isinstance<py::dict>(list[k])) throw invalid(item, "expected a dict");
    const py::dict d = list[k].cast<py::dict>();
    if (!d.contains("clip")) throw invalid(item + ": clip", "is required");
    Layer layer;
    bool time_given = false;
    for (const auto& [key_object, value] : d) {
      const std::string key = py::isinstance<py::str>(key_object) ? key_object.cast<std::string>() : std::string("?");
      const std::string field = item + ": " + key;
      if (key == "clip") {
        layer.clip = ClipId(uint32_t(layer_clip(asset, value, field)));
      } else if (key == "time") {
        layer.time = layer_number(value, field);
        time_given = true;
      } else if (key == "speed") {
        layer.speed = layer_number(value, field);
      } else if (key == "weight") {
        layer.weight = layer_number(value, field);
      } else if (key == "wrap") {
        const std::string w = layer_text(value, field);
        if (w != "clamp" && w != "loop") throw invalid(field, "'" + w + "': expected clamp or loop");
        layer.wrap = w == "loop" ? WrapMode::Loop : WrapMode::Clamp;
      } else if (key == "mode") {
        const std::string m = layer_text(value, field);
        if (m != "normal" && m != "additive") throw invalid(field, "'" + m + "': expected normal or additive");
        layer.mode = m == "additive" ? LayerMode::Additive : LayerMode::Normal;
      } else if (key == "mask") {
        if (value.is_none()) continue;
        out.masks.push_back(layer_mask(asset, value, field));
        layer.mask = MaskId(uint32_t(out.masks.size() - 1));
      } else if (key == "reference") {
        if (!py::isinstance<py::dict>(value)) throw invalid(field, "expected a dict {\"clip\", \"time\"}");
        LayerReference ref;
        bool has_clip = false;
        for (const auto& [rk, rv] : value.cast<py::dict>()) {
          const std::string rkey = py::isinstance<py::str>(rk) ? rk.cast<std::string>() : std::string("?");
          if (rkey == "clip") {
            ref.clip = ClipId(uint32_t(layer_clip(asset, rv, field + ": clip")));
            has_clip = true;
          } else if (rkey == "time") {
            ref.time = layer_number(rv, field + ": time");
          } else {
            throw invalid(field + ": " + rkey, "unknown key (expected clip, time)");
          }
        }
        if (!has_clip) throw invalid(field + ": clip", "is required");
        out.stack.references.push_back(ref);
        layer.reference = ReferenceId(uint32_t(out.stack.references.size() - 1));
      } else {
        throw invalid(field, "unknown key (expected clip, time, speed, wrap, weight, mode, mask, reference)");
      }
    }
    try {
      validate_layer(layer, asset.skeleton, asset.clips, out.masks, out.stack.references);
    } catch (const Error& e) {  // an argument, not a file: invalid_argument
      throw invalid(item + (e.item().empty() ? "" : ": " + e.item()), e.problem());
    }
    out.stack.layers.push_back(layer);
    out.time_given.push_back(time_given);
  }
  return out;
}

// IK requests (SPEC 13) applied to every instance after its pose: None, the path of a request
// file, or the file's "ik" list as Python dicts (the same keys; parsed by the same parser).
struct IkInput {
  std::vector<IkRequest> requests;
  std::string label;  // what errors name: the file, or "<model>: ik"
};

IkInput parse_ik(const io::Asset& asset, const py::object& ik) {
  IkInput out;
  if (ik.is_none()) return out;
  if (py::isinstance<py::str>(ik) || py::isinstance(ik, py::module_::import("os").attr("PathLike"))) {
    const std::filesystem::path path = ik.cast<std::filesystem::path>();
    out.label = path.string();
    out.requests = io::load_ik_requests(path, asset);
    return out;
  }
  if (!py::isinstance<py::list>(ik) && !py::isinstance<py::tuple>(ik)) {
    throw invalid("ik", "expected None, a request file's path or a list of request dicts");
  }
  py::dict document;
  document["ik"] = ik;
  std::string text;
  try {
    text = py::module_::import("json").attr("dumps")(document, py::arg("allow_nan") = false).cast<std::string>();
  } catch (const py::error_already_set& e) {
    throw invalid(asset.file_name + ": ik", "not JSON data: " + py::str(e.value()).cast<std::string>());
  }
  out.label = asset.file_name;
  out.requests = io::parse_ik_requests(text, asset.file_name, asset);
  return out;
}

// ---- outputs ---------------------------------------------------------------------------------

// Checks must fail on NaN (a wrong result without an error is the worst bug): every number an
// array gets is checked once here.
template <class T>
void require_finite(const std::vector<T>& values, const std::string& item) {
  static_assert(sizeof(T) % sizeof(double) == 0);
  const auto* p = reinterpret_cast<const double*>(values.data());
  for (size_t i = 0; i < values.size() * (sizeof(T) / sizeof(double)); ++i) {
    if (!std::isfinite(p[i])) throw Error(item, "is not finite");
  }
}
void require_finite(double x, const std::string& item) {
  if (!std::isfinite(x)) throw Error(item, "is not finite");
}

// An N x K x 4 x 4 float64 array over matrices stored column by column: element [n, k, r, c] is
// row r, column c, so `m @ p` works as in numpy; the strides do the transpose, no copy.
py::array_t<double> matrix_array(size_t n, size_t k) {
  const auto d = py::ssize_t(sizeof(double));
  return py::array_t<double>({py::ssize_t(n), py::ssize_t(k), py::ssize_t(4), py::ssize_t(4)},
                             {py::ssize_t(k) * 16 * d, 16 * d, d, 4 * d});
}


// A vector moved into a capsule that the array owns: no copy at all.
template <class T>
py::array_t<double> adopt(std::vector<T>&& values, std::vector<py::ssize_t> shape, std::vector<py::ssize_t> strides) {
  auto* held = new std::vector<T>(std::move(values));
  py::capsule owner(held, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<double>(std::move(shape), std::move(strides), reinterpret_cast<const double*>(held->data()), owner);
}
py::array_t<double> adopt_vectors(std::vector<glm::dvec3>&& v) {
  const auto n = py::ssize_t(v.size());
  return adopt(std::move(v), {n, 3}, {3 * py::ssize_t(sizeof(double)), py::ssize_t(sizeof(double))});
}
py::array_t<double> adopt_matrices(std::vector<glm::dmat4>&& m) {
  const auto n = py::ssize_t(m.size()), d = py::ssize_t(sizeof(double));
  return adopt(std::move(m), {n, 4, 4}, {16 * d, d, 4 * d});
}

// One evaluation of a model (CPU or GPU) for N instances: node_world is N x nodes x 4 x 4 (file
// node order, SPEC 4); per Model.primitives entry p, positions[p] / normals[p] are N x V x 3,
// tangents[p] N x V x 4 (w the handedness) and morph_weights[p] N x T (SPEC 14's effective
// weights), each None where the mesh has no such attribute; ik_reached is N x R bool (None without
// IK requests). Entries of primitives that share a mesh share its arrays.
struct Pose {
  py::array_t<double> node_world;
  py::list positions, normals, tangents, morph_weights;
  py::object ik_reached = py::none();
};

// Results of the instances, computed without the GIL; converted to arrays with it.
struct Evaluation {
  std::vector<AssetPose> poses;
  std::vector<std::vector<bool>> reached;  // per instance, one per IK request (empty without IK)
};

// Fills an N x V x C float64 array from each instance's vector (one memcpy per instance).
template <class T>
py::object per_instance_array(const std::vector<AssetPose>& poses, size_t mesh, size_t count, const std::string& what,
                              const std::string& item_prefix, std::vector<T> PrimitiveResult::*field) {
  constexpr size_t c = sizeof(T) / sizeof(double);
  const size_t n = poses.size();
  py::array_t<double> out(c == 1 ? std::vector<py::ssize_t>{py::ssize_t(n), py::ssize_t(count)}
                                 : std::vector<py::ssize_t>{py::ssize_t(n), py::ssize_t(count), py::ssize_t(c)});
  for (size_t i = 0; i < n; ++i) {
    const std::vector<T>& values = poses[i].primitives.at(mesh).*field;
    const std::string item = item_prefix + std::to_string(i) + ": mesh " + std::to_string(mesh) + ": " + what;
    if (values.size() != count) throw Error(item, "internal: element count");
    require_finite(values, item);
    std::memcpy(out.mutable_data() + c * count * i, values.data(), count * sizeof(T));
  }
  return out;
}

Pose to_pose(const io::Asset& asset, const Evaluation& e) {
  const std::vector<AssetPose>& poses = e.poses;
  const size_t n = poses.size(), nodes = asset.node_count();
  const std::string prefix = asset.file_name + ": instance ";
  Pose out{matrix_array(n, nodes), py::list(), py::list(), py::list(), py::list()};
  double* world = out.node_world.mutable_data();
  for (size_t i = 0; i < n; ++i) {
    const std::vector<glm::dmat4>& w = poses[i].node_world;
    if (w.size() != nodes) throw Error(asset.file_name, "internal: node count of a result");
    require_finite(w, prefix + std::to_string(i) + ": node world");
    std::memcpy(world + 16 * nodes * i, w.data(), nodes * sizeof(glm::dmat4));
  }
  std::vector<py::object> positions, normals, tangents, weights;
  for (size_t m = 0; m < asset.meshes.size(); ++m) {
    const SkinnedMesh& mesh = asset.meshes[m];
    const size_t v = mesh.vertex_count();
    positions.push_back(per_instance_array(poses, m, v, "positions", prefix, &PrimitiveResult::positions));
    normals.push_back(mesh.normals.empty() ? py::object(py::none())
                                           : per_instance_array(poses, m, v, "normals", prefix, &PrimitiveResult::normals));
    tangents.push_back(mesh.tangents.empty() ? py::object(py::none())
                                             : per_instance_array(poses, m, v, "tangents", prefix, &PrimitiveResult::tangents));
    weights.push_back(mesh.morph_targets.empty()
                          ? py::object(py::none())
                          : per_instance_array(poses, m, mesh.morph_targets.size(), "morph weights", prefix,
                                               &PrimitiveResult::morph_weights));
  }
  for (const io::SkinnedPrimitive& prim : asset.primitives) {
    out.positions.append(positions.at(prim.mesh_index));
    out.normals.append(normals.at(prim.mesh_index));
    out.tangents.append(tangents.at(prim.mesh_index));
    out.morph_weights.append(weights.at(prim.mesh_index));
  }
  if (!e.reached.empty()) {
    const size_t r = e.reached.front().size();
    py::array_t<bool> reached({py::ssize_t(n), py::ssize_t(r)});
    for (size_t i = 0; i < n; ++i) {
      for (size_t k = 0; k < r; ++k) reached.mutable_at(py::ssize_t(i), py::ssize_t(k)) = e.reached.at(i).at(k);
    }
    out.ik_reached = reached;
  }
  return out;
}

// Everything one evaluate call was given, parsed with the GIL held.
struct PoseRequest {
  InstanceTable table;
  std::optional<LayerInput> layers;
  IkInput ik;
  bool dual_quaternion = false;
};

PoseRequest make_request(const io::Asset& asset, const py::object& time, const py::object& clip, const py::object& world,
                         const py::object& layers, const py::object& ik, bool dual_quaternion) {
  if (!layers.is_none() && !clip.is_none()) throw invalid("layers", "a layer stack replaces clip: give one of them");
  PoseRequest r{make_table(asset, time, clip, world), parse_layers(asset, layers), parse_ik(asset, ik), dual_quaternion};
  return r;
}

// An IK error names the request file (or the model for requests given as dicts), as the tool does.
[[noreturn]] void rethrow_ik(const Error& e, const IkInput& ik) {
  if (e.item().rfind("ik request ", 0) == 0) throw Error(ik.label + ": " + e.item(), e.problem(), e.code());
  throw e;
}

Evaluation evaluate_on_cpu(const io::Asset& asset, const PoseRequest& r) {
  Evaluation out;
  out.poses.reserve(r.table.size());
  for (size_t i = 0; i < r.table.size(); ++i) {
    PoseInput input;
    input.clip = r.table.clip[i];
    input.time = r.table.time[i];
    LayerStack stack;
    if (r.layers) {
      stack = r.layers->at(r.table.time[i]);
      input.layers = &stack;
      input.masks = r.layers->masks;
    }
    input.ik = r.ik.requests;
    input.dual_quaternion = r.dual_quaternion;
    input.root = r.table.world[i];
    std::vector<bool> reached;
    try {
      out.poses.push_back(vkskin::evaluate_cpu(asset, input, &reached));
    } catch (const Error& e) {
      rethrow_ik(e, r.ik);
    }
    if (!r.ik.requests.empty()) out.reached.push_back(std::move(reached));
  }
  return out;
}

Pose evaluate_cpu(const Model& model, const py::object& time, const py::object& clip, const py::object& world,
                  const py::object& layers, const py::object& ik, bool dual_quaternion) {
  const io::Asset& asset = *model.asset;
  const PoseRequest request = make_request(asset, time, clip, world, layers, ik, dual_quaternion);
  Evaluation e;
  {
    py::gil_scoped_release unlocked;
    e = evaluate_on_cpu(asset, request);
  }
  return to_pose(asset, e);
}

// ---- scenes ----------------------------------------------------------------------------------

// One agent at one frame, SPEC 10's eval entry as arrays: world 4 x 4, node_world nodes x 4 x 4,
// positions / normals per Model.primitives entry of its character's model (V x 3).
struct AgentResult {
  size_t agent = 0;
  py::array_t<double> world, weights, node_world;
  std::vector<std::string> weight_names;
  double distance = 0.0, speed = 0.0, phase = 0.0;
  py::list positions, normals, morph_weights;
  py::list feet;  // SPEC 13: {"joint": name, "locked", "weight"} per leg of the character's foot_lock
};

struct SceneFrame {
  uint64_t frame = 0;
  double time = 0.0;
  std::vector<AgentResult> agents;
};

AgentResult to_agent(const scene::Scene& s, SceneAgentResult&& r) {
  const scene::Character& ch = s.characters[s.agents[r.agent].character];
  const io::Asset& asset = s.models[ch.model];
  const std::string item = s.file_name + ": agent " + std::to_string(r.agent);
  AgentResult out;
  out.agent = r.agent;
  out.distance = r.distance;
  out.speed = r.speed;
  out.phase = r.phase;
  require_finite(r.distance, item + ": distance");
  require_finite(r.speed, item + ": speed");
  require_finite(r.phase, item + ": phase");
  const std::vector<glm::dmat4> world{r.world};
  require_finite(world, item + ": world");
  const auto d = py::ssize_t(sizeof(double));
  out.world = adopt(std::vector<glm::dmat4>(world), {4, 4}, {d, 4 * d});
  require_finite(r.weights, item + ": weights");
  for (size_t k = 0; k < r.weights.size(); ++k) out.weight_names.push_back(asset.clips[scene::weight_clip(ch, k)].name);
  const auto wn = py::ssize_t(r.weights.size());
  out.weights = adopt(std::move(r.weights), {wn}, {py::ssize_t(sizeof(double))});
  require_finite(r.node_world, item + ": node world");
  out.node_world = adopt_matrices(std::move(r.node_world));
  for (size_t p = 0; p < r.primitives.size(); ++p) {
    vkskin::PrimitiveResult& prim = r.primitives[p];
    const std::string where = item + ": primitive " + std::to_string(p);
    require_finite(prim.positions, where + ": positions");
    require_finite(prim.normals, where + ": normals");
    const bool has_normals = !asset.meshes.at(asset.primitives.at(p).mesh_index).normals.empty();
    out.positions.append(adopt_vectors(std::move(prim.positions)));
    out.normals.append(has_normals ? py::object(adopt_vectors(std::move(prim.normals))) : py::object(py::none()));
    if (prim.morph_weights.empty()) {
      out.morph_weights.append(py::none());
    } else {
      require_finite(prim.morph_weights, where + ": morph weights");
      const auto t = py::ssize_t(prim.morph_weights.size());
      out.morph_weights.append(adopt(std::move(prim.morph_weights), {t}, {py::ssize_t(sizeof(double))}));
    }
  }
  for (const SceneAgentResult::Foot& foot : r.feet) {
    require_finite(foot.weight, item + ": foot weight");
    py::dict d;
    d["joint"] = asset.skeleton.names.at(foot.joint);
    d["locked"] = foot.locked;
    d["weight"] = foot.weight;
    out.feet.append(d);
  }
  return out;
}

// agents: None (every agent) or (first, end), half-open as `eval --agents A:B`.
std::pair<size_t, size_t> agent_range(const scene::Scene& s, const std::optional<std::pair<size_t, size_t>>& agents) {
  if (!agents) return {0, s.agents.size()};
  if (agents->first >= agents->second || agents->second > s.agents.size()) {
    throw invalid(s.file_name + ": agents " + std::to_string(agents->first) + ":" + std::to_string(agents->second),
                  "expected first < end <= " + std::to_string(s.agents.size()));
  }
  return *agents;
}

SceneFrame evaluate_scene_cpu(const Scene& scene, uint64_t frame, const std::optional<std::pair<size_t, size_t>>& agents) {
  const scene::Scene& s = *scene.scene;
  scene::check_frame(s, frame);
  const auto [first, end] = agent_range(s, agents);
  std::vector<SceneAgentResult> results;
  {
    py::gil_scoped_release unlocked;
    for (size_t a = first; a < end; ++a) results.push_back(cpu_scene_agent(s, a, frame));
  }
  SceneFrame out{frame, scene::frame_time(s, frame), {}};
  for (SceneAgentResult& r : results) out.agents.push_back(to_agent(s, std::move(r)));
  return out;
}

// ---- the GPU ---------------------------------------------------------------------------------

vk::Validation parse_validation(const std::string& text) {
  if (text == "default") return vk::Validation::Default;
  if (text == "off") return vk::Validation::Off;
  if (text == "on") return vk::Validation::On;
  if (text == "required") return vk::Validation::Required;
  throw invalid("validation '" + text + "'", "expected default, off, on or required");
}

struct CameraArg {
  std::optional<render::Camera> camera;
  float fov_y_deg = 40.0f;
};

// camera: None (the default framing) or (eye, target), each 3 numbers.
CameraArg parse_camera(const py::object& camera, double fov_y_deg) {
  CameraArg out;
  out.fov_y_deg = float(fov_y_deg);
  if (camera.is_none()) return out;
  const auto c = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(camera);
  if (!c || c.ndim() != 2 || c.shape(0) != 2 || c.shape(1) != 3) {
    throw invalid("camera", "expected (eye, target), each 3 numbers");
  }
  render::Camera cam;
  cam.eye = glm::vec3(float(c.at(0, 0)), float(c.at(0, 1)), float(c.at(0, 2)));
  cam.target = glm::vec3(float(c.at(1, 0)), float(c.at(1, 1)), float(c.at(1, 2)));
  cam.fov_y_deg = out.fov_y_deg;
  out.camera = cam;
  return out;
}

// The PNG next to its final name, then renamed: a failed write leaves no file (SPEC 8).
void write_png_file(const std::filesystem::path& path, const render::Picture& picture) {
  const std::string bytes = render::encode_png(picture.rgba, picture.width, picture.height);
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream file(tmp, std::ios::binary | std::ios::trunc);
    file.write(bytes.data(), std::streamsize(bytes.size()));
    file.close();
    if (!file) {
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw Error(path.string(), "cannot write the picture", ErrorCode::Io);
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw Error(path.string(), "cannot write the picture", ErrorCode::Io);
  }
}

// H x W x 4 uint8 over the picture's own bytes (row 0 = top).
py::array_t<uint8_t> image_array(render::Picture&& picture) {
  auto* held = new std::vector<uint8_t>(std::move(picture.rgba));
  py::capsule owner(held, [](void* p) { delete static_cast<std::vector<uint8_t>*>(p); });
  return py::array_t<uint8_t>({py::ssize_t(picture.height), py::ssize_t(picture.width), py::ssize_t(4)}, held->data(),
                              owner);
}

// Pipelines JIT-compile at their first dispatch instead of all at construction: a script uses few.
gpu::EvaluatorOptions evaluator_options() {
  gpu::EvaluatorOptions options;
  options.warm_pipelines = false;
  return options;
}

gpu::FrameOptions frame_options(bool dual_quaternion, bool skin) {
  gpu::FrameOptions options;
  options.skinning = dual_quaternion ? gpu::SkinningMethod::DualQuaternion : gpu::SkinningMethod::LinearBlend;
  options.skin_vertices = skin;
  return options;
}

// A Vulkan context with one evaluator and a renderer (created on first use). Models and scenes are
// uploaded once per Gpu and stay until it is gone. A scene runs on an evaluator of its own: its
// resident batch would end with any other evaluate() call.
class Gpu {
 public:
  Gpu(const std::string& device, const std::string& validation) {
    vk::ContextOptions options;
    options.device = device;
    options.validation = parse_validation(validation);
    options.application_name = "vkskin-python";
    context_ = std::make_unique<vk::Context>(options);
    evaluator_ = std::make_unique<gpu::Evaluator>(*context_, evaluator_options());
  }

  const vk::Context& context() const { return *context_; }

  Pose evaluate(const Model& model, const py::object& time, const py::object& clip, const py::object& world,
                const py::object& layers, const py::object& ik, bool dual_quaternion) {
    const io::Asset& asset = *model.asset;
    const PoseRequest request = make_request(asset, time, clip, world, layers, ik, dual_quaternion);
    Evaluation e;
    {
      py::gil_scoped_release unlocked;
      const std::lock_guard<std::mutex> lock(mutex_);
      const size_t per = run_table(model, request);
      e.reached = std::move(last_reached_);
      const size_t n = last_instances_ / per;
      for (size_t i = 0; i < n; ++i) {
        e.poses.push_back(read_gpu_pose(*evaluator_, asset, uint32_t(i * per), &last_morph_weights_[i]));
      }
    }
    return to_pose(asset, e);
  }

  py::array_t<uint8_t> snapshot(const Model& model, const py::object& time, const py::object& clip,
                                const py::object& world, const py::object& layers, const py::object& ik,
                                std::pair<uint32_t, uint32_t> size, const py::object& camera, double fov_y_deg,
                                bool grid, const std::optional<std::filesystem::path>& out, bool dual_quaternion) {
    const io::Asset& asset = *model.asset;
    if (asset.meshes.empty()) throw Error(asset.file_name, "has no skinned mesh to draw");
    const PoseRequest request = make_request(asset, time, clip, world, layers, ik, dual_quaternion);
    const CameraArg cam = parse_camera(camera, fov_y_deg);
    render::Picture picture;
    {
      py::gil_scoped_release unlocked;
      const std::lock_guard<std::mutex> lock(mutex_);
      const size_t per = run_table(model, request);
      const std::vector<uint32_t>& meshes = render_meshes(asset);
      std::vector<render::DrawItem> items;
      for (size_t k = 0; k < last_instances_; ++k) {
        render::DrawItem item;
        item.mesh = meshes[k % per];
        item.vertices = evaluator_->vertex_range(uint32_t(k));
        item.has_normals = !asset.meshes[k % per].normals.empty();
        items.push_back(item);
      }
      picture = draw(items, size, cam, grid, out);
    }
    return image_array(std::move(picture));
  }

  SceneFrame evaluate_scene(const Scene& scene, uint64_t frame, const std::optional<std::pair<size_t, size_t>>& agents) {
    const scene::Scene& s = *scene.scene;
    const auto [first, end] = agent_range(s, agents);
    std::vector<SceneAgentResult> results;
    {
      py::gil_scoped_release unlocked;
      const std::lock_guard<std::mutex> lock(mutex_);
      GpuScene& run = scene_run(scene, first, end);
      run.run_frame(frame);
      const std::vector<gpu::AgentState> states = run.states();
      for (size_t a = first; a < end; ++a) results.push_back(gpu_scene_agent(s, run, states[a - first], a));
    }
    SceneFrame out{frame, scene::frame_time(s, frame), {}};
    for (SceneAgentResult& r : results) out.agents.push_back(to_agent(s, std::move(r)));
    return out;
  }

  py::array_t<uint8_t> snapshot_scene(const Scene& scene, uint64_t frame, std::pair<uint32_t, uint32_t> size,
                                      const py::object& camera, double fov_y_deg, bool grid,
                                      const std::optional<std::filesystem::path>& out) {
    const scene::Scene& s = *scene.scene;
    for (const io::Asset& model : s.models) {
      if (model.meshes.empty()) throw Error(model.file_name, "has no skinned mesh to draw");
    }
    CameraArg cam = parse_camera(camera, fov_y_deg);
    if (!cam.camera && s.camera) {
      cam.camera = render::Camera{glm::vec3(s.camera->eye), glm::vec3(s.camera->target), float(s.camera->fov_y_deg)};
    }
    render::Picture picture;
    {
      py::gil_scoped_release unlocked;
      const std::lock_guard<std::mutex> lock(mutex_);
      GpuScene& run = scene_run(scene, 0, s.agents.size());
      run.run_frame(frame);
      std::vector<render::DrawItem> items;
      for (size_t a = 0; a < s.agents.size(); ++a) {
        const io::Asset& asset = s.models[s.characters[s.agents[a].character].model];
        const std::vector<uint32_t>& meshes = render_meshes(asset);
        for (size_t m = 0; m < asset.meshes.size(); ++m) {
          render::DrawItem item;
          item.mesh = meshes[m];
          item.vertices = run.evaluator().vertex_range(run.first_instance(a) + uint32_t(m));
          item.has_normals = !asset.meshes[m].normals.empty();
          item.color = render::agent_color(uint32_t(a));
          items.push_back(item);
        }
      }
      picture = draw(items, size, cam, grid, out);
    }
    return image_array(std::move(picture));
  }

 private:
  // Runs the table as one batch: instance i's mesh k is GPU instance i * per + k (an instance
  // skins one mesh; per = max(1, meshes)). Each instance gets its own copy of the stack's records
  // (its time where a layer has none), its morph weights as the CPU reference samples them, and
  // every IK request. Returns per; last_morph_weights_ / last_reached_ hold what the frame used.
  size_t run_table(const Model& model, const PoseRequest& r) {
    const io::Asset& asset = *model.asset;
    GpuAsset& ids = upload(model);
    const size_t per = std::max<size_t>(1, ids.meshes.size());
    const size_t n = r.table.size();
    // Masks and references are uploaded once per distinct value (GpuAsset's caches): a script
    // calling evaluate in a loop does not grow the evaluator.
    std::vector<Layer> stack_records;
    if (r.layers) stack_records = upload_layer_stack(*evaluator_, ids, r.layers->stack, r.layers->masks);
    std::vector<gpu::Instance> instances;
    std::vector<Layer> records;
    std::vector<float> weights;
    instances.reserve(n * per);
    last_morph_weights_.clear();
    for (size_t i = 0; i < n; ++i) {
      gpu::Instance instance;
      instance.skeleton = ids.skeleton;
      instance.clip = r.table.clip[i] ? ids.clips[*r.table.clip[i]] : kNoClip;
      instance.time = float(r.table.time[i]);
      instance.world = glm::mat4(r.table.world[i]);
      instance.ik_count = uint32_t(r.ik.requests.size());
      if (r.layers) {
        instance.layer_first = uint32_t(records.size());
        instance.layer_count = uint32_t(stack_records.size());
        for (size_t k = 0; k < stack_records.size(); ++k) {
          Layer g = stack_records[k];
          if (!r.layers->time_given[k]) g.time = r.table.time[i];
          records.push_back(g);
        }
        last_morph_weights_.push_back(layer_morph_weights(asset, r.layers->masks, r.layers->at(r.table.time[i])));
      } else {
        last_morph_weights_.push_back(clip_morph_weights(asset, r.table.clip[i], r.table.time[i]));
      }
      for (size_t k = 0; k < per; ++k) {
        instance.mesh = ids.meshes.empty() ? kNoMesh : ids.meshes[k];
        instance.morph_first = uint32_t(weights.size());
        if (!ids.meshes.empty()) {
          for (double w : last_morph_weights_.back().at(k)) weights.push_back(float(w));
        }
        instances.push_back(instance);
      }
    }
    last_instances_ = 0;
    last_reached_.clear();
    gpu::FrameOptions options = frame_options(r.dual_quaternion, !ids.meshes.empty());
    options.morph_weights = weights;
    const gpu::Status status = evaluator_->evaluate(instances, records, r.ik.requests, options);
    if (!status) throw Error(asset.file_name + ": gpu", gpu::describe(status));
    last_instances_ = instances.size();
    for (size_t i = 0; i < n && !r.ik.requests.empty(); ++i) {
      try {
        last_reached_.push_back(gpu_ik_reached(*evaluator_, uint32_t(i * per), r.ik.requests.size()));
      } catch (const Error& e) {
        rethrow_ik(e, r.ik);
      }
    }
    return per;
  }

  GpuAsset& upload(const Model& model) {
    auto it = uploads_.find(model.asset.get());
    if (it == uploads_.end()) {
      it = uploads_.emplace(model.asset.get(), Upload{model.asset, upload_asset(*evaluator_, *model.asset)}).first;
    }
    return it->second.ids;
  }

  // The asset must stay alive as long as this Gpu (uploads_ or scenes_ hold it).
  const std::vector<uint32_t>& render_meshes(const io::Asset& asset) {
    auto it = render_meshes_.find(&asset);
    if (it == render_meshes_.end()) {
      std::vector<uint32_t> ids;
      for (const SkinnedMesh& mesh : asset.meshes) ids.push_back(renderer().add_mesh(mesh));
      it = render_meshes_.emplace(&asset, std::move(ids)).first;
    }
    return it->second;
  }

  render::Renderer& renderer() {
    if (!renderer_) renderer_ = std::make_unique<render::Renderer>(*context_);
    return *renderer_;
  }

  GpuScene& scene_run(const Scene& scene, size_t first, size_t end) {
    for (SceneRun& run : scenes_) {
      if (run.scene == scene.scene && run.first == first && run.end == end) return *run.run;
    }
    SceneRun& run = scenes_.emplace_back();
    run.scene = scene.scene;
    run.first = first;
    run.end = end;
    run.evaluator = std::make_unique<gpu::Evaluator>(*context_, evaluator_options());
    try {
      run.run = std::make_unique<GpuScene>(*run.evaluator, *scene.scene, true, nullptr, first, end);
    } catch (...) {
      scenes_.pop_back();
      throw;
    }
    return *run.run;
  }

  render::Picture draw(const std::vector<render::DrawItem>& items, std::pair<uint32_t, uint32_t> size,
                            const CameraArg& camera, bool grid, const std::optional<std::filesystem::path>& out) {
    render::SnapshotRequest request;
    request.width = size.first;
    request.height = size.second;
    request.camera = camera.camera;
    request.fov_y_deg = camera.fov_y_deg;
    request.items = items;
    request.grid = grid;
    render::Picture picture = renderer().render(request);
    if (out) write_png_file(*out, picture);
    return picture;
  }

  struct Upload {
    std::shared_ptr<const io::Asset> asset;
    GpuAsset ids;
  };
  struct SceneRun {
    std::shared_ptr<const scene::Scene> scene;
    size_t first = 0, end = 0;
    std::unique_ptr<gpu::Evaluator> evaluator;
    std::unique_ptr<GpuScene> run;  // after its evaluator: destroyed first
  };
  // Declaration order is destruction order reversed: scene runs, meshes, renderer, evaluator,
  // context last.
  std::unique_ptr<vk::Context> context_;
  std::unique_ptr<gpu::Evaluator> evaluator_;
  std::unique_ptr<render::Renderer> renderer_;
  std::map<const io::Asset*, Upload> uploads_;
  std::map<const io::Asset*, std::vector<uint32_t>> render_meshes_;
  std::vector<SceneRun> scenes_;
  size_t last_instances_ = 0;
  std::vector<MorphWeights> last_morph_weights_;  // per table instance, per mesh
  std::vector<std::vector<bool>> last_reached_;   // per table instance (empty without IK)
  std::mutex mutex_;  // one call at a time: the GIL is released while a call runs
};

// ---- errors ----------------------------------------------------------------------------------

// vkskin.Error(RuntimeError): str() is the C++ what(); code, item, problem as attributes.
// vkskin.VulkanError(vkskin.Error) adds result, the VkResult's name.
void raise(PyObject* type, const Error& e) {
  py::object value = py::reinterpret_borrow<py::object>(type)(e.what());
  value.attr("code") = error_code_name(e.code());
  value.attr("item") = e.item();
  value.attr("problem") = e.problem();
  if (const auto* v = dynamic_cast<const VulkanError*>(&e)) value.attr("result") = vk_result_name(v->result());
  PyErr_SetObject(type, value.ptr());
}

py::list model_primitives(const io::Asset& asset) {
  py::list out;
  for (const io::SkinnedPrimitive& p : asset.primitives) {
    py::dict d;
    d["node"] = p.node;
    d["mesh"] = p.mesh;
    d["primitive"] = p.primitive;
    d["skin"] = p.skin;
    d["mesh_index"] = p.mesh_index;
    d["vertex_count"] = asset.meshes.at(p.mesh_index).vertex_count();
    d["has_normals"] = !asset.meshes.at(p.mesh_index).normals.empty();
    d["bbox_diagonal"] = bbox_diagonal(asset.meshes.at(p.mesh_index));  // SPEC 6's position scale
    out.append(d);
  }
  return out;
}

}  // namespace
}  // namespace vkskin::python

PYBIND11_MODULE(vkskin, m) {
  using namespace vkskin;
  using namespace vkskin::python;
  m.doc() = "vkskin: skeletal animation and skinning on the CPU reference and Vulkan compute (docs/python.md)";
  m.attr("__version__") = VKSKIN_VERSION_STRING;

  static py::exception<Error> error_type(m, "Error", PyExc_RuntimeError);
  static py::exception<VulkanError> vulkan_error_type(m, "VulkanError", error_type.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const VulkanError& e) {
      raise(vulkan_error_type.ptr(), e);
    } catch (const Error& e) {
      raise(error_type.ptr(), e);
    }
  });

  py::class_<Model>(m, "Model", "A loaded glTF / GLB / BVH file (vkskin.load_model)")
      .def_property_readonly("file_name", [](const Model& x) { return x.asset->file_name; })
      .def_property_readonly("format", [](const Model& x) { return x.asset->format == io::SourceFormat::Gltf ? "gltf" : "bvh"; })
      .def_property_readonly("node_count", [](const Model& x) { return x.asset->node_count(); })
      .def_property_readonly("node_names", [](const Model& x) {
        std::vector<std::string> names;
        for (int32_t j : x.asset->joint_of_node) names.push_back(x.asset->skeleton.names.at(size_t(j)));
        return names;
      })
      .def_property_readonly("joint_of_node", [](const Model& x) {
        return py::array_t<int32_t>(py::ssize_t(x.asset->joint_of_node.size()), x.asset->joint_of_node.data());
      })
      .def_property_readonly("clip_names", [](const Model& x) {
        std::vector<std::string> names;
        for (const Clip& c : x.asset->clips) names.push_back(c.name);
        return names;
      })
      .def_property_readonly("clip_durations", [](const Model& x) {
        std::vector<double> d;
        for (const Clip& c : x.asset->clips) d.push_back(c.duration);
        return d;
      })
      .def_property_readonly("primitives", [](const Model& x) { return model_primitives(*x.asset); })
      .def_property_readonly("warnings", [](const Model& x) { return x.asset->warnings; })
      .def("__repr__", [](const Model& x) {
        return "<vkskin.Model " + x.asset->file_name + ": " + std::to_string(x.asset->node_count()) + " nodes, " +
               std::to_string(x.asset->clips.size()) + " clips, " + std::to_string(x.asset->primitives.size()) +
               " primitives>";
      });

  m.def("load_model", [](const std::filesystem::path& path) { return Model{std::make_shared<const io::Asset>(io::load_model(path))}; },
        py::arg("path"), "Loads a .gltf, .glb or .bvh file (by extension); raises vkskin.Error on bad input.");

  py::class_<Pose>(m, "Pose", "An evaluation of N instances of a model")
      .def_readonly("node_world", &Pose::node_world)
      .def_readonly("positions", &Pose::positions)
      .def_readonly("normals", &Pose::normals)
      .def_readonly("tangents", &Pose::tangents)
      .def_readonly("morph_weights", &Pose::morph_weights)
      .def_readonly("ik_reached", &Pose::ik_reached)
      .def_property_readonly("instance_count", [](const Pose& p) { return p.node_world.shape(0); });

  m.def("evaluate_cpu", &python::evaluate_cpu, py::arg("model"), py::kw_only(), py::arg("time") = 0.0,
        py::arg("clip") = py::none(), py::arg("world") = py::none(), py::arg("layers") = py::none(),
        py::arg("ik") = py::none(), py::arg("dual_quaternion") = false,
        "The double-precision CPU reference for an instance table (time, clip, world; scalars broadcast), "
        "optionally a layer stack (layers, instead of clip) and IK requests (ik) applied to every instance.");

  py::class_<python::Scene>(m, "Scene", "A loaded vkskin-scene/1 file (vkskin.load_scene)")
      .def_property_readonly("file_name", [](const python::Scene& s) { return s.scene->file_name; })
      .def_property_readonly("fps", [](const python::Scene& s) { return s.scene->fps; })
      .def_property_readonly("agent_count", [](const python::Scene& s) { return s.scene->agents.size(); })
      .def_property_readonly("agent_models", [](const python::Scene& s) {
        std::vector<std::string> out;
        for (const scene::Agent& a : s.scene->agents) out.push_back(s.scene->models[s.scene->characters[a.character].model].file_name);
        return out;
      })
      .def("__repr__", [](const python::Scene& s) {
        return "<vkskin.Scene " + s.scene->file_name + ": " + std::to_string(s.scene->agents.size()) + " agents>";
      });
  m.def("load_scene", [](const std::filesystem::path& path) { return python::Scene{std::make_shared<const scene::Scene>(scene::load_scene(path))}; },
        py::arg("path"), "Loads a scene file and every model it names; raises vkskin.Error on bad input.");

  py::class_<AgentResult>(m, "AgentResult", "One agent of a scene frame (SPEC 10's eval entry)")
      .def_readonly("agent", &AgentResult::agent)
      .def_readonly("world", &AgentResult::world)
      .def_readonly("distance", &AgentResult::distance)
      .def_readonly("speed", &AgentResult::speed)
      .def_readonly("phase", &AgentResult::phase)
      .def_readonly("weights", &AgentResult::weights)
      .def_readonly("weight_names", &AgentResult::weight_names)
      .def_readonly("node_world", &AgentResult::node_world)
      .def_readonly("positions", &AgentResult::positions)
      .def_readonly("normals", &AgentResult::normals)
      .def_readonly("morph_weights", &AgentResult::morph_weights)
      .def_readonly("feet", &AgentResult::feet);
  py::class_<SceneFrame>(m, "SceneFrame", "A scene frame: every agent asked for")
      .def_readonly("frame", &SceneFrame::frame)
      .def_readonly("time", &SceneFrame::time)
      .def_readonly("agents", &SceneFrame::agents);
  m.def("evaluate_scene_cpu", &evaluate_scene_cpu, py::arg("scene"), py::arg("frame"), py::kw_only(),
        py::arg("agents") = py::none(), "Frame N of a scene on the CPU reference; agents=(first, end) half-open.");

  py::class_<Gpu>(m, "Gpu", "A Vulkan device with the GPU evaluator and the snapshot renderer")
      .def(py::init<const std::string&, const std::string&>(), py::kw_only(), py::arg("device") = "",
           py::arg("validation") = "default")
      .def_property_readonly("device_name", [](const Gpu& g) { return g.context().device_name(); })
      .def_property_readonly("validation_enabled", [](const Gpu& g) { return g.context().validation_enabled(); })
      .def_property_readonly("validation_messages", [](const Gpu& g) { return g.context().validation_message_count(); })
      .def_property_readonly("last_validation_message", [](const Gpu& g) { return g.context().last_validation_message(); })
      .def("evaluate", &Gpu::evaluate, py::arg("model"), py::kw_only(), py::arg("time") = 0.0,
           py::arg("clip") = py::none(), py::arg("world") = py::none(), py::arg("layers") = py::none(),
           py::arg("ik") = py::none(), py::arg("dual_quaternion") = false)
      .def("snapshot", &Gpu::snapshot, py::arg("model"), py::kw_only(), py::arg("time") = 0.0,
           py::arg("clip") = py::none(), py::arg("world") = py::none(), py::arg("layers") = py::none(),
           py::arg("ik") = py::none(),
           py::arg("size") = std::pair<uint32_t, uint32_t>(1280, 720), py::arg("camera") = py::none(),
           py::arg("fov_y_deg") = 40.0, py::arg("grid") = true, py::arg("out") = py::none(),
           py::arg("dual_quaternion") = false)
      .def("evaluate_scene", &Gpu::evaluate_scene, py::arg("scene"), py::arg("frame"), py::kw_only(),
           py::arg("agents") = py::none())
      .def("snapshot_scene", &Gpu::snapshot_scene, py::arg("scene"), py::arg("frame"), py::kw_only(),
           py::arg("size") = std::pair<uint32_t, uint32_t>(1280, 720), py::arg("camera") = py::none(),
           py::arg("fov_y_deg") = 40.0, py::arg("grid") = true, py::arg("out") = py::none());
}
