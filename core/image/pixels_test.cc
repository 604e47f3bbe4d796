#include "core/image/pixels.h"

#include <gtest/gtest.h>

#include <array>
#include <random>
#include <span>

#include "core/image/pixel_archive.h"
#include "core/util/error.h"
#include "core/util/sha256.h"

namespace rivet::core {
namespace {

const FrameFormat kSmall{.colour_width_px = 128, .colour_height_px = 96};

// Random counts below `limit` in an image of `type` (BGR or one raw channel).
cv::Mat RandomImage(int rows, int cols, int type, int limit, unsigned seed = 7) {
  cv::Mat image(rows, cols, type);
  std::mt19937 random(seed);
  std::uniform_int_distribution<int> count(0, limit - 1);
  if (image.depth() == CV_8U) {
    for (std::size_t i = 0; i < image.total() * image.channels(); ++i)
      image.data[i] = static_cast<uchar>(count(random));
  } else {
    auto* data = reinterpret_cast<std::uint16_t*>(image.data);
    for (std::size_t i = 0; i < image.total() * image.channels(); ++i)
      data[i] = static_cast<std::uint16_t>(count(random));
  }
  return image;
}

void ExpectSameFrame(const ColourFrame& a, const ColourFrame& b) {
  ASSERT_EQ(a.width_px(), b.width_px());
  ASSERT_EQ(a.height_px(), b.height_px());
  EXPECT_EQ(cv::norm(a.red, b.red, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.green, b.green, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.blue, b.blue, cv::NORM_INF), 0.0);
  EXPECT_EQ(a.full_scale, b.full_scale);
}

std::string MessageOf(const PixelView& pixels, const FrameFormat& format = kSmall) {
  try {
    FrameFromPixels(pixels, format);
  } catch (const InvalidInputError& error) {
    return error.what();
  }
  ADD_FAILURE() << "accepted " << PixelFormatName(pixels.format) << " " << pixels.width_px << " x "
                << pixels.height_px;
  return {};
}

// The same frame, as pixels and as the PNG a client sends today, gives the same colour frame.
TEST(FrameFromPixels, EqualsThePngPathForEveryPngFormat) {
  const int w = kSmall.colour_width_px, h = kSmall.colour_height_px;
  for (const cv::Mat& image :
       {RandomImage(h, w, CV_8UC3, 256), RandomImage(h, w, CV_16UC3, 65536),
        RandomImage(2 * h, 2 * w, CV_16UC1, 4096), RandomImage(2 * h, 2 * w, CV_16UC1, 65536)}) {
    const PixelFrame pixels = PixelsFromImage(image);
    SCOPED_TRACE(PixelFormatName(pixels.format));
    ExpectSameFrame(FrameFromPixels(pixels.view(), kSmall), DecodeFrame(EncodePng(image), kSmall));
  }
  EXPECT_EQ(PixelsFromImage(RandomImage(2 * h, 2 * w, CV_16UC1, 4096)).format, PixelFormat::kBayerRg12);
  EXPECT_EQ(PixelsFromImage(RandomImage(2 * h, 2 * w, CV_16UC1, 65536)).format, PixelFormat::kBayerRg16);
}

// The planes are OpenCV's own conversion of each sample (convertTo with 1 / 255), bit for bit,
// for every 8-bit count: the raw path and libpng's decoder share the row conversion, so only an
// outside reference can catch a change of rounding there.
TEST(FrameFromPixels, Rgb8PlanesAreOpenCvsConversionOfEveryCount) {
  const int w = kSmall.colour_width_px, h = kSmall.colour_height_px;
  cv::Mat rgb(h, w, CV_8UC3);
  for (std::size_t i = 0; i < rgb.total() * 3; ++i) rgb.data[i] = static_cast<uchar>((i * 7 + i / 3) % 256);
  const ColourFrame frame = FrameFromPixels(
      {PixelFormat::kRgb8, w, h, std::span<const std::uint8_t>(rgb.data, rgb.total() * 3)}, kSmall);
  std::array<cv::Mat, 3> planes;
  cv::split(rgb, planes.data());
  for (int c = 0; c < 3; ++c) {
    cv::Mat1f expected;
    planes[static_cast<std::size_t>(c)].convertTo(expected, CV_32F, 1.0 / 255.0);
    const cv::Mat1f& got = c == 0 ? frame.red : c == 1 ? frame.green : frame.blue;
    EXPECT_EQ(cv::norm(got, expected, cv::NORM_INF), 0.0) << "plane " << c;
  }
}

TEST(FrameFromPixels, RgbOrderIsRedGreenBlue) {
  const std::vector<std::uint8_t> one_pixel_rgb = {200, 100, 50};
  std::vector<std::uint8_t> bytes;
  for (int i = 0; i < kSmall.colour_width_px * kSmall.colour_height_px; ++i) {
    bytes.insert(bytes.end(), one_pixel_rgb.begin(), one_pixel_rgb.end());
  }
  const ColourFrame frame =
      FrameFromPixels({PixelFormat::kRgb8, kSmall.colour_width_px, kSmall.colour_height_px, bytes}, kSmall);
  EXPECT_FLOAT_EQ(frame.red(4, 9), 200.0f / 255.0f);
  EXPECT_FLOAT_EQ(frame.green(4, 9), 100.0f / 255.0f);
  EXPECT_FLOAT_EQ(frame.blue(4, 9), 50.0f / 255.0f);
}

TEST(FrameFromPixels, Bayer8IsBinnedWithItsOwnFullScale) {
  const int w = 2 * kSmall.colour_width_px, h = 2 * kSmall.colour_height_px;
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(w) * h);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      bytes[v * w + u] = v % 2 == 0 ? (u % 2 == 0 ? 240 : 100) : (u % 2 == 0 ? 60 : 20);  // R G / G B
    }
  }
  const ColourFrame frame = FrameFromPixels({PixelFormat::kBayerRg8, w, h, bytes}, kSmall);
  EXPECT_DOUBLE_EQ(frame.full_scale, 255.0);
  EXPECT_FLOAT_EQ(frame.red(3, 5), 240.0f / 255.0f);
  EXPECT_FLOAT_EQ(frame.green(3, 5), 80.0f / 255.0f);
  EXPECT_FLOAT_EQ(frame.blue(3, 5), 20.0f / 255.0f);
}

