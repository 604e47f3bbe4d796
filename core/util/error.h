#pragma once
// Errors the core reports to its callers. The core throws; the boundary (server, rivetctl)
// catches and maps: InvalidInputError -> INVALID_ARGUMENT / exit code 2.
#include <cstddef>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <string_view>

namespace rivet::core {

// The caller's input (a frame, a scene, a target spec, an option) cannot be used as given.
// The message says what is wrong and what to fix.
class InvalidInputError : public std::runtime_error {
 public:
  explicit InvalidInputError(const std::string& message) : std::runtime_error(message) {}
};

// A value taken from outside, quoted for an error or log message: control characters and bytes
// beyond ASCII written as \xNN (a CR, LF, ESC, NEL or U+2028 from a client can neither forge a log
// line nor drive a terminal) and
// anything past `max_chars` cut, with the full length said, so a 1 MiB field gives a short message.
inline std::string Quoted(std::string_view text, std::size_t max_chars = 64) {
  std::string out = "'";
  const std::size_t shown = text.size() <= max_chars ? text.size() : max_chars;
  for (std::size_t i = 0; i < shown; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    // Bytes beyond ASCII too: a quoted value goes into log lines and messages, and some UTF-8
    // sequences (NEL, U+2028, U+2029, bidi overrides) split or disguise a line in their readers.
    if (c < 0x20 || c >= 0x7f || c == '\\') {
      char escaped[5];
      std::snprintf(escaped, sizeof(escaped), "\\x%02x", c);
      out += escaped;
    } else {
      out += static_cast<char>(c);
    }
  }
  out += "'";
  if (shown < text.size()) {
    out += "... (" + std::to_string(text.size()) + " bytes)";
  }
  return out;
}

}  // namespace rivet::core
