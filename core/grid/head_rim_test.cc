// The head's circle from its rim (core/grid/head_rim.h) on drawn frames: a head disc and skin
// carrying a lattice of dark pattern features, a dark countersink ring between them, optical
// blur; the crossings' circle it starts from off by several pixels, as on a half-hidden head.
#include "core/grid/head_rim.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "core/grid/grid.h"

namespace rivet::core {
namespace {

constexpr double kCentreU = 400.3, kCentreV = 410.7, kRadius = 250.0;

struct Drawing {
  double ring_width_px = 10.0;
  double ring_level = 0.1;
  double head_level = 0.8;
  double skin_level = 0.7;
  double pattern_offset_px = 0.0;  // the pattern moves with height; the outline does not
};

// One channel: a lattice of dark 12 x 7 px features every 19 px, the ring, blur of about 1 px.
cv::Mat1f Draw(const Drawing& d) {
  cv::Mat1f image(820, 820);
  for (int v = 0; v < image.rows; ++v) {
    for (int u = 0; u < image.cols; ++u) {
      const double x = u + 0.5, y = v + 0.5;
      const double r = std::hypot(x - kCentreU, y - kCentreV);
      const bool on_head = r < kRadius;
      const double shift = on_head ? d.pattern_offset_px : 0.0;
      const double pu = std::fmod(x + shift + 1000.0, 19.0), pv = std::fmod(y + 1000.0, 19.0);
      double level = on_head ? d.head_level : d.skin_level;
      if (pu < 12.0 && pv < 7.0) level = 0.05;
      if (r >= kRadius && r < kRadius + d.ring_width_px) level = d.ring_level;
      image(v, u) = static_cast<float>(level);
    }
  }
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.0);
  return image;
}

HeadCircle StartingCircle() {
  HeadCircle head;
  head.found = true;
  head.centre_u_px = kCentreU + 6.0;
  head.centre_v_px = kCentreV - 5.0;
  head.radius_px = kRadius - 4.0;
  return head;
}

// Darkens the half of the head and its ring from `start_deg` over 180 deg.
void HideHalf(cv::Mat1f& image, double start_deg) {
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u) {
      const double du = u + 0.5 - kCentreU, dv = v + 0.5 - kCentreV;
      if (std::hypot(du, dv) > kRadius + 12.0) continue;
      double angle = std::atan2(dv, du) * 180.0 / std::numbers::pi - start_deg;
      angle -= 360.0 * std::floor(angle / 360.0);
      if (angle < 180.0) image(v, u) = 0.0f;
    }
}

TEST(HeadRim, FindsTheRimFromACircleSeveralPixelsOff) {
  const cv::Mat1f red = Draw({}), blue = Draw({.pattern_offset_px = 7.0});
  HeadCircle head = StartingCircle();
  RefineHeadCircleFromRim({{&red, 0.0}, {&blue, 0.0}}, 19.0, RimOptions{}, head);
  ASSERT_TRUE(head.from_rim);
  EXPECT_NEAR(head.centre_u_px, kCentreU, 0.15);
  EXPECT_NEAR(head.centre_v_px, kCentreV, 0.15);
  EXPECT_NEAR(head.radius_px, kRadius, 0.3);
  EXPECT_GT(head.rim_edge_count, 60);
  EXPECT_LT(head.centre_covariance_px2.trace(), 0.01);
}

TEST(HeadRim, HalfAHiddenHeadKeepsItsCentre) {
  for (const double start_deg : {45.0, 135.0, 225.0, 315.0}) {
    cv::Mat1f red = Draw({}), blue = Draw({.pattern_offset_px = 7.0});
    HideHalf(red, start_deg);
    HideHalf(blue, start_deg);
    HeadCircle head = StartingCircle();
    RefineHeadCircleFromRim({{&red, 0.0}, {&blue, 0.0}}, 19.0, RimOptions{}, head);
    ASSERT_TRUE(head.from_rim) << start_deg;
    EXPECT_NEAR(head.centre_u_px, kCentreU, 0.3) << start_deg;
    EXPECT_NEAR(head.centre_v_px, kCentreV, 0.3) << start_deg;
    EXPECT_NEAR(head.radius_px, kRadius, 0.4) << start_deg;
  }
}

