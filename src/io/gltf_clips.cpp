// SPDX-License-Identifier: MIT
// glTF animations: one Clip per animation. Each sampler's keys are decoded once (by input,
// output, interpolation and path kind) and assigned to every channel and animation using them.
#include "io/gltf_importer.hpp"

#include "vkskin/math/quat.hpp"
#include "vkskin/model/text.hpp"

#include <algorithm>
#include <cmath>
#include <set>

namespace vkskin::io::gltf {

// ---------------------------------------------------------------------------------------------
// Animations

const std::vector<float>& Importer::sampler_times(int64_t input, const std::string& sitem) {
  if (auto it = times_.find(input); it != times_.end()) return it->second;
  const AccessorData in = acc_.read(input, sitem + " input", {{Type::Scalar}, true, {}, {}});
  std::vector<float> times(in.count);
  size_t repeats = 0;
  for (size_t k = 0; k < in.count; ++k) {
    const double t = in.values[k];
    if (!std::isfinite(t)) {
      fail(sitem, "input accessor " + std::to_string(input) + " key " + std::to_string(k) + " time is " + num(t));
    }
    if (k > 0 && t < in.values[k - 1]) {
      fail(sitem, "input accessor " + std::to_string(input) + " key " + std::to_string(k) + " time " + num(t) +
                      " decreases from the previous key time " + num(in.values[k - 1]) + " (times must not decrease)");
    }
    times[k] = float(t);
    repeats += k > 0 && times[k] == times[k - 1];
  }
  // SPEC 2: equal consecutive times (in the file, or once rounded to float) are a step: the later
  // key holds from that time on, as three.js plays them. Each earlier key of a run moves down by
  // one float step, so the clip keeps strictly increasing times and every sampler (CPU and GPU)
  // plays the step unchanged; before the step the curve runs 1 ulp shorter, far below SPEC 6.
  if (repeats > 0) {
    for (size_t k = in.count - 1; k > 0; --k) {
      if (times[k - 1] < times[k]) continue;
      // Near 0 the step below would be subnormal, which a GPU may flush to zero (an equal time again).
      const float down = std::nextafter(times[k], -INFINITY);
      times[k - 1] = std::isnormal(down) ? down : std::min(down, times[k] - 1e-37f);
    }
    warn(sitem, "input accessor " + std::to_string(input) + " has " + std::to_string(repeats) +
                    " key time(s) equal to the previous one; each is played as a step (the later key holds from that time on)");
  }
  return times_.emplace(input, std::move(times)).first->second;
}

const Importer::CachedSampler& Importer::sampler_values(const SamplerDoc& smp, PathKind kind, const std::string& sitem,
                                                        const std::string& path, size_t weight_count) {
  const bool rotation = kind == PathKind::Rotation;
  const auto key = std::make_tuple(smp.input, smp.output, int(smp.interpolation), int(kind), weight_count);
  if (auto it = samplers_.find(key); it != samplers_.end()) return it->second;
  const std::vector<float>& times = sampler_times(smp.input, sitem);
  const size_t per_key = (smp.interpolation == Interpolation::CubicSpline ? 3 : 1) * weight_count;
  const AccessorRule vec3_rule{{Type::Vec3}, true, kAllInts, kAllInts};
  const AccessorRule rot_rule{{Type::Vec4}, true, kAllInts, {}};
  // glTF: morph weights are float or normalized integers.
  const AccessorRule weights_rule{{Type::Scalar}, true, kAllInts, {}};
  const AccessorRule& rule = rotation ? rot_rule : kind == PathKind::Weights ? weights_rule : vec3_rule;
  const std::string use = sitem + " output (" + path + ")";
  const AccessorDoc& a = acc_.checked(smp.output, use, rule);
  if (a.count / per_key != uint64_t(times.size()) || a.count % per_key != 0) {  // before reading anything
    fail(sitem, "output accessor " + std::to_string(smp.output) + " has " + std::to_string(a.count) +
                    " elements for " + std::to_string(times.size()) + " keys" +
                    (kind == PathKind::Weights ? " of " + std::to_string(weight_count) + " morph weights" : "") +
                    (smp.interpolation == Interpolation::CubicSpline ? " (CUBICSPLINE needs 3 per key)" : ""));
  }
  const AccessorData out = acc_.read(smp.output, use, rule);
  for (size_t k = 0; k < out.values.size(); ++k) {
    if (!std::isfinite(out.values[k])) {
      fail(sitem, "output accessor " + std::to_string(smp.output) + " element " +
                      std::to_string(k / size_t(out.components)) + " is " + num(out.values[k]));
    }
  }
  CachedSampler c;
  if (kind == PathKind::Weights) {
    c.scalar.times = times;
    c.scalar.interpolation = smp.interpolation;
    std::vector<float> values(out.values.size());
    for (size_t e = 0; e < values.size(); ++e) values[e] = float(out.values[e]);
    c.scalar.values = std::move(values);
  } else if (rotation) {
    c.quat.times = times;
    c.quat.interpolation = smp.interpolation;
    c.quat.values.resize(out.count);
    for (size_t e = 0; e < out.count; ++e) {
      glm::dquat q = quat_from_xyzw(out.at(e, 0), out.at(e, 1), out.at(e, 2), out.at(e, 3));
      if (per_key == 1 || e % 3 == 1) {
        const double len = glm::length(q);
        if (!(len > 1e-6)) {
          fail(sitem, "output accessor " + std::to_string(smp.output) + " key " + std::to_string(e / per_key) +
                          " is a zero quaternion");
        }
        q /= len;
      }
      c.quat.values[e] = glm::quat(q);
    }
  } else {
    c.vec3.times = times;
    c.vec3.interpolation = smp.interpolation;
    c.vec3.values.resize(out.count);
    for (size_t e = 0; e < out.count; ++e) c.vec3.values[e] = glm::vec3(out.at(e, 0), out.at(e, 1), out.at(e, 2));
  }
  return samplers_.emplace(key, std::move(c)).first->second;
}

Clip Importer::build_clip(size_t index) {
  const AnimationDoc& anim = d_.animations[index];
  const std::string aitem = "animation " + std::to_string(index);
  Clip clip;
  clip.name = anim.name;
  clip.joints.resize(d_.nodes.size());
  std::set<std::pair<int64_t, std::string>> targeted;
  for (size_t c = 0; c < anim.channels.size(); ++c) {
    const ChannelDoc& ch = anim.channels[c];
    const std::string item = aitem + " channel " + std::to_string(c);
    if (ch.node < 0) {
      warn(item, "has no target node; ignored");
      continue;
    }
    if (size_t(ch.node) >= d_.nodes.size()) {
      fail(item, "target node " + std::to_string(ch.node) + " does not exist (the file has " +
                     std::to_string(d_.nodes.size()) + " nodes)");
    }
    if (size_t(ch.sampler) >= anim.samplers.size()) {
      fail(item, "sampler " + std::to_string(ch.sampler) + " does not exist (the animation has " +
                     std::to_string(anim.samplers.size()) + ")");
    }
    const std::string& path = ch.path;
    // The morph weights of the node's mesh: as many per key as its primitives have targets.
    size_t weight_count = 0;
    if (path == "weights") {
      const int32_t mesh = d_.nodes[size_t(ch.node)].mesh;
      weight_count = mesh < 0 || d_.meshes[size_t(mesh)].primitives.empty()
                         ? 0
                         : d_.meshes[size_t(mesh)].primitives[0].targets.size();
      if (weight_count == 0) {
        warn(item, "weights channel on node " + std::to_string(ch.node) + ", which has no morph targets; ignored");
        continue;
      }
    }
    if (path != "translation" && path != "rotation" && path != "scale" && path != "weights") {
      warn(item, "unknown target path \"" + printable(path) + "\"; ignored");
      continue;
    }
    if (!targeted.insert({ch.node, path}).second) {
      warn(item, "node " + std::to_string(ch.node) + " " + path + " is animated twice; the later channel wins");
    }
    const SamplerDoc& smp = anim.samplers[size_t(ch.sampler)];
    const std::string sitem = aitem + " sampler " + std::to_string(ch.sampler);
    const PathKind kind = path == "rotation" ? PathKind::Rotation : path == "weights" ? PathKind::Weights : PathKind::Vec3;
    const CachedSampler& cached = sampler_values(smp, kind, sitem, path, std::max<size_t>(weight_count, 1));
    JointTracks& jt = clip.joints[size_t(ch.node)];
    // Plain assignments of the cached arrays: with model::Track's shared key arrays these are O(1).
    if (kind == PathKind::Weights) {
      jt.weights = cached.scalar;
      jt.weight_count = uint32_t(weight_count);
    } else if (path == "rotation") {
      jt.rotation.times = cached.quat.times;
      jt.rotation.values = cached.quat.values;
      jt.rotation.interpolation = cached.quat.interpolation;
    } else {
      Track<glm::vec3>& t = path == "translation" ? jt.translation : jt.scale;
      t.times = cached.vec3.times;
      t.values = cached.vec3.values;
      t.interpolation = cached.vec3.interpolation;
    }
  }
  return clip;
}

void Importer::build_clips() {
  // Each clip holds one JointTracks per node: bound animations x nodes (a small file could ask for
  // millions of empty animations over thousands of nodes).
  if (uint64_t(d_.animations.size()) * uint64_t(d_.nodes.size()) > kMaxClipJoints) {
    fail("animations", std::to_string(d_.animations.size()) + " animations x " + std::to_string(d_.nodes.size()) +
                           " nodes exceed the limit of " + std::to_string(kMaxClipJoints) + " animated node slots");
  }
  const uint64_t slot_bytes = uint64_t(d_.animations.size()) * uint64_t(d_.nodes.size()) * sizeof(JointTracks);
  if (slot_bytes > derived_budget(acc_.total_bytes())) {
    fail("animations", std::to_string(d_.animations.size()) + " animations x " + std::to_string(d_.nodes.size()) +
                           " nodes need " + std::to_string(slot_bytes) + " bytes of clip slots, more than this file's size allows (" +
                           std::to_string(derived_budget(acc_.total_bytes())) + ")");
  }
  for (size_t a = 0; a < d_.animations.size(); ++a) asset_.clips.push_back(build_clip(a));
}

}  // namespace vkskin::io::gltf
