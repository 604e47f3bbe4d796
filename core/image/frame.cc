#include "core/image/frame.h"

#include <opencv2/imgcodecs.hpp>

#include <array>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include "core/util/error.h"

namespace rivet::core {
namespace {

constexpr std::array<std::uint8_t, 8> kPngSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};

std::string DescribeImage(const cv::Mat& image) {
  std::ostringstream out;
  const int depth = image.depth();
  const char* depth_name = depth == CV_8U ? "8-bit" : depth == CV_16U ? "16-bit" : "non-integer";
  out << image.cols << " x " << image.rows << " px, " << image.channels() << " channel(s), " << depth_name;
  return out.str();
}

std::string ExpectedFormats(const FrameFormat& format) {
  std::ostringstream out;
  out << "expected a " << format.colour_width_px << " x " << format.colour_height_px
      << " RGB PNG (8 or 16 bit) or a " << 2 * format.colour_width_px << " x " << 2 * format.colour_height_px
      << " single-channel 16-bit raw Bayer RGGB PNG";
  return out.str();
}

cv::Mat1f ToUnitFloat(const cv::Mat& plane, double full_scale) {
  cv::Mat1f out;
  plane.convertTo(out, CV_32F, 1.0 / full_scale);
  return out;
}

}  // namespace

std::string FrameFormat::Check() const {
  if (colour_width_px < 64 || colour_height_px < 64) {
    return "frame format: colour frame must be at least 64 x 64 px";
  }
  return {};
}

const char* FrameEncodingName(FrameEncoding encoding) {
  switch (encoding) {
    case FrameEncoding::kRgb8: return "rgb8";
    case FrameEncoding::kRgb16: return "rgb16";
    case FrameEncoding::kBayerRggb16: return "bayer_rggb16";
  }
  return "unknown";
}

ColourFrame BinBayerRggb(const cv::Mat& raw16, double full_scale) {
  const int width = raw16.cols / 2;
  const int height = raw16.rows / 2;
  ColourFrame frame;
  frame.encoding = FrameEncoding::kBayerRggb16;
  frame.full_scale = full_scale;
  frame.red.create(height, width);
  frame.green.create(height, width);
  frame.blue.create(height, width);
  const float scale = static_cast<float>(1.0 / full_scale);
  for (int v = 0; v < height; ++v) {
    const auto* top = raw16.ptr<std::uint16_t>(2 * v);
    const auto* bottom = raw16.ptr<std::uint16_t>(2 * v + 1);
    float* red = frame.red.ptr<float>(v);
    float* green = frame.green.ptr<float>(v);
    float* blue = frame.blue.ptr<float>(v);
    for (int u = 0; u < width; ++u) {
      red[u] = scale * top[2 * u];
      green[u] = 0.5f * scale * (static_cast<float>(top[2 * u + 1]) + bottom[2 * u]);
      blue[u] = scale * bottom[2 * u + 1];
    }
  }
  return frame;
}

ColourFrame FrameFromImage(const cv::Mat& image, const FrameFormat& format) {
  if (const std::string problem = format.Check(); !problem.empty()) {
    throw InvalidInputError(problem);
  }
  if (image.empty()) {
    throw InvalidInputError("frame is empty; " + ExpectedFormats(format));
  }
  const bool colour_size = image.cols == format.colour_width_px && image.rows == format.colour_height_px;
  const bool raw_size = image.cols == 2 * format.colour_width_px && image.rows == 2 * format.colour_height_px;
  if (image.channels() == 3 && colour_size && (image.depth() == CV_8U || image.depth() == CV_16U)) {
    std::vector<cv::Mat> bgr;
    cv::split(image, bgr);
    const double full_scale = image.depth() == CV_8U ? 255.0 : 65535.0;
    ColourFrame frame;
    frame.encoding = image.depth() == CV_8U ? FrameEncoding::kRgb8 : FrameEncoding::kRgb16;
    frame.full_scale = full_scale;
    frame.blue = ToUnitFloat(bgr[0], full_scale);
    frame.green = ToUnitFloat(bgr[1], full_scale);
    frame.red = ToUnitFloat(bgr[2], full_scale);
    return frame;
  }
  if (image.channels() == 1 && raw_size && image.depth() == CV_16U) {
    double max_count = 0.0;
    cv::minMaxLoc(image, nullptr, &max_count);
    // The sensor is 12-bit; a raw file whose counts exceed 4095 was scaled to 16 bits.
    const double full_scale = max_count <= 4095.0 ? 4095.0 : 65535.0;
    return BinBayerRggb(image, full_scale);
  }
  throw InvalidInputError("frame is " + DescribeImage(image) + "; " + ExpectedFormats(format));
}

ColourFrame DecodeFrame(std::span<const std::uint8_t> png_bytes, const FrameFormat& format) {
  if (png_bytes.size() < kPngSignature.size() ||
      !std::equal(kPngSignature.begin(), kPngSignature.end(), png_bytes.begin())) {
    throw InvalidInputError("frame is not a PNG file (" + std::to_string(png_bytes.size()) +
                            " bytes, no PNG signature); " + ExpectedFormats(format));
  }
  const cv::Mat encoded(1, static_cast<int>(png_bytes.size()), CV_8U,
                        const_cast<std::uint8_t*>(png_bytes.data()));
  const cv::Mat image = cv::imdecode(encoded, cv::IMREAD_UNCHANGED);
  if (image.empty()) {
    throw InvalidInputError("frame is a truncated or corrupt PNG (" + std::to_string(png_bytes.size()) +
                            " bytes could not be decoded)");
  }
  return FrameFromImage(image, format);
}

std::vector<std::uint8_t> EncodePng(const cv::Mat& image) {
  std::vector<std::uint8_t> bytes;
  if (image.empty() || !cv::imencode(".png", image, bytes)) {
    throw std::runtime_error("cannot encode a " + DescribeImage(image) + " image as PNG");
  }
  return bytes;
}

std::vector<std::uint8_t> ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InvalidInputError("cannot open file '" + path + "' for reading");
  }
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    throw InvalidInputError("error while reading file '" + path + "'");
  }
  return bytes;
}

}  // namespace rivet::core
