// SPDX-License-Identifier: MIT
// File text in diagnostics (SPEC section 8): what printable() and message_line() let through.
#include "vkskin/model/text.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace vkskin;

TEST(Text, Utf8SequenceLengthFollowsRfc3629) {
  EXPECT_EQ(utf8_sequence_length("a", 0), 1u);
  EXPECT_EQ(utf8_sequence_length("\xc3\xa9", 0), 2u);          // e acute
  EXPECT_EQ(utf8_sequence_length("\xe2\x82\xac", 0), 3u);      // euro sign
  EXPECT_EQ(utf8_sequence_length("\xf0\x9f\x98\x80", 0), 4u);  // U+1F600
  EXPECT_EQ(utf8_sequence_length("\xc0\x80", 0), 0u);          // overlong NUL
  EXPECT_EQ(utf8_sequence_length("\xe0\x80\x80", 0), 0u);      // overlong 3-byte
  EXPECT_EQ(utf8_sequence_length("\xed\xa0\x80", 0), 0u);      // UTF-16 surrogate
  EXPECT_EQ(utf8_sequence_length("\xf4\x90\x80\x80", 0), 0u);  // above U+10FFFF
  EXPECT_EQ(utf8_sequence_length("\xe2\x82", 0), 0u);          // cut short
  EXPECT_EQ(utf8_sequence_length("\xe9t\xe9", 0), 0u);         // Latin-1 bytes
  EXPECT_EQ(utf8_sequence_length("\x80", 0), 0u);              // lone continuation byte
}

TEST(Text, PrintableEscapesControlsBackslashesAndInvalidBytes) {
  EXPECT_EQ(printable("joint_01"), "joint_01");
  EXPECT_EQ(printable("a\nerror: x"), "a\\x0aerror: x");
  EXPECT_EQ(printable("\x1b[2J\x7f"), "\\x1b[2J\\x7f");
  EXPECT_EQ(printable(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(printable("C:\\x0a"), "C:\\\\x0a");  // a literal backslash cannot pose as an escape
  EXPECT_EQ(printable("caf\xc3\xa9"), "caf\xc3\xa9");
  EXPECT_EQ(printable("caf\xe9"), "caf\\xe9");
}

TEST(Text, PrintableCutsAtTheLimitWithAnEllipsis) {
  EXPECT_EQ(printable(std::string(200, 'a')), std::string(200, 'a'));
  EXPECT_EQ(printable(std::string(201, 'a')), std::string(200, 'a') + "...");
  // An escape counts as one character and is never split.
  EXPECT_EQ(printable(std::string(3, '\n'), 2), "\\x0a\\x0a...");
  EXPECT_EQ(printable("\xc3\xa9\xc3\xa9\xc3\xa9", 2), "\xc3\xa9\xc3\xa9...");
}

TEST(Text, MessageLineKeepsBackslashesAndCutsAtAThousand) {
  EXPECT_EQ(message_line("f.glb: node \\x0a: bad\n"), "f.glb: node \\x0a: bad\\x0a");
  const std::string line = message_line(std::string(5000, 'x'));
  EXPECT_EQ(line, std::string(kMaxMessageChars, 'x') + "...");
}
