#include "core/image/frame.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/util/error.h"

namespace rivet::core {
namespace {

// A small format keeps the tests fast; the logic does not depend on the size.
const FrameFormat kSmall{.colour_width_px = 128, .colour_height_px = 96};

TEST(DecodeFrame, Rgb8KeepsChannelsApart) {
  cv::Mat bgr(kSmall.colour_height_px, kSmall.colour_width_px, CV_8UC3, cv::Scalar(10, 128, 255));
  const ColourFrame frame = DecodeFrame(EncodePng(bgr), kSmall);
  EXPECT_EQ(frame.encoding, FrameEncoding::kRgb8);
  EXPECT_EQ(frame.width_px(), 128);
  EXPECT_EQ(frame.height_px(), 96);
  EXPECT_FLOAT_EQ(frame.red(5, 7), 1.0f);
  EXPECT_NEAR(frame.green(5, 7), 128.0 / 255.0, 1e-6);
  EXPECT_NEAR(frame.blue(5, 7), 10.0 / 255.0, 1e-6);
}

TEST(DecodeFrame, Rgb16UsesSixteenBitScale) {
  cv::Mat bgr(kSmall.colour_height_px, kSmall.colour_width_px, CV_16UC3, cv::Scalar(0, 0, 32768));
  const ColourFrame frame = DecodeFrame(EncodePng(bgr), kSmall);
  EXPECT_EQ(frame.encoding, FrameEncoding::kRgb16);
  EXPECT_NEAR(frame.red(0, 0), 32768.0 / 65535.0, 1e-6);
}

TEST(DecodeFrame, BayerRawIsBinnedTwoByTwo) {
  cv::Mat raw(2 * kSmall.colour_height_px, 2 * kSmall.colour_width_px, CV_16UC1, cv::Scalar(0));
  for (int v = 0; v < raw.rows; v += 2) {
    for (int u = 0; u < raw.cols; u += 2) {
      raw.at<std::uint16_t>(v, u) = 4000;         // R
      raw.at<std::uint16_t>(v, u + 1) = 1000;     // G1
      raw.at<std::uint16_t>(v + 1, u) = 3000;     // G2
      raw.at<std::uint16_t>(v + 1, u + 1) = 500;  // B
    }
  }
  const ColourFrame frame = DecodeFrame(EncodePng(raw), kSmall);
  EXPECT_EQ(frame.encoding, FrameEncoding::kBayerRggb16);
  EXPECT_EQ(frame.width_px(), kSmall.colour_width_px);
  EXPECT_DOUBLE_EQ(frame.full_scale, 4095.0);
  EXPECT_NEAR(frame.red(3, 3), 4000.0 / 4095.0, 1e-6);
  EXPECT_NEAR(frame.green(3, 3), 2000.0 / 4095.0, 1e-6);
  EXPECT_NEAR(frame.blue(3, 3), 500.0 / 4095.0, 1e-6);
}

TEST(DecodeFrame, RefusesWrongSizeWithBothExpectedFormats) {
  cv::Mat bgr(50, 60, CV_8UC3, cv::Scalar(1, 2, 3));
  try {
    DecodeFrame(EncodePng(bgr), kSmall);
    FAIL() << "a 60 x 50 frame was accepted";
  } catch (const InvalidInputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("60 x 50 px"), std::string::npos) << message;
    EXPECT_NE(message.find("128 x 96 RGB PNG"), std::string::npos) << message;
    EXPECT_NE(message.find("256 x 192 single-channel 16-bit raw"), std::string::npos) << message;
  }
}

TEST(DecodeFrame, RefusesGreyEightBitAndRgba) {
  EXPECT_THROW(DecodeFrame(EncodePng(cv::Mat(96, 128, CV_8UC1, cv::Scalar(9))), kSmall), InvalidInputError);
  EXPECT_THROW(DecodeFrame(EncodePng(cv::Mat(96, 128, CV_8UC4, cv::Scalar(9))), kSmall), InvalidInputError);
  EXPECT_THROW(DecodeFrame(EncodePng(cv::Mat(192, 256, CV_8UC1, cv::Scalar(9))), kSmall), InvalidInputError);
}

TEST(DecodeFrame, RefusesNonPngAndTruncatedPng) {
  const std::string text = "this is not an image";
  EXPECT_THROW(DecodeFrame(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()),
                                                         text.size()),
                           kSmall),
               InvalidInputError);
  std::vector<std::uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", cv::Mat(96, 128, CV_8UC3, cv::Scalar(1, 2, 3)), jpeg));
  EXPECT_THROW(DecodeFrame(jpeg, kSmall), InvalidInputError);
  std::vector<std::uint8_t> png = EncodePng(cv::Mat(96, 128, CV_8UC3, cv::Scalar(1, 2, 3)));
  png.resize(png.size() / 2);
  EXPECT_THROW(DecodeFrame(png, kSmall), InvalidInputError);
  EXPECT_THROW(DecodeFrame(std::span<const std::uint8_t>(), kSmall), InvalidInputError);
}

}  // namespace
}  // namespace rivet::core
