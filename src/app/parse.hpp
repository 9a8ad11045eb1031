// SPDX-License-Identifier: MIT
// Strict number parsing for the command line (SPEC section 8): the whole text is one decimal
// number, or it is an error naming the option. CLI11's own conversions accept "", "0x10" and
// "nan", so every numeric option is taken as text and read here.
#pragma once

#include "vkskin/model/error.hpp"

#include <cstdint>
#include <string>
#include <string_view>

namespace vkskin::app {

// A finite decimal number ("-0.2", "1e-3"): no sign '+', spaces, hexadecimal, inf or nan, and
// within float range (the GPU samples float times). Throws vkskin::Error("command line: OPTION", ...).
double parse_time(std::string_view text, const std::string& option);

// A decimal integer in [min, max]: digits only, no sign, no leading zeros ("0" itself is fine).
uint64_t parse_count(std::string_view text, const std::string& option, uint64_t min, uint64_t max);

// True when `text` is written as an index (digits only): --clip and --device then read it with
// parse_count; anything else is a name.
bool looks_like_index(std::string_view text);

// The error of an option whose text is malformed: Error("command line: OPTION", "'TEXT': problem"),
// the text printed escaped (model/text.hpp).
Error bad_option(const std::string& option, std::string_view text, const std::string& problem);

}  // namespace vkskin::app
