// SPDX-License-Identifier: MIT
// The error policy of vkskin (see docs/cli.md "Errors"):
// - Loading, importing and validation (once per asset) throw vkskin::Error, whose message names
//   the item and the problem; the CLI adds the file name: "error: <file>: <item>: <problem>".
// - Vulkan failures throw vkskin::VulkanError (src/vk) carrying the VkResult.
// - Per-frame paths neither throw nor allocate: they return a Status.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace vkskin {

/// What kind of failure an Error is, for a caller that reacts by kind; the message says the rest.
enum class ErrorCode : uint8_t {
  Format,           ///< malformed or inconsistent data (the default: most errors are about input)
  Io,               ///< a file that cannot be opened or read
  Unsupported,      ///< valid input using a feature, version or extension vkskin does not implement
  Limit,            ///< input beyond one of vkskin's limits (SPEC 8 sizes, device ranges)
  InvalidArgument,  ///< an API call or option the caller got wrong
};

/// "format", "io", "unsupported", "limit", "invalid_argument".
constexpr const char* error_code_name(ErrorCode code) {
  switch (code) {
    case ErrorCode::Format: return "format";
    case ErrorCode::Io: return "io";
    case ErrorCode::Unsupported: return "unsupported";
    case ErrorCode::Limit: return "limit";
    case ErrorCode::InvalidArgument: return "invalid_argument";
  }
  return "format";
}

class Error : public std::runtime_error {
 public:
  Error(std::string item, std::string problem, ErrorCode code = ErrorCode::Format)
      : std::runtime_error(item.empty() ? problem : item + ": " + problem),
        item_(std::move(item)),
        problem_(std::move(problem)),
        code_(code) {}
  [[nodiscard]] const std::string& item() const { return item_; }
  [[nodiscard]] const std::string& problem() const { return problem_; }
  [[nodiscard]] ErrorCode code() const { return code_; }

 private:
  std::string item_;
  std::string problem_;
  ErrorCode code_;
};

}  // namespace vkskin
