// libFuzzer target: the frame intake, DecodeFrame (core/image/frame.h): the bytes of a Measure
// request's image, a Capture's spooled file and Calibrate's two frames.
// Contract: a frame is decoded to the format's size or refused with InvalidInputError; nothing
// else escapes and nothing crashes. A small format (64 x 64 colour, 128 x 128 raw) keeps the
// inputs small; no code path depends on the size.
//
// Each input is decoded as it is, then (where it differs) with every chunk's CRC recomputed:
// a mutated chunk almost always fails its CRC, so without the repair the mutations would never
// reach the header check's edge cases or the inflating and filtering of the rows.
//
// The repaired input is also read by libpng (DecodeFrameWithLibpng, the reference): both
// readers must refuse it or both give the same frame, pixel for pixel.
#include <zlib.h>
#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "core/image/frame.h"
#include "core/util/error.h"

namespace {

const rivet::core::FrameFormat kFormat{.colour_width_px = 64, .colour_height_px = 64};

// The frame, or an empty one when refused; aborts on anything else.
template <typename Reader>
rivet::core::ColourFrame Decode(std::span<const std::uint8_t> png, Reader read) {
  try {
    rivet::core::ColourFrame frame = read(png, kFormat);
    if (frame.width_px() != 64 || frame.height_px() != 64 || frame.green.size() != frame.red.size() ||
        frame.blue.size() != frame.red.size()) {
      std::abort();
    }
    return frame;
  } catch (const rivet::core::InvalidInputError&) {
  }
  return {};
}

rivet::core::ColourFrame Fast(std::span<const std::uint8_t> png) {
  return Decode(png, [](auto bytes, const auto& format) { return rivet::core::DecodeFrame(bytes, format); });
}

// The fast reader against libpng on one input.
void Compare(std::span<const std::uint8_t> png) {
  const rivet::core::ColourFrame fast = Fast(png);
  const rivet::core::ColourFrame reference = Decode(
      png, [](auto bytes, const auto& format) { return rivet::core::DecodeFrameWithLibpng(bytes, format); });
  if (fast.red.empty() != reference.red.empty()) std::abort();
  if (fast.red.empty()) return;
  if (fast.encoding != reference.encoding || fast.full_scale != reference.full_scale ||
      cv::norm(fast.red, reference.red, cv::NORM_INF) != 0.0 ||
      cv::norm(fast.green, reference.green, cv::NORM_INF) != 0.0 ||
      cv::norm(fast.blue, reference.blue, cv::NORM_INF) != 0.0) {
    std::abort();
  }
}

std::uint32_t BigEndianU32(const std::uint8_t* bytes) {
  return static_cast<std::uint32_t>(bytes[0]) << 24 | static_cast<std::uint32_t>(bytes[1]) << 16 |
         static_cast<std::uint32_t>(bytes[2]) << 8 | bytes[3];
}

// The input with the CRC of every whole chunk after the signature recomputed.
std::vector<std::uint8_t> WithRepairedCrcs(std::span<const std::uint8_t> png) {
  std::vector<std::uint8_t> out(png.begin(), png.end());
  for (std::size_t at = 8; at + 12 <= out.size();) {
    const std::uint32_t length = BigEndianU32(out.data() + at);
    if (length > out.size() - at - 12) break;
    const auto crc = static_cast<std::uint32_t>(crc32(0, out.data() + at + 4, length + 4));
    for (int i = 0; i < 4; ++i) out[at + 8 + length + i] = static_cast<std::uint8_t>(crc >> (24 - 8 * i));
    at += 12 + length;
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> input(data, size);
  Fast(input);
  Compare(WithRepairedCrcs(input));
  return 0;
}
