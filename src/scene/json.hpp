// Strict JSON for scene files: nlohmann-json's SAX parser building a DOM that refuses duplicate
// keys, nesting deeper than kMaxJsonDepth, and documents whose estimated DOM size exceeds SPEC 8's
// 16 x the file size + 64 MiB. Internal to vkskin_scene.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <string_view>

namespace vkskin::scene::detail {

inline constexpr size_t kMaxJsonDepth = 16;

// Throws vkskin::Error(file_name, problem) on malformed or refused input.
nlohmann::json parse_strict_json(std::string_view text, const std::string& file_name);

}  // namespace vkskin::scene::detail
