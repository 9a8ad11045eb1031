// SPDX-License-Identifier: MIT
// Text that came from a file (names, extension strings, paths) or from a user, made safe to print
// in one diagnostic line (SPEC section 8): no file can forge an `error:` line or flood a terminal.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace vkskin {

/// Longest piece of file text kept in a message, and longest message line (SPEC section 8).
inline constexpr size_t kMaxQuotedChars = 200;
inline constexpr size_t kMaxMessageChars = 1000;

/// Length of the valid UTF-8 sequence starting at text[i] (1 for ASCII; RFC 3629: no overlongs,
/// no surrogates, at most U+10FFFF), or 0 when the bytes there are not one.
size_t utf8_sequence_length(std::string_view text, size_t i);

/// `text` with control characters (0x00-0x1f, 0x7f) and bytes that are not valid UTF-8 written as
/// `\xNN`, and a backslash as `\\`; cut after max_chars output characters with `...`.
std::string printable(std::string_view text, size_t max_chars = kMaxQuotedChars);

/// A name from a file as a message shows it: 'printable(name)', cut at kMaxQuotedChars, so that a
/// message about a 1 MB name still fits its line with the problem in it.
inline std::string quoted_name(std::string_view name) {
  std::string q(1, '\'');  ///< not "'" + string: g++ 12 warns falsely (-Wrestrict) on that form
  q += printable(name);
  q += '\'';
  return q;
}

/// One diagnostic line: control characters and invalid UTF-8 escaped as by printable() (backslashes
/// kept, since quoted parts are already printable()), cut at kMaxMessageChars.
std::string message_line(std::string_view text);

/// A number in a message: %.9g (SPEC 4's 9 significant digits).
std::string number_text(double x);

}  // namespace vkskin