TEST(FrameFromPixels, Bayer12PackedEqualsUnpacked) {
  const cv::Mat raw = RandomImage(2 * kSmall.colour_height_px, 2 * kSmall.colour_width_px, CV_16UC1, 4096);
  const PixelFrame unpacked = PixelsFromImage(raw);
  ASSERT_EQ(unpacked.format, PixelFormat::kBayerRg12);
  PixelFrame packed{PixelFormat::kBayerRg12Packed, unpacked.width_px, unpacked.height_px, {}};
  const auto* counts = reinterpret_cast<const std::uint16_t*>(raw.data);
  for (std::size_t i = 0; i < raw.total(); i += 2) {
    const std::uint16_t a = counts[i], b = counts[i + 1];
    packed.bytes.push_back(static_cast<std::uint8_t>(a & 0xff));
    packed.bytes.push_back(static_cast<std::uint8_t>((a >> 8) | ((b & 0x0f) << 4)));
    packed.bytes.push_back(static_cast<std::uint8_t>(b >> 4));
  }
  ExpectSameFrame(FrameFromPixels(packed.view(), kSmall), FrameFromPixels(unpacked.view(), kSmall));
  const cv::Mat back = PixelsToImage(packed.view());
  EXPECT_EQ(cv::norm(back, raw, cv::NORM_INF), 0.0);
}

TEST(FrameFromPixels, RefusesDimensionsOtherThanTheCalibrationsWithWhatItExpects) {
  std::vector<std::uint8_t> bytes(PixelBytes(PixelFormat::kRgb8, 100, 96));
  std::string message = MessageOf({PixelFormat::kRgb8, 100, 96, bytes});
  EXPECT_NE(message.find("RGB8 100 x 96"), std::string::npos) << message;
  EXPECT_NE(message.find("RGB frames of 128 x 96 pixels"), std::string::npos) << message;
  // A Bayer frame of the colour frame's size is half the photosites it needs.
  bytes.assign(PixelBytes(PixelFormat::kBayerRg16, 128, 96), 0);
  message = MessageOf({PixelFormat::kBayerRg16, 128, 96, bytes});
  EXPECT_NE(message.find("Bayer frames of 256 x 192 photosites"), std::string::npos) << message;
  message = MessageOf({PixelFormat::kRgb8, 0, 0, {}});
  EXPECT_NE(message.find("RGB8 0 x 0"), std::string::npos) << message;
}

