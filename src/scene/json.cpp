#include "scene/json.hpp"

#include "io/strict_json.hpp"

namespace vkskin::scene::detail {

nlohmann::json parse_strict_json(std::string_view text, const std::string& file_name) {
  return io::parse_strict_json<nlohmann::json>(text, file_name, kMaxJsonDepth);
}

}  // namespace vkskin::scene::detail
