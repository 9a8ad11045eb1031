// SPDX-License-Identifier: MIT
#include "vkskin/cpu/morph.hpp"

#include "vkskin/cpu/reference.hpp"
#include "vkskin/math/quat.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace vkskin::cpu {
namespace {

std::string mesh_item(const SkinnedMesh& mesh) { return "mesh " + quoted_name(mesh.name); }

// Per weight, SPEC 2 on a glTF weights sampler: key k's weight i is values[k * n + i]; CUBICSPLINE
// keys hold n in-tangents, n values, n out-tangents. Writes out[0, n); the error's item is built
// only on failure, so that a frame's sampling allocates nothing.
void sample_weights_track(const JointTracks& tracks, const Clip& clip, const SkinnedMesh& mesh, double t,
                          std::span<double> out) {
  const size_t n = out.size();
  const auto item = [&] { return "clip '" + clip.name + "': " + mesh_item(mesh); };
  const Track<float>& track = tracks.weights;
  if (!std::isfinite(t)) throw Error(item(), "sample time " + std::to_string(t) + " is not finite");
  if (tracks.weight_count != n) {
    throw Error(item(), "weights track has " + std::to_string(tracks.weight_count) + " weights per key for " +
                            std::to_string(n) + " morph targets");
  }
  const bool cubic = track.interpolation == Interpolation::CubicSpline;
  const size_t stride = (cubic ? 3 : 1) * n;
  const size_t keys = track.times.size();
  if (keys == 0 || track.values.size() != keys * stride) throw Error(item(), "weights track values do not match its keys");
  const auto value = [&](size_t key, size_t i) { return double(track.values[key * stride + (cubic ? n : 0) + i]); };
  const KeyArray<float>& times = track.times;
  size_t k = 0;
  double u = 0.0, dt = 0.0;
  if (t <= times.front() || keys == 1) {
    k = 0;
  } else if (t >= times.back()) {
    k = keys - 1;
  } else {
    const auto after = std::upper_bound(times.begin(), times.end(), t, [](double x, float key) { return x < key; });
    k = size_t(after - times.begin()) - 1;
    dt = double(times[k + 1]) - double(times[k]);
    if (!(dt > 0.0)) throw Error(item() + ": key " + std::to_string(k + 1), "time is not after the previous key's");
    u = std::clamp((t - double(times[k])) / dt, 0.0, 1.0);
  }
  for (size_t i = 0; i < n; ++i) {
    if (dt == 0.0 || track.interpolation == Interpolation::Step) {
      out[i] = value(k, i);
    } else if (track.interpolation == Interpolation::Linear) {
      out[i] = value(k, i) + (value(k + 1, i) - value(k, i)) * u;
    } else {
      // glTF 2.0 Appendix C: key k's out-tangent and key k+1's in-tangent, scaled by the interval.
      const double m0 = track.values[k * stride + 2 * n + i];
      const double m1 = track.values[(k + 1) * stride + i];
      out[i] = hermite(value(k, i), m0 * dt, value(k + 1, i), m1 * dt, u);
    }
  }
}

void check_size(const SkinnedMesh& mesh, std::span<double> out, size_t expected, const char* what) {
  if (out.size() != expected) {
    throw Error(mesh_item(mesh), std::string(what) + " holds " + std::to_string(out.size()) + " weights, " +
                                     std::to_string(expected) + " needed");
  }
}

glm::dvec3 normalized_or_zero(const glm::dvec3& v) {
  const double len = glm::length(v);
  return len > 0.0 ? v / len : glm::dvec3(0.0);
}

}  // namespace

void sample_morph_weights(const SkinnedMesh& mesh, const Clip* clip, double t, std::span<double> out) {
  const size_t n = mesh.morph_targets.size();
  check_size(mesh, out, n, "the output");
  if (n == 0) return;
  const JointTracks* tracks = nullptr;
  if (clip != nullptr && mesh.morph_joint >= 0) {
    if (size_t(mesh.morph_joint) >= clip->joints.size()) {
      throw Error(mesh_item(mesh), "morph joint " + std::to_string(mesh.morph_joint) + " is not in clip '" + clip->name + "'");
    }
    tracks = &clip->joints[size_t(mesh.morph_joint)];
  }
  if (tracks == nullptr || tracks->weights.empty()) {
    std::copy(mesh.morph_weights.begin(), mesh.morph_weights.end(), out.begin());
    return;
  }
  sample_weights_track(*tracks, *clip, mesh, t, out);
}

std::vector<double> sample_morph_weights(const SkinnedMesh& mesh, const Clip* clip, double t) {
  std::vector<double> out(mesh.morph_targets.size());
  sample_morph_weights(mesh, clip, t, out);
  return out;
}