// A sunk head's shadows lie inside the rim, on opposite sides for the two projectors: each
// channel alone would put the rim at the shadow's edge there; their maximum does not.
TEST(HeadRim, EachProjectorsShadowInsideTheRimIsIgnored) {
  cv::Mat1f red = Draw({}), blue = Draw({.pattern_offset_px = 7.0});
  for (int v = 0; v < red.rows; ++v)
    for (int u = 0; u < red.cols; ++u) {
      const double du = u + 0.5 - kCentreU, dv = v + 0.5 - kCentreV, r = std::hypot(du, dv);
      if (r > kRadius || r < kRadius - 15.0) continue;
      if (du > 0.0) red(v, u) = 0.05f;  // red's shadow on the +u side, blue's on the -u side
      if (du < 0.0) blue(v, u) = 0.05f;
    }
  HeadCircle head = StartingCircle();
  RefineHeadCircleFromRim({{&red, 0.0}, {&blue, 0.0}}, 19.0, RimOptions{}, head);
  ASSERT_TRUE(head.from_rim);
  EXPECT_NEAR(head.centre_u_px, kCentreU, 0.3);
  EXPECT_NEAR(head.centre_v_px, kCentreV, 0.3);
  EXPECT_NEAR(head.radius_px, kRadius, 0.5);
}

// A ring filled by paint or sealant is not seen: the crossings' circle stays, and says so.
TEST(HeadRim, WithoutAVisibleRingTheCrossingsCircleStays) {
  const cv::Mat1f red = Draw({.ring_level = 0.75}),
                  blue = Draw({.ring_level = 0.75, .pattern_offset_px = 7.0});
  HeadCircle head = StartingCircle();
  const HeadCircle before = head;
  RefineHeadCircleFromRim({{&red, 0.0}, {&blue, 0.0}}, 19.0, RimOptions{}, head);
  EXPECT_FALSE(head.from_rim);
  EXPECT_EQ(head.centre_u_px, before.centre_u_px);
  EXPECT_EQ(head.centre_v_px, before.centre_v_px);
  EXPECT_EQ(head.radius_px, before.radius_px);
}

// A ray reads only its own window: cutting the image through the ring on two sides leaves every
// other ray's edge as it was, bit for bit (the rays inside take the unchecked samples, those
// across the cut the checked ones, which leave out what lies off the image).
TEST(HeadRim, ARaysEdgeDependsOnItsWindowAlone) {
  const cv::Mat1f red = Draw({}), blue = Draw({.pattern_offset_px = 7.0});
  const cv::Rect cut(0, 0, 655, 640);  // the window reaches 260 px out, the ring 250 to 260
  // Copies, not views: a read beyond the cut is one beyond the buffer (AddressSanitizer sees it).
  const cv::Mat1f red_cut = red(cut).clone(), blue_cut = blue(cut).clone();
  const RimOptions options;
  const auto edges = [&](const cv::Mat1f& r, const cv::Mat1f& b) {
    return FindRimEdges({{&r, 0.25}, {&b, -0.25}}, kCentreU, kCentreV, kRadius, 10.0, options);
  };
  const std::vector<RimEdge> whole = edges(red, blue), cut_edges = edges(red_cut, blue_cut);
  ASSERT_EQ(whole.size(), static_cast<std::size_t>(options.rays));
  // The window's farthest sample: its last radius and the arc's half length, a pixel of margin.
  const double reach_px = kRadius + 10.0 + options.arc_half_length_px + 2.0;
  int untouched = 0, kept_across = 0;
  for (const RimEdge& e : whole) {
    const bool inside = kCentreU + reach_px * std::cos(e.angle_rad) < cut.width &&
                        kCentreV + reach_px * std::sin(e.angle_rad) < cut.height;
    const auto same = std::find_if(cut_edges.begin(), cut_edges.end(),
                                   [&](const RimEdge& c) { return c.angle_rad == e.angle_rad; });
    if (inside) {
      ++untouched;
      ASSERT_NE(same, cut_edges.end()) << e.angle_rad;
      EXPECT_EQ(same->radius_px, e.radius_px) << e.angle_rad;
    } else if (same != cut_edges.end()) {
      ++kept_across;
      EXPECT_NEAR(same->radius_px, e.radius_px, 0.5) << e.angle_rad;
    }
  }
  EXPECT_GE(untouched, 40);
  EXPECT_LT(untouched, options.rays);
  EXPECT_GT(kept_across, 0);
}

TEST(HeadRim, OptionsAreChecked) {
  EXPECT_EQ(RimOptions{}.Check(), "");
  RimOptions options;
  options.arc_percentile = 0.4;
  EXPECT_NE(options.Check().find("percentile"), std::string::npos);
  options = {};
  options.rays = 3;
  EXPECT_NE(options.Check().find("rays"), std::string::npos);
  GridOptions grid;
  grid.rim.min_sectors = 13;
  EXPECT_NE(grid.Check().find("sectors"), std::string::npos);
}

}  // namespace
}  // namespace rivet::core
