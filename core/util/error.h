#pragma once
// Errors the core reports to its callers. The core throws; the boundary (server, rivetctl)
// catches and maps: InvalidInputError -> INVALID_ARGUMENT / exit code 2.
#include <stdexcept>
#include <string>

namespace rivet::core {

// The caller's input (a frame, a scene, a target spec, an option) cannot be used as given.
// The message says what is wrong and what to fix.
class InvalidInputError : public std::runtime_error {
 public:
  explicit InvalidInputError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace rivet::core