TEST(FrameFromPixels, RefusesAByteCountOtherThanTheFormatsExactSize) {
  for (const PixelFormat format :
       {PixelFormat::kBayerRg8, PixelFormat::kBayerRg12, PixelFormat::kBayerRg12Packed,
        PixelFormat::kBayerRg16, PixelFormat::kRgb8, PixelFormat::kRgb16}) {
    const int w = IsBayer(format) ? 256 : 128, h = IsBayer(format) ? 192 : 96;
    const std::uint64_t exact = PixelBytes(format, w, h);
    for (const std::uint64_t size : {exact - 1, exact + 1, std::uint64_t{0}}) {
      const std::vector<std::uint8_t> bytes(size);
      const std::string message = MessageOf({format, w, h, bytes});
      EXPECT_NE(message.find("must hold " + std::to_string(exact) + " bytes"), std::string::npos) << message;
      EXPECT_NE(message.find("got " + std::to_string(size)), std::string::npos) << message;
    }
  }
  EXPECT_EQ(PixelBytes(PixelFormat::kBayerRg12Packed, 4096, 3000), 4096u * 3000u * 3u / 2u);
  EXPECT_EQ(PixelBytes(PixelFormat::kRgb16, 2048, 1500), 2048u * 1500u * 6u);
}

TEST(FrameFromPixels, RefusesTwelveBitFramesHoldingLargerCounts) {
  cv::Mat raw = RandomImage(192, 256, CV_16UC1, 4096);
  raw.at<std::uint16_t>(17, 33) = 4096;
  PixelFrame pixels = PixelsFromImage(raw);  // BayerRG16 now: relabel it as 12-bit
  pixels.format = PixelFormat::kBayerRg12;
  const std::string message = MessageOf(pixels.view());
  EXPECT_NE(message.find("4096 at photosite (33, 17)"), std::string::npos) << message;
  EXPECT_NE(message.find("BayerRG16"), std::string::npos) << message;
}

TEST(PixelFormat, NamesAndCodesAreGenicams) {
  EXPECT_EQ(ParsePixelFormat("BayerRG12p"), PixelFormat::kBayerRg12Packed);
  EXPECT_EQ(ParsePixelFormat("RGB8Packed"), PixelFormat::kRgb8);
  EXPECT_EQ(ParsePixelFormat("Mono8"), std::nullopt);
  EXPECT_EQ(PixelFormatFromCode(0x01100011u), PixelFormat::kBayerRg12);  // PFNC BayerRG12
  EXPECT_EQ(PixelFormatFromCode(0x01080001u), std::nullopt);             // Mono8
  EXPECT_EQ(PixelFormatList(), "BayerRG8, BayerRG12, BayerRG12p, BayerRG16, RGB8, RGB16");
}

TEST(PixelArchive, RoundTripsAndKeepsTheFramesIdentity) {
  const PixelFrame pixels = PixelsFromImage(RandomImage(96, 128, CV_16UC3, 65536));
  const std::vector<std::uint8_t> archived = EncodePixelArchive(pixels.view());
  EXPECT_TRUE(IsPixelArchive(archived));
  const PixelFrame back = DecodePixelArchive(archived);
  EXPECT_EQ(back.format, pixels.format);
  EXPECT_EQ(back.width_px, pixels.width_px);
  EXPECT_EQ(back.bytes, pixels.bytes);
  EXPECT_EQ(ArchivedFrameSha256Hex(archived), PixelSha256Hex(pixels.view()));
  ExpectSameFrame(DecodeArchivedFrame(archived, kSmall), FrameFromPixels(pixels.view(), kSmall));
  // The header is part of the identity: the same bytes read as another layout are another frame.
  PixelView relabelled = pixels.view();
  relabelled.format = PixelFormat::kBayerRg12;
  relabelled.width_px = 256;
  relabelled.height_px = 144;
  EXPECT_NE(PixelSha256Hex(relabelled), PixelSha256Hex(pixels.view()));
  // A PNG in the archive is identified by its bytes, as before.
  const std::vector<std::uint8_t> png = EncodePng(PixelsToImage(pixels.view()));
  EXPECT_FALSE(IsPixelArchive(png));
  EXPECT_EQ(ArchivedFrameSha256Hex(png), Sha256Hex(png));
  ExpectSameFrame(DecodeArchivedFrame(png, kSmall), FrameFromPixels(pixels.view(), kSmall));
}

TEST(PixelArchive, RefusesDamagedContainers) {
  const PixelFrame pixels = PixelsFromImage(RandomImage(96, 128, CV_8UC3, 256));
  const std::vector<std::uint8_t> archived = EncodePixelArchive(pixels.view());
  std::vector<std::uint8_t> truncated(archived.begin(), archived.end() - 10);
  EXPECT_THROW(DecodePixelArchive(truncated), InvalidInputError);
  std::vector<std::uint8_t> wrong_size = archived;
  wrong_size[12] ^= 1;  // width
  EXPECT_THROW(DecodePixelArchive(wrong_size), InvalidInputError);
  EXPECT_THROW(DecodePixelArchive(std::vector<std::uint8_t>(archived.begin(), archived.begin() + 12)),
               InvalidInputError);
}

}  // namespace
}  // namespace rivet::core
