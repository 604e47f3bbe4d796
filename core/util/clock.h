#pragma once
// The wall clock as stored and reported everywhere: microseconds since the Unix epoch, UTC.
#include <chrono>
#include <cstdint>

namespace rivet::core {

inline std::int64_t NowUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace rivet::core
