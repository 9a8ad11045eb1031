// SPDX-License-Identifier: MIT
#include "app/layers_cli.hpp"

#include "app/common.hpp"
#include "app/parse.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"

#include <charconv>

namespace vkskin::app {
namespace {

constexpr std::string_view kSeparators = "@*+~";

std::string item_of(std::string_view text) {
  std::string item = "--layer '";  // not "'" + string: g++ 12 warns falsely (-Wrestrict) on that form
  item += printable(text);
  return item + "'";
}

// The end of a number starting at `begin`: the next separator, except a sign right after an
// exponent's 'e' ("1e+2").
size_t number_end(std::string_view text, size_t begin) {
  size_t k = begin;
  for (; k < text.size(); ++k) {
    if (kSeparators.find(text[k]) == std::string_view::npos) continue;
    if (text[k] == '+' && k > begin && (text[k - 1] == 'e' || text[k - 1] == 'E')) continue;
    break;
  }
  return k;
}

double number(std::string_view text, const char* what) {
  try {
    return parse_time(text, what);
  } catch (const Error& e) {
    throw Error("", std::string(what) + " " + e.problem(), e.code());
  }
}

uint32_t resolve_clip_text(const io::Asset& asset, const std::string& clip) {
  const std::string count = "the file has " + std::to_string(asset.clips.size()) + " animation" +
                            (asset.clips.size() == 1 ? "" : "s");
  if (looks_like_index(clip)) {
    if (clip.size() > 1 && clip[0] == '0') throw Error("", "CLIP '" + clip + "': leading zeros are not accepted");
    uint64_t index = 0;
    const auto [end, ec] = std::from_chars(clip.data(), clip.data() + clip.size(), index);
    if (ec != std::errc() || end != clip.data() + clip.size() || index >= asset.clips.size()) {
      throw Error("", "CLIP " + clip + ": no such animation (" + count + ")");
    }
    return uint32_t(index);
  }
  for (size_t c = 0; c < asset.clips.size(); ++c) {
    if (asset.clips[c].name == clip) return uint32_t(c);
  }
  throw Error("", "CLIP '" + printable(clip) + "': no animation has that name (" + count +
                      "; a name containing @ * + ~ is given by its index)");
}

}  // namespace

LayerSpec parse_layer_spec(std::string_view text) {
  try {
    LayerSpec spec;
    spec.text = std::string(text);
    size_t k = text.find_first_of(kSeparators);
    spec.clip = std::string(text.substr(0, k));
    if (spec.clip.empty()) throw Error("", "empty CLIP; expected CLIP[@TIME][*WEIGHT][+additive][~MASKJOINT]");
    // Each part at most once, in this order.
    int stage = 0;
    auto enter = [&stage](int next, const char* part) {
      if (next <= stage) {
        throw Error("", std::string(part) + " repeated or out of order; expected CLIP[@TIME][*WEIGHT][+additive][~MASKJOINT]");
      }
      stage = next;
    };
    while (k < text.size()) {
      const char c = text[k];
      if (c == '@' || c == '*') {
        enter(c == '@' ? 1 : 2, c == '@' ? "@TIME" : "*WEIGHT");
        const size_t end = number_end(text, k + 1);
        const double v = number(text.substr(k + 1, end - k - 1), c == '@' ? "TIME" : "WEIGHT");
        if (c == '@') {
          spec.time = v;
        } else {
          spec.weight = v;
        }
        k = end;
      } else if (c == '+') {
        enter(3, "+additive");
        const size_t end = text.find('~', k);
        const std::string_view mode = text.substr(k + 1, end == std::string_view::npos ? end : end - k - 1);
        if (mode != "additive") throw Error("", "unknown mode '+" + printable(mode) + "'; the only one is +additive");
        spec.additive = true;
        k = end == std::string_view::npos ? text.size() : end;
      } else {  // '~': the rest is the joint name
        enter(4, "~MASKJOINT");
        spec.mask_joint = std::string(text.substr(k + 1));
        if (spec.mask_joint->empty()) throw Error("", "empty MASKJOINT after '~'");
        k = text.size();
      }
    }
    return spec;
  } catch (const Error& e) {
    throw Error(item_of(text), e.problem(), e.code());
  }
}

ResolvedLayers resolve_layers(const io::Asset& asset, const std::vector<std::string>& texts, double default_time) {
  ResolvedLayers out;
  if (texts.size() > kMaxLayers) {
    throw Error("--layer", std::to_string(texts.size()) + " layers; at most " + std::to_string(kMaxLayers) +
                               " are supported", ErrorCode::Limit);
  }
  for (const std::string& text : texts) {
    LayerSpec spec = parse_layer_spec(text);
    try {
      Layer layer;
      layer.clip = ClipId(resolve_clip_text(asset, spec.clip));
      layer.time = spec.time.value_or(default_time);
      layer.weight = spec.weight;
      layer.mode = spec.additive ? LayerMode::Additive : LayerMode::Normal;
      if (spec.mask_joint) {
        try {
          out.masks.push_back(build_joint_mask(asset.skeleton, {{*spec.mask_joint, 1.0f}}));
        } catch (const Error& e) {
          throw Error("", "MASKJOINT '" + printable(*spec.mask_joint) + "': " + e.problem(), e.code());
        }
        layer.mask = MaskId(uint32_t(out.masks.size() - 1));
      }
      validate_layer(layer, asset.skeleton, asset.clips, out.masks, out.stack.references);
      out.stack.layers.push_back(layer);
    } catch (const Error& e) {
      throw Error(item_of(text), e.item().empty() ? e.problem() : e.item() + ": " + e.problem(), e.code());
    }
    out.specs.push_back(std::move(spec));
  }
  validate_layer_stack(out.stack, asset.skeleton, asset.clips, out.masks);
  return out;
}

nlohmann::ordered_json layers_json(const io::Asset& asset, const ResolvedLayers& layers) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (size_t k = 0; k < layers.stack.layers.size(); ++k) {
    const Layer& layer = layers.stack.layers[k];
    const std::string& name = asset.clips[layer.clip.value].name;
    nlohmann::ordered_json o;
    o["clip"] = layer.clip.value;
    // An unnamed animation has a null name, as in the glTF JSON.
    o["clip_name"] = name.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(json_text(name));
    o["time"] = layer.time;
    o["weight"] = layer.weight;
    o["mode"] = layer_mode_name(layer.mode);
    const auto& joint = layers.specs[k].mask_joint;
    o["mask"] = joint ? nlohmann::ordered_json(json_text(*joint)) : nlohmann::ordered_json(nullptr);
    a.push_back(std::move(o));
  }
  return a;
}

}  // namespace vkskin::app
