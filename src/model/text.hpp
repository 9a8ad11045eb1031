// Text that came from a file (names, extension strings, paths) or from a user, made safe to print
// in one diagnostic line (SPEC section 8): no file can forge an `error:` line or flood a terminal.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace vkskin {

// Longest piece of file text kept in a message, and longest message line (SPEC section 8).
inline constexpr size_t kMaxQuotedChars = 200;
inline constexpr size_t kMaxMessageChars = 1000;

// Length of the valid UTF-8 sequence starting at text[i] (1 for ASCII; RFC 3629: no overlongs,
// no surrogates, at most U+10FFFF), or 0 when the bytes there are not one.
size_t utf8_sequence_length(std::string_view text, size_t i);

// `text` with control characters (0x00-0x1f, 0x7f) and bytes that are not valid UTF-8 written as
// `\xNN`, and a backslash as `\\`; cut after max_chars output characters with `...`.
std::string printable(std::string_view text, size_t max_chars = kMaxQuotedChars);

// One diagnostic line: control characters and invalid UTF-8 escaped as by printable() (backslashes
// kept, since quoted parts are already printable()), cut at kMaxMessageChars.
std::string message_line(std::string_view text);

}  // namespace vkskin
