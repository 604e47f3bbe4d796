#include "core/util/error.h"

#include <gtest/gtest.h>

namespace rivet::core {
namespace {

TEST(Quoted, ShortPrintableTextIsQuotedAsIs) { EXPECT_EQ(Quoted("R-0001"), "'R-0001'"); }

TEST(Quoted, ControlCharactersAreEscapedSoNoLineCanBeForged) {
  EXPECT_EQ(Quoted("R1\r\n2026 INFO forged\x1b[2J"), "'R1\\x0d\\x0a2026 INFO forged\\x1b[2J'");
  EXPECT_EQ(Quoted("a\\b"), "'a\\x5cb'") << "a backslash is escaped, so an escape cannot be faked";
  EXPECT_EQ(Quoted(std::string_view("a\0b", 3)), "'a\\x00b'");
  // Beyond ASCII every byte is escaped: NEL, U+2028 and U+2029 split a line in many log readers.
  EXPECT_EQ(Quoted("R1\xc2\x85-forged"), "'R1\\xc2\\x85-forged'");
  EXPECT_EQ(Quoted("P\xe2\x80\xa8-2"), "'P\\xe2\\x80\\xa8-2'");
}

TEST(Quoted, LongValuesAreCutWithTheirLengthSaid) {
  const std::string token(1 << 20, 'f');
  const std::string quoted = Quoted(token);
  EXPECT_EQ(quoted, "'" + std::string(64, 'f') + "'... (1048576 bytes)");
  EXPECT_EQ(Quoted("abcdef", 3), "'abc'... (6 bytes)");
}

}  // namespace
}  // namespace rivet::core