void sample_layer_morph_weights(const SkinnedMesh& mesh, std::span<const Clip> clips, std::span<const JointMask> masks,
                                const LayerStack& stack, std::span<double> out, std::span<double> scratch) {
  const size_t n = mesh.morph_targets.size();
  check_size(mesh, out, n, "the output");
  check_size(mesh, scratch, 2 * n, "the scratch");
  if (n == 0) return;
  const std::span<double> a = scratch.first(n), r = scratch.last(n);
  const auto sample = [&](ClipId clip, double time, WrapMode wrap, std::span<double> into) {
    const Clip& c = clips[clip.value];
    sample_morph_weights(mesh, &c, wrap_time(time, c.duration, wrap), into);
  };
  const std::vector<Layer>& layers = stack.layers;
  // One normal layer of weight 1 without mask: its clip's weights as they are (SPEC 9).
  if (layers.size() == 1 && layers[0].mode == LayerMode::Normal && layers[0].weight == 1.0 && layers[0].mask == kNoMask) {
    sample(layers[0].clip, layers[0].time * layers[0].speed, layers[0].wrap, out);
    return;
  }
  const auto layer_weight = [&](const Layer& layer) {
    const double mask = layer.mask != kNoMask && mesh.morph_joint >= 0 ? double(masks[layer.mask.value].weights[size_t(mesh.morph_joint)]) : 1.0;
    return layer.weight * mask;
  };
  std::fill(out.begin(), out.end(), 0.0);
  double total = 0.0;
  for (const Layer& layer : layers) {
    if (layer.mode != LayerMode::Normal) continue;
    const double w = layer_weight(layer);
    if (w == 0.0) continue;
    total += w;
    sample(layer.clip, layer.time * layer.speed, layer.wrap, a);
    for (size_t i = 0; i < n; ++i) out[i] += w * a[i];
  }
  // The default weights are the rest term (SPEC 14), as a joint's rest transform is in SPEC 9.
  if (total < 1.0) {
    for (size_t i = 0; i < n; ++i) out[i] += (1.0 - total) * double(mesh.morph_weights[i]);
  } else {
    for (double& w : out) w /= total;
  }
  for (const Layer& layer : layers) {
    if (layer.mode != LayerMode::Additive) continue;
    const double w = layer_weight(layer);
    if (w == 0.0) continue;
    const LayerReference ref = layer_reference(layer, stack.references, clips);
    sample(layer.clip, layer.time * layer.speed, layer.wrap, a);
    sample(ref.clip, ref.time, WrapMode::Clamp, r);
    for (size_t i = 0; i < n; ++i) out[i] += w * (a[i] - r[i]);
  }
}

std::vector<double> sample_layer_morph_weights(const SkinnedMesh& mesh, const Skeleton& skeleton,
                                               std::span<const Clip> clips, std::span<const JointMask> masks,
                                               const LayerStack& stack) {
  validate_layer_stack(stack, skeleton, clips, masks);
  const size_t n = mesh.morph_targets.size();
  std::vector<double> out(n), scratch(2 * n);
  sample_layer_morph_weights(mesh, clips, masks, stack, out, scratch);
  return out;
}

bool any_morph_weight(std::span<const double> weights) {
  return std::any_of(weights.begin(), weights.end(), [](double w) { return w != 0.0; });
}

MorphedVertices morph_vertices(const SkinnedMesh& mesh, std::span<const double> weights) {
  const std::string item = mesh_item(mesh);
  if (weights.size() != mesh.morph_targets.size()) {
    throw Error(item, std::to_string(weights.size()) + " morph weights for " +
                          std::to_string(mesh.morph_targets.size()) + " targets");
  }
  const size_t n = mesh.vertex_count();
  MorphedVertices out;
  out.positions.resize(n);
  for (size_t v = 0; v < n; ++v) out.positions[v] = glm::dvec3(mesh.positions[v]);
  if (!mesh.normals.empty()) {
    out.normals.resize(n);
    for (size_t v = 0; v < n; ++v) out.normals[v] = glm::dvec3(mesh.normals[v]);
  }
  if (!mesh.tangents.empty()) {
    out.tangents.resize(n);
    for (size_t v = 0; v < n; ++v) out.tangents[v] = glm::dvec3(mesh.tangents[v]);
  }
  for (size_t k = 0; k < weights.size(); ++k) {
    const double w = weights[k];
    if (!std::isfinite(w)) throw Error(item + ": morph target " + std::to_string(k), "weight is not finite");
    if (w == 0.0) continue;
    const MorphTarget& t = mesh.morph_targets[k];
    for (size_t e = 0; e < t.vertices.size(); ++e) {
      const size_t v = t.vertices[e];
      if (v >= n) throw Error(item + ": morph target " + std::to_string(k), "vertex " + std::to_string(v) + " out of range");
      out.positions[v] += w * glm::dvec3(t.positions[e]);
      if (!t.normals.empty() && !out.normals.empty()) out.normals[v] += w * glm::dvec3(t.normals[e]);
      if (!t.tangents.empty() && !out.tangents.empty()) out.tangents[v] += w * glm::dvec3(t.tangents[e]);
    }
  }
  for (size_t v = 0; v < n; ++v) {
    const glm::dvec3& p = out.positions[v];
    if (!(std::abs(p.x) <= 3.4e38 && std::abs(p.y) <= 3.4e38 && std::abs(p.z) <= 3.4e38)) {
      throw Error(item + ": vertex " + std::to_string(v), "morphed position is not finite or overflows float32");
    }
  }
  for (glm::dvec3& d : out.normals) d = normalized_or_zero(d);
  for (glm::dvec3& d : out.tangents) d = normalized_or_zero(d);
  return out;
}

}  // namespace vkskin::cpu
