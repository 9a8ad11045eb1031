// SPDX-License-Identifier: MIT
#include "app/parse.hpp"

#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"

#include <cfloat>
#include <charconv>
#include <cmath>
#include <system_error>

namespace vkskin::app {
namespace {

Error bad(std::string_view text, const std::string& option, const std::string& problem) {
  return bad_option(option, text, problem);
}

bool has_hex_prefix(std::string_view t) {
  if (!t.empty() && t[0] == '-') t.remove_prefix(1);
  return t.size() >= 2 && t[0] == '0' && (t[1] == 'x' || t[1] == 'X');
}

}  // namespace

Error bad_option(const std::string& option, std::string_view text, const std::string& problem) {
  std::string quoted = "'";  // not "'" + string: g++ 12 warns falsely (-Wrestrict) on that form
  quoted += printable(text);
  return Error("command line: " + option, quoted + "': " + problem);
}

double parse_time(std::string_view text, const std::string& option) {
  if (text.empty()) throw bad(text, option, "empty; expected a decimal number");
  if (has_hex_prefix(text)) throw bad(text, option, "hexadecimal is not accepted; expected a decimal number");
  double value = 0.0;
  // chars_format::general: no hexadecimal; from_chars also takes no '+' and no spaces.
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, std::chars_format::general);
  if (ec == std::errc::result_out_of_range) throw bad(text, option, "out of range");
  if (ec != std::errc() || end == text.data()) throw bad(text, option, "not a decimal number");
  if (end != text.data() + text.size()) throw bad(text, option, "trailing characters after the number");
  if (!std::isfinite(value)) throw bad(text, option, "not a finite number");
  if (std::abs(value) > double(FLT_MAX)) throw bad(text, option, "out of range (at most 3.4e38 in magnitude)");
  return value;
}

bool looks_like_index(std::string_view text) {
  return !text.empty() && text.find_first_not_of("0123456789") == std::string_view::npos;
}

uint64_t parse_count(std::string_view text, const std::string& option, uint64_t min, uint64_t max) {
  const std::string range = "expected an integer from " + std::to_string(min) + " to " + std::to_string(max);
  if (text.empty()) throw bad(text, option, "empty; " + range);
  if (has_hex_prefix(text)) throw bad(text, option, "hexadecimal is not accepted; " + range);
  if (!looks_like_index(text)) {
    const size_t digits = text.find_first_not_of("0123456789");
    throw bad(text, option, digits == 0 ? "not a decimal integer; " + range : "trailing characters after the number");
  }
  if (text.size() > 1 && text[0] == '0') throw bad(text, option, "leading zeros are not accepted");
  uint64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, 10);
  if (ec == std::errc::result_out_of_range || (ec == std::errc() && (value < min || value > max))) {
    throw bad(text, option, "out of range; " + range);
  }
  if (ec != std::errc() || end != text.data() + text.size()) throw bad(text, option, "not a decimal integer; " + range);
  return value;
}

}  // namespace vkskin::app
