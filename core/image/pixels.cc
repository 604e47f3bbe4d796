#include "core/image/pixels.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <sstream>

#include "core/image/row_conversion.h"
#include "core/util/error.h"

namespace rivet::core {
namespace {

constexpr std::array kFormats = {
    PixelFormat::kBayerRg8,  PixelFormat::kBayerRg12, PixelFormat::kBayerRg12Packed,
    PixelFormat::kBayerRg16, PixelFormat::kRgb8,      PixelFormat::kRgb16};

std::string BytesPerSample(PixelFormat format) {
  switch (format) {
    case PixelFormat::kBayerRg8: return "1 byte per photosite";
    case PixelFormat::kBayerRg12:
    case PixelFormat::kBayerRg16: return "2 bytes per photosite";
    case PixelFormat::kBayerRg12Packed: return "3 bytes per 2 photosites";
    case PixelFormat::kRgb8: return "3 bytes per pixel";
    case PixelFormat::kRgb16: return "6 bytes per pixel";
  }
  return "";
}

// Checks everything but the sample values; throws InvalidInputError saying what was expected.
void CheckPixels(const PixelView& pixels, const FrameFormat& format) {
  if (const std::string problem = format.Check(); !problem.empty()) {
    throw InvalidInputError(problem);
  }
  const int expected_width = IsBayer(pixels.format) ? 2 * format.colour_width_px : format.colour_width_px;
  const int expected_height = IsBayer(pixels.format) ? 2 * format.colour_height_px : format.colour_height_px;
  if (pixels.width_px != expected_width || pixels.height_px != expected_height) {
    std::ostringstream out;
    out << "raw frame is " << DescribePixels(pixels) << "; the calibration expects "
        << (IsBayer(pixels.format) ? "Bayer frames of " : "RGB frames of ") << expected_width << " x "
        << expected_height << (IsBayer(pixels.format) ? " photosites" : " pixels") << " (colour frame "
        << format.colour_width_px << " x " << format.colour_height_px << ")";
    throw InvalidInputError(out.str());
  }
  const std::uint64_t expected_bytes = PixelBytes(pixels.format, pixels.width_px, pixels.height_px);
  if (pixels.bytes.size() != expected_bytes) {
    throw InvalidInputError("raw frame " + DescribePixels(pixels) + " must hold " +
                            std::to_string(expected_bytes) + " bytes (" + BytesPerSample(pixels.format) +
                            "); got " + std::to_string(pixels.bytes.size()));
  }
}

std::uint16_t Load16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }

// BayerRG12p: two photosites in three bytes, least significant bits first.
std::vector<std::uint16_t> UnpackBayer12p(const PixelView& pixels) {
  const std::size_t count = static_cast<std::size_t>(pixels.width_px) * pixels.height_px;
  std::vector<std::uint16_t> samples(count);
  const std::uint8_t* in = pixels.bytes.data();
  std::size_t i = 0;
  for (; i + 1 < count; i += 2, in += 3) {
    samples[i] = static_cast<std::uint16_t>(in[0] | ((in[1] & 0x0f) << 8));
    samples[i + 1] = static_cast<std::uint16_t>((in[1] >> 4) | (in[2] << 4));
  }
  if (i < count) samples[i] = static_cast<std::uint16_t>(in[0] | ((in[1] & 0x0f) << 8));
  return samples;
}

// BayerRG12 keeps 12 bits in 16: a larger count is a frame of another depth, mislabelled.
void CheckTwelveBits(const PixelView& pixels) {
  const std::uint8_t* in = pixels.bytes.data();
  const std::size_t count = pixels.bytes.size() / 2;
  std::uint8_t high = 0;
  for (std::size_t i = 0; i < count; ++i) high |= in[2 * i + 1];
  if ((high & 0xf0) == 0) return;
  for (std::size_t i = 0; i < count; ++i) {
    if ((in[2 * i + 1] & 0xf0) != 0) {
      const std::size_t u = i % static_cast<std::size_t>(pixels.width_px);
      const std::size_t v = i / static_cast<std::size_t>(pixels.width_px);
      throw InvalidInputError("raw frame BayerRG12 has the count " + std::to_string(Load16(in + 2 * i)) +
                              " at photosite (" + std::to_string(u) + ", " + std::to_string(v) +
                              "), above 4095; send 16-bit data as BayerRG16");
    }
  }
}

// The 16-bit samples of a BayerRG12 / BayerRG16 buffer as an image BinBayerRggb takes: read in
// place where they are aligned (the PFNC's little-endian is this host's), copied where not.
cv::Mat SixteenBitImage(const PixelView& pixels, std::vector<std::uint16_t>& copy) {
  static_assert(std::endian::native == std::endian::little, "PFNC samples are little-endian");
  const std::uint8_t* data = pixels.bytes.data();
  if (reinterpret_cast<std::uintptr_t>(data) % alignof(std::uint16_t) != 0) {
    copy.resize(pixels.bytes.size() / 2);
    std::memcpy(copy.data(), data, pixels.bytes.size());
    data = reinterpret_cast<const std::uint8_t*>(copy.data());
  }
  return cv::Mat(pixels.height_px, pixels.width_px, CV_16UC1, const_cast<std::uint8_t*>(data));
}

// RGB8, the GenICam camera's colour format: each row deinterleaved and scaled in one pass, by
// the PNG reader's row conversion (the same floats, vectorised). cv::split and three convertTo
// wrote and read a byte copy of each plane first: 2.8 ms of a Measure's CPU under load_bench.
ColourFrame SplitRgb8(const PixelView& pixels, double full_scale) {
  ColourFrame frame;
  frame.encoding = FrameEncoding::kRgb8;
  frame.full_scale = full_scale;
  frame.red.create(pixels.height_px, pixels.width_px);
  frame.green.create(pixels.height_px, pixels.width_px);
  frame.blue.create(pixels.height_px, pixels.width_px);
  const float scale = static_cast<float>(1.0 / full_scale);
  const std::size_t row_bytes = static_cast<std::size_t>(pixels.width_px) * 3;
  for (int v = 0; v < pixels.height_px; ++v) {
    ConvertRgb8Row(pixels.bytes.data() + static_cast<std::size_t>(v) * row_bytes, pixels.width_px, scale,
                   frame.red.ptr<float>(v), frame.green.ptr<float>(v), frame.blue.ptr<float>(v));
  }
  return frame;
}

// RGB16 little-endian, read sample by sample (a request's bytes need not be 2-byte aligned).
ColourFrame SplitRgb16(const PixelView& pixels, double full_scale) {
  ColourFrame frame;
  frame.encoding = FrameEncoding::kRgb16;
  frame.full_scale = full_scale;
  frame.red.create(pixels.height_px, pixels.width_px);
  frame.green.create(pixels.height_px, pixels.width_px);
  frame.blue.create(pixels.height_px, pixels.width_px);
  const float scale = static_cast<float>(1.0 / full_scale);
  const std::size_t row_bytes = static_cast<std::size_t>(pixels.width_px) * 3 * 2;
  for (int v = 0; v < pixels.height_px; ++v) {
    const std::uint8_t* in = pixels.bytes.data() + v * row_bytes;
    float* red = frame.red.ptr<float>(v);
    float* green = frame.green.ptr<float>(v);
    float* blue = frame.blue.ptr<float>(v);
    for (int u = 0; u < pixels.width_px; ++u, in += 6) {
      red[u] = scale * Load16(in);
      green[u] = scale * Load16(in + 2);
      blue[u] = scale * Load16(in + 4);
    }
  }
  return frame;
}

}  // namespace

