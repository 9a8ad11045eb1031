// SPDX-License-Identifier: MIT
#include "vkskin/cpu/layers.hpp"
#include "vkskin/model/text.hpp"

#include "vkskin/math/quat.hpp"
#include "vkskin/model/error.hpp"

#include <cmath>
#include <string>
#include <vector>

namespace vkskin::cpu {
namespace {

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool finite(const glm::dquat& q) {
  return std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && std::isfinite(q.w);
}
bool same(const glm::dquat& a, const glm::dquat& b) { return a.x == b.x && a.y == b.y && a.z == b.z && a.w == b.w; }

// One term of the normal blend: a layer's sample (or the rest) at one joint, with its weight.
struct Term {
  glm::dvec3 t;
  glm::dquat r;
  glm::dvec3 s;
  double w;
};

double layer_weight(const Layer& layer, std::span<const JointMask> masks, size_t joint) {
  const double mask = layer.mask != kNoMask ? double(masks[layer.mask.value].weights[joint]) : 1.0;
  return layer.weight * mask;
}

}  // namespace

LocalPose sample_layer_stack(const Skeleton& skeleton, std::span<const Clip> clips, std::span<const JointMask> masks,
                             const LayerStack& stack) {
  validate_layer_stack(stack, skeleton, clips, masks);
  const std::vector<Layer>& layers = stack.layers;
  // Today's single clip (SPEC 9: bit for bit).
  if (layers.size() == 1 && layers[0].mode == LayerMode::Normal && layers[0].weight == 1.0 && layers[0].mask == kNoMask) {
    return sample_clip(skeleton, &clips[layers[0].clip.value], layers[0].time * layers[0].speed, layers[0].wrap);
  }

  const LocalPose rest = rest_pose(skeleton);
  std::vector<LocalPose> samples(layers.size()), references(layers.size());
  for (size_t k = 0; k < layers.size(); ++k) {
    const Layer& layer = layers[k];
    try {
      samples[k] = sample_clip(skeleton, &clips[layer.clip.value], layer.time * layer.speed, layer.wrap);
      if (layer.mode == LayerMode::Additive) {
        const LayerReference ref = layer_reference(layer, stack.references, clips);
        references[k] = sample_clip(skeleton, &clips[ref.clip.value], ref.time, WrapMode::Clamp);
      }
    } catch (const Error& e) {
      throw Error("layer " + std::to_string(k) + ": " + e.item(), e.problem(), e.code());
    }
  }

  LocalPose out = rest;
  std::vector<Term> terms;
  terms.reserve(kMaxLayers + 1);
  for (size_t j = 0; j < skeleton.joint_count(); ++j) {
    // Normal layers, then the rest fill or the normalization.
    terms.clear();
    double total = 0.0;
    for (size_t k = 0; k < layers.size(); ++k) {
      if (layers[k].mode != LayerMode::Normal) continue;
      const double w = layer_weight(layers[k], masks, j);
      total += w;
      if (w > 0.0) terms.push_back({samples[k].translation[j], samples[k].rotation[j], samples[k].scale[j], w});
    }
    if (total < 1.0) {
      terms.push_back({rest.translation[j], rest.rotation[j], rest.scale[j], 1.0 - total});
    } else {
      for (Term& term : terms) term.w /= total;
    }
    glm::dvec3 t = terms[0].t, s = terms[0].s;
    glm::dquat r = terms[0].r;
    if (terms.size() > 1) {
      const glm::dquat first = terms[0].r;  // every term here has w > 0
      glm::dquat sum(0.0, 0.0, 0.0, 0.0);
      t = s = glm::dvec3(0.0);
      for (const Term& term : terms) {
        t += term.w * term.t;
        s += term.w * term.s;
        const double sign = quat_dot(term.r, first) >= 0.0 ? 1.0 : -1.0;
        sum = glm::dquat(sum.w + sign * term.w * term.r.w, sum.x + sign * term.w * term.r.x,
                         sum.y + sign * term.w * term.r.y, sum.z + sign * term.w * term.r.z);
      }
      // dot(sum, first) >= w_first |first|^2 > 0: the sum is never zero.
      r = quat_normalize(sum);
    }

    // Additive layers in stack order.
    for (size_t k = 0; k < layers.size(); ++k) {
      if (layers[k].mode != LayerMode::Additive) continue;
      const double w = layer_weight(layers[k], masks, j);
      if (w == 0.0) continue;
      const glm::dvec3& ta = samples[k].translation[j];
      const glm::dvec3& tr = references[k].translation[j];
      if (ta != tr) t += w * (ta - tr);
      const glm::dquat& ra = samples[k].rotation[j];
      const glm::dquat& rr = references[k].rotation[j];
      if (!same(ra, rr)) {
        glm::dquat d = quat_mul(quat_conjugate(rr), ra);
        if (d.w < 0.0) d = -d;  // the shorter arc
        r = quat_mul(r, slerp_shortest(quat_identity<double>(), d, w));
      }
      const glm::dvec3& sa = samples[k].scale[j];
      const glm::dvec3& sr = references[k].scale[j];
      for (int c = 0; c < 3; ++c) {
        if (sr[c] != 0.0 && sa[c] != sr[c]) s[c] *= 1.0 + w * (sa[c] / sr[c] - 1.0);
      }
    }
    if (!finite(t) || !finite(r) || !finite(s)) {
      std::string item = "joint " + std::to_string(j);
      if (j < skeleton.names.size() && !skeleton.names[j].empty()) item += " " + quoted_name(skeleton.names[j]);
      throw Error(item, "the layered pose is not finite");
    }
    out.translation[j] = t;
    out.rotation[j] = r;
    out.scale[j] = s;
  }
  return out;
}

}  // namespace vkskin::cpu
