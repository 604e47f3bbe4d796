// The points blob and the page token: byte layouts as documented, round trips, and refusal of
// what they did not write.
#include <gtest/gtest.h>

#include <stdexcept>

#include "storage/rows/page_token.h"
#include "storage/rows/point_codec.h"

namespace rivet::storage {
namespace {

TEST(PointCodec, LayoutIsLittleEndianFloat32AndAFlagsByte) {
  core::MeasuredPoint point;
  point.u_px = 1.0;              // float32 0x3f800000
  point.v_px = -2.0;             // 0xc0000000
  point.theoretical_u_px = 0.5;  // 0x3f000000
  point.theoretical_v_px = 3.0;  // 0x40400000
  point.height_um = 100.0;       // 0x42c80000
  point.on_rivet = true;         // bit 0
  point.rejected = true;         // bit 2
  point.projector = 1;           // bit 3
  const std::vector<std::uint8_t> expected = {0x00, 0x00, 0x80, 0x3f, 0x00, 0x00, 0x00,
                                              0xc0, 0x00, 0x00, 0x00, 0x3f, 0x00, 0x00,
                                              0x40, 0x40, 0x00, 0x00, 0xc8, 0x42, 0x0d};
  EXPECT_EQ(EncodePoints({point}), expected);
}

TEST(PointCodec, RoundTripKeepsFlagsAndFloatPrecision) {
  std::vector<core::MeasuredPoint> points;
  for (int i = 0; i < 16; ++i) {
    core::MeasuredPoint p;
    p.u_px = 1279.123456789 - i;
    p.v_px = 0.000123 * i;
    p.theoretical_u_px = 640.5 + i / 3.0;
    p.theoretical_v_px = 512.25 - i / 7.0;
    p.height_um = -299.987654 + 37.1 * i;
    p.on_rivet = (i & 1) != 0;
    p.out_of_tolerance = (i & 2) != 0;
    p.rejected = (i & 4) != 0;
    p.projector = (i & 8) != 0 ? 1 : 0;
    points.push_back(p);
  }
  const std::vector<std::uint8_t> blob = EncodePoints(points);
  ASSERT_EQ(blob.size(), points.size() * kPointRecordBytes);
  const std::vector<core::MeasuredPoint> decoded = DecodePoints(kPointEncoding, blob);
  ASSERT_EQ(decoded.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(decoded[i].u_px, static_cast<double>(static_cast<float>(points[i].u_px)));
    EXPECT_EQ(decoded[i].v_px, static_cast<double>(static_cast<float>(points[i].v_px)));
    EXPECT_EQ(decoded[i].theoretical_u_px,
              static_cast<double>(static_cast<float>(points[i].theoretical_u_px)));
    EXPECT_EQ(decoded[i].theoretical_v_px,
              static_cast<double>(static_cast<float>(points[i].theoretical_v_px)));
    EXPECT_EQ(decoded[i].height_um, static_cast<double>(static_cast<float>(points[i].height_um)));
    EXPECT_NEAR(decoded[i].u_px, points[i].u_px, 1e-4);
    EXPECT_NEAR(decoded[i].height_um, points[i].height_um, 1e-4);
    EXPECT_EQ(decoded[i].on_rivet, points[i].on_rivet);
    EXPECT_EQ(decoded[i].out_of_tolerance, points[i].out_of_tolerance);
    EXPECT_EQ(decoded[i].rejected, points[i].rejected);
    EXPECT_EQ(decoded[i].projector, points[i].projector);
  }
  EXPECT_TRUE(DecodePoints(kPointEncoding, {}).empty());
}

TEST(PointCodec, RefusesWhatItDidNotWrite) {
  core::MeasuredPoint green;
  green.projector = 2;
  EXPECT_THROW(EncodePoints({green}), std::invalid_argument);
  const std::vector<std::uint8_t> blob = EncodePoints({core::MeasuredPoint{}});
  EXPECT_THROW(DecodePoints(2, blob), std::runtime_error);
  EXPECT_THROW(DecodePoints(kPointEncoding, std::span(blob).first(20)), std::runtime_error);
  std::vector<std::uint8_t> unknown_flag = blob;
  unknown_flag[20] = 0x10;
  EXPECT_THROW(DecodePoints(kPointEncoding, unknown_flag), std::runtime_error);
}

TEST(PageToken, RoundTripsAnyKey) {
  for (const PageKey key : {PageKey{0, 1}, PageKey{1'765'432'100'123'456, 42}, PageKey{-5, INT64_MAX}}) {
    const PageKey decoded = DecodePageToken(EncodePageToken(key));
    EXPECT_EQ(decoded.created_at_us, key.created_at_us);
    EXPECT_EQ(decoded.measurement_id, key.measurement_id);
  }
}

TEST(PageToken, MalformedTokensAreInvalidArguments) {
  const std::string good = EncodePageToken({123, 7});
  std::string wrong_format = good;
  wrong_format[1] = '2';
  std::string upper = good;
  upper[20] = 'X';
  for (const std::string& token :
       {std::string("x"), good.substr(1), good + "0", wrong_format, upper, EncodePageToken({123, 0})}) {
    try {
      DecodePageToken(token);
      ADD_FAILURE() << "accepted '" << token << "'";
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("page token"), std::string::npos) << error.what();
    }
  }
}

}  // namespace
}  // namespace rivet::storage