const char* PixelFormatName(PixelFormat format) {
  switch (format) {
    case PixelFormat::kBayerRg8: return "BayerRG8";
    case PixelFormat::kBayerRg12: return "BayerRG12";
    case PixelFormat::kBayerRg12Packed: return "BayerRG12p";
    case PixelFormat::kBayerRg16: return "BayerRG16";
    case PixelFormat::kRgb8: return "RGB8";
    case PixelFormat::kRgb16: return "RGB16";
  }
  return "unknown";
}

std::string DescribePixels(const PixelView& pixels) {
  return std::string(PixelFormatName(pixels.format)) + " " + std::to_string(pixels.width_px) + " x " +
         std::to_string(pixels.height_px);
}

std::optional<PixelFormat> ParsePixelFormat(std::string_view name) {
  for (const PixelFormat format : kFormats) {
    if (name == PixelFormatName(format)) return format;
  }
  // GigE Vision's older name of the same RGB8 layout.
  if (name == "RGB8Packed") return PixelFormat::kRgb8;
  return std::nullopt;
}

std::optional<PixelFormat> PixelFormatFromCode(std::uint32_t pfnc_code) {
  for (const PixelFormat format : kFormats) {
    if (pfnc_code == static_cast<std::uint32_t>(format)) return format;
  }
  return std::nullopt;
}

