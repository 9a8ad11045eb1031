// SPDX-License-Identifier: MIT
// `vkskin eval --layer SPEC` (SPEC section 9): the layer syntax, its resolution against a file's
// clips and joints, and the "layers" echo of the output. Kept apart from cmd_eval.cpp so that the
// command itself only chooses between a single clip and a stack.
#pragma once

#include "vkskin/io/asset.hpp"
#include "vkskin/model/layers.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vkskin::app {

// One --layer text, split: CLIP[@TIME][*WEIGHT][+additive][~MASKJOINT], parts in that order.
struct LayerSpec {
  std::string text;                      // as given (for messages)
  std::string clip;                      // index or name, not yet resolved
  std::optional<double> time;            // none: --time
  double weight = 1.0;                   // range checked by validate_layer
  bool additive = false;
  std::optional<std::string> mask_joint;  // ~MASKJOINT: that joint's subtree, weight 1
};

// Throws vkskin::Error("--layer 'TEXT'", problem) for an empty CLIP, parts out of order or
// repeated, a suffix other than "+additive", an empty mask joint, and numbers that app/parse.hpp's
// parse_time rejects (TIME and WEIGHT are strict decimal numbers; an exponent may carry a sign).
LayerSpec parse_layer_spec(std::string_view text);

// A stack ready for cpu::sample_layer_stack, with what the output echoes.
struct ResolvedLayers {
  std::vector<LayerSpec> specs;  // parallel to stack.layers
  LayerStack stack;
  std::vector<JointMask> masks;  // the layers' own masks (layer k's mask index points here)
};

// Parses every --layer and resolves it against the asset: CLIP as an index (digits, no leading
// zeros) or an animation name, the mask joint by name, TIME defaulting to default_time. Every
// problem, validate_layer's included (weight outside [0, 1], more than 8 layers), is thrown as
// vkskin::Error("--layer 'TEXT'", problem) (the command adds the file in front).
ResolvedLayers resolve_layers(const io::Asset& asset, const std::vector<std::string>& texts, double default_time);

// The "layers" array of the eval output: {"clip", "clip_name", "time", "weight", "mode", "mask"}
// per layer (SPEC 9).
nlohmann::ordered_json layers_json(const io::Asset& asset, const ResolvedLayers& layers);

}  // namespace vkskin::app
