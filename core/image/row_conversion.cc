#include "core/image/row_conversion.h"

#include <algorithm>

namespace rivet::core {

// The row conversions are compiled twice on x86-64, for AVX2 and for the baseline, and the loader
// picks one for the machine (as core/crossings does). Their pointers are __restrict: without it the
// compiler must assume a float store may change the row's bytes, and converts a sample at a time
// (12 % of the 8-bit frame's decode in perf, against 1.2 ms for the whole frame vectorised).
#if defined(__x86_64__) && defined(__GNUC__)
#define RIVET_AVX2_CLONE __attribute__((target_clones("avx2", "default")))
#else
#define RIVET_AVX2_CLONE
#endif

RIVET_AVX2_CLONE void ConvertRgb8Row(const std::uint8_t* __restrict row, int width, float scale,
                                     float* __restrict red, float* __restrict green, float* __restrict blue) {
  for (int u = 0; u < width; ++u) {
    red[u] = static_cast<float>(row[3 * u]) * scale;
    green[u] = static_cast<float>(row[3 * u + 1]) * scale;
    blue[u] = static_cast<float>(row[3 * u + 2]) * scale;
  }
}

RIVET_AVX2_CLONE void ConvertRgb16BigEndianRow(const std::uint8_t* __restrict row, int width, float scale,
                                               float* __restrict red, float* __restrict green,
                                               float* __restrict blue) {
  for (int u = 0; u < width; ++u) {
    const std::uint8_t* pixel = row + 6 * u;
    red[u] = static_cast<float>(pixel[0] << 8 | pixel[1]) * scale;
    green[u] = static_cast<float>(pixel[2] << 8 | pixel[3]) * scale;
    blue[u] = static_cast<float>(pixel[4] << 8 | pixel[5]) * scale;
  }
}

RIVET_AVX2_CLONE std::uint16_t ConvertRawBigEndianRow(const std::uint8_t* __restrict row, int width,
                                                      std::uint16_t* __restrict out) {
  std::uint16_t max_count = 0;
  for (int u = 0; u < width; ++u) {
    const auto count = static_cast<std::uint16_t>(row[2 * u] << 8 | row[2 * u + 1]);
    out[u] = count;
    max_count = std::max(max_count, count);
  }
  return max_count;
}

}  // namespace rivet::core
