// libFuzzer target: the point codec's decoder, DecodePoints (storage/rows/point_codec.h), which reads
// every stored measurement's points blob (a damaged file is outside input too). The first byte
// is the encoding number, the rest the blob. Contract: refused with std::runtime_error, or
// decoded to points that encode back to the same bytes (a NaN may come back quieted).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>
#include <stdexcept>
#include <vector>

#include "storage/rows/point_codec.h"

namespace {

float FloatAt(const std::uint8_t* bytes) {
  std::uint32_t bits = 0;
  for (int i = 0; i < 4; ++i) bits |= static_cast<std::uint32_t>(bytes[i]) << (8 * i);
  float value = 0.0f;
  std::memcpy(&value, &bits, sizeof(value));
  return value;
}

bool SameRecord(const std::uint8_t* a, const std::uint8_t* b) {
  for (std::size_t at = 0; at < 20; at += 4) {
    if (std::memcmp(a + at, b + at, 4) != 0 &&
        !(std::isnan(FloatAt(a + at)) && std::isnan(FloatAt(b + at)))) {
      return false;
    }
  }
  return a[20] == b[20];
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::span<const std::uint8_t> blob(data + 1, size - 1);
  std::vector<rivet::core::MeasuredPoint> points;
  try {
    points = rivet::storage::DecodePoints(data[0], blob);
  } catch (const std::runtime_error&) {
    return 0;
  }
  const std::vector<std::uint8_t> again = rivet::storage::EncodePoints(points);
  if (again.size() != blob.size()) std::abort();
  for (std::size_t at = 0; at < again.size(); at += rivet::storage::kPointRecordBytes) {
    if (!SameRecord(again.data() + at, blob.data() + at)) std::abort();
  }
  return 0;
}