std::string PixelFormatList() {
  std::string list;
  for (const PixelFormat format : kFormats)
    list += (list.empty() ? "" : ", ") + std::string(PixelFormatName(format));
  return list;
}

bool IsBayer(PixelFormat format) { return format != PixelFormat::kRgb8 && format != PixelFormat::kRgb16; }

double PixelFullScale(PixelFormat format) {
  switch (format) {
    case PixelFormat::kBayerRg8:
    case PixelFormat::kRgb8: return 255.0;
    case PixelFormat::kBayerRg12:
    case PixelFormat::kBayerRg12Packed: return 4095.0;
    case PixelFormat::kBayerRg16:
    case PixelFormat::kRgb16: return 65535.0;
  }
  return 255.0;
}

std::uint64_t PixelBytes(PixelFormat format, std::int64_t width_px, std::int64_t height_px) {
  if (width_px <= 0 || height_px <= 0) return 0;
  const auto count = static_cast<std::uint64_t>(width_px) * static_cast<std::uint64_t>(height_px);
  switch (format) {
    case PixelFormat::kBayerRg8: return count;
    case PixelFormat::kBayerRg12:
    case PixelFormat::kBayerRg16: return 2 * count;
    case PixelFormat::kBayerRg12Packed: return (3 * count + 1) / 2;
    case PixelFormat::kRgb8: return 3 * count;
    case PixelFormat::kRgb16: return 6 * count;
  }
  return 0;
}

ColourFrame FrameFromPixels(const PixelView& pixels, const FrameFormat& format) {
  CheckPixels(pixels, format);
  const double full_scale = PixelFullScale(pixels.format);
  const int w = pixels.width_px;
  const int h = pixels.height_px;
  std::vector<std::uint16_t> copy;
  switch (pixels.format) {
    case PixelFormat::kBayerRg8: {
      cv::Mat raw16;
      cv::Mat(h, w, CV_8UC1, const_cast<std::uint8_t*>(pixels.bytes.data())).convertTo(raw16, CV_16U);
      return BinBayerRggb(raw16, full_scale);
    }
    case PixelFormat::kBayerRg12:
      CheckTwelveBits(pixels);
      return BinBayerRggb(SixteenBitImage(pixels, copy), full_scale);
    case PixelFormat::kBayerRg16: return BinBayerRggb(SixteenBitImage(pixels, copy), full_scale);
    case PixelFormat::kBayerRg12Packed: {
      copy = UnpackBayer12p(pixels);
      return BinBayerRggb(cv::Mat(h, w, CV_16UC1, copy.data()), full_scale);
    }
    case PixelFormat::kRgb8: return SplitRgb8(pixels, full_scale);
    case PixelFormat::kRgb16: return SplitRgb16(pixels, full_scale);
  }
  throw InvalidInputError("raw frame pixel format is unknown; expected one of " + PixelFormatList());
}

