// SPDX-License-Identifier: MIT
#include "app/workload_w4.hpp"

#include "vkskin/model/w1.hpp"

#include <cmath>

namespace vkskin::app {

std::vector<JointMask> w4_masks(const Skeleton& s) {
  return {build_joint_mask(s, {{s.names.at(10), 1.0f}}), build_joint_mask(s, {{s.names.at(1), 1.0f}})};
}

LayerStack w4_stack(uint32_t character, uint32_t frame, double duration) {
  const double t = w1_instance_time(character, frame, duration);
  const double a = 0.13 * character - std::floor(0.13 * character);
  LayerStack stack;
  auto layer = [&](double offset, double weight) {
    Layer l;
    l.clip = ClipId(0);
    l.time = t + offset;
    l.weight = weight;
    l.wrap = WrapMode::Loop;
    return l;
  };
  stack.layers = {layer(0.0, a), layer(0.5, 1.0 - a), layer(1.0, 1.0), layer(1.5, 0.25)};
  stack.layers[2].mode = LayerMode::Additive;
  stack.layers[2].mask = MaskId(0);
  stack.layers[3].mask = MaskId(1);
  return stack;
}

void w4_records(ClipId clip, const MaskId mask_ids[2], uint32_t characters, uint32_t frame, double duration,
                std::vector<Layer>& out) {
  for (uint32_t c = 0; c < characters; ++c) {
    const LayerStack stack = w4_stack(c, frame, duration);
    for (uint32_t k = 0; k < kW4LayersPerCharacter; ++k) {
      const Layer& l = stack.layers[k];
      Layer& g = out[size_t(c) * kW4LayersPerCharacter + k];
      g.clip = clip;
      g.time = float(l.time);
      g.speed = 1.0f;
      g.wrap = l.wrap;
      g.weight = float(l.weight);
      g.mode = l.mode;
      g.mask = l.mask != kNoMask ? mask_ids[l.mask.value] : kNoMask;
      g.reference = kNoReference;
    }
  }
}

}  // namespace vkskin::app