cv::Mat PixelsToImage(const PixelView& pixels) {
  if (pixels.bytes.size() != PixelBytes(pixels.format, pixels.width_px, pixels.height_px)) {
    throw InvalidInputError("raw frame " + DescribePixels(pixels) + " must hold " +
                            std::to_string(PixelBytes(pixels.format, pixels.width_px, pixels.height_px)) +
                            " bytes; got " + std::to_string(pixels.bytes.size()));
  }
  const int w = pixels.width_px;
  const int h = pixels.height_px;
  const std::uint8_t* in = pixels.bytes.data();
  switch (pixels.format) {
    case PixelFormat::kRgb8: {
      cv::Mat bgr;
      cv::cvtColor(cv::Mat(h, w, CV_8UC3, const_cast<std::uint8_t*>(in)), bgr, cv::COLOR_RGB2BGR);
      return bgr;
    }
    case PixelFormat::kRgb16: {
      cv::Mat3w bgr(h, w);
      for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u, in += 6)
          bgr(v, u) = cv::Vec3w(Load16(in + 4), Load16(in + 2), Load16(in));
      }
      return bgr;
    }
    case PixelFormat::kBayerRg8: {
      cv::Mat1w raw(h, w);
      for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u) raw(v, u) = static_cast<std::uint16_t>(257 * *in++);
      }
      return raw;
    }
    case PixelFormat::kBayerRg12:
    case PixelFormat::kBayerRg16: {
      cv::Mat1w raw(h, w);
      for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u, in += 2) raw(v, u) = Load16(in);
      }
      return raw;
    }
    case PixelFormat::kBayerRg12Packed: {
      const std::vector<std::uint16_t> samples = UnpackBayer12p(pixels);
      return cv::Mat1w(h, w, const_cast<std::uint16_t*>(samples.data())).clone();
    }
  }
  throw InvalidInputError("raw frame pixel format is unknown");
}

PixelFrame PixelsFromImage(const cv::Mat& image) {
  PixelFrame frame;
  frame.width_px = image.cols;
  frame.height_px = image.rows;
  if (image.type() == CV_8UC3) {
    frame.format = PixelFormat::kRgb8;
    cv::Mat rgb(image.rows, image.cols, CV_8UC3);
    cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
    frame.bytes.assign(rgb.datastart, rgb.dataend);
    return frame;
  }
  if (image.type() == CV_16UC3 || image.type() == CV_16UC1) {
    double max_count = 0.0;
    cv::minMaxLoc(image.reshape(1), nullptr, &max_count);
    frame.format = image.channels() == 3 ? PixelFormat::kRgb16
                   : max_count <= 4095.0 ? PixelFormat::kBayerRg12
                                         : PixelFormat::kBayerRg16;
    cv::Mat ordered;  // a new buffer: converting in place would change the caller's image
    if (image.channels() == 3) {
      cv::cvtColor(image, ordered, cv::COLOR_BGR2RGB);
    } else {
      ordered = image;
    }
    frame.bytes.reserve(PixelBytes(frame.format, image.cols, image.rows));
    for (int v = 0; v < ordered.rows; ++v) {
      const auto* row = ordered.ptr<std::uint16_t>(v);
      for (int i = 0; i < ordered.cols * ordered.channels(); ++i) {
        frame.bytes.push_back(static_cast<std::uint8_t>(row[i] & 0xff));
        frame.bytes.push_back(static_cast<std::uint8_t>(row[i] >> 8));
      }
    }
    return frame;
  }
  throw InvalidInputError("cannot take a " + std::to_string(image.cols) + " x " + std::to_string(image.rows) +
                          " image of OpenCV type " + std::to_string(image.type()) +
                          " as pixels; expected 8/16-bit BGR or a 16-bit raw Bayer frame");
}

}  // namespace rivet::core
