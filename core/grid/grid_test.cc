// The grid stage on synthetic crossings: a flat-plate lattice with a head region shifted along
// the azimuth, a dark countersink ring and dark marks, so that every expected link, class and
// candidate is known exactly, independently of the renderer and the detector.
#include "core/grid/grid.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <functional>
#include <numbers>

#include "core/grid/skin_reference.h"

namespace rivet::core {
namespace {

constexpr int kWidth = 800, kHeight = 600;
constexpr double kRingRadiusPx = 150.0;
constexpr double kHeadShiftPx = 10.0;  // along the azimuth

ProjectorCalibration RedLikeProjector() {
  ProjectorCalibration p;
  p.name = "red";
  p.channel = 0;
  p.phi_deg.value = 0.0;
  p.theta_deg.value = 45.0;
  p.lattice_a_px = {27.172, 0.0};
  p.lattice_b_px = {0.0, 19.214};
  p.origin_px = {5.0, 4.0};
  p.threshold = 0.5;
  return p;
}

struct SyntheticGrid {
  cv::Mat1f channel = cv::Mat1f(kHeight, kWidth, 1.0f);
  std::vector<Crossing> crossings;
  std::vector<bool> on_head;
};

double DistanceFromCentre(double u, double v) { return std::hypot(u - 0.5 * kWidth, v - 0.5 * kHeight); }

// `skin_px(u, v)`: the skin's displacement along the azimuth at a node.
SyntheticGrid MakeGrid(const ProjectorCalibration& p, const std::function<double(double, double)>& skin_px) {
  SyntheticGrid g;
  cv::circle(g.channel, cv::Point(kWidth / 2, kHeight / 2), static_cast<int>(kRingRadiusPx), cv::Scalar(0.0),
             6);
  const double phase = BayerPhasePx(p.channel);
  for (int i = -2; i * p.lattice_a_px[0] < kWidth + 60; ++i) {
    for (int j = -2; j * p.lattice_b_px[1] < kHeight + 60; ++j) {
      const double u0 = p.origin_px[0] - phase + i * p.lattice_a_px[0];
      const double v0 = p.origin_px[1] - phase + j * p.lattice_b_px[1];
      const double r = DistanceFromCentre(u0, v0);
      if (std::abs(r - kRingRadiusPx) < 10.0) continue;  // hidden by the ring
      const bool head = r < kRingRadiusPx;
      const double u = u0 + (head ? kHeadShiftPx : skin_px(u0, v0));
      if (u < 2 || u > kWidth - 2 || v0 < 2 || v0 > kHeight - 2) continue;
      g.crossings.push_back({u, v0, 1.0});
      g.on_head.push_back(head);
    }
  }
  return g;
}

bool HasCandidateNear(const GridPoint& point, double value_px, double tolerance_px) {
  for (double c : point.candidates_px)
    if (std::abs(c - value_px) < tolerance_px) return true;
  return false;
}

TEST(Grid, SeparatesHeadFromSkinAndFindsTheRim) {
  const ProjectorCalibration p = RedLikeProjector();
  const SyntheticGrid g = MakeGrid(p, [](double, double) { return 0.0; });
  const ProjectorGrid grid = BuildGrid(g.channel, p, g.crossings, kWidth, kHeight);
  ASSERT_TRUE(grid.head.found);
  // The circle is through the head's crossings as seen, i.e. shifted with them.
  EXPECT_NEAR(grid.head.centre_u_px, 0.5 * kWidth + kHeadShiftPx, 3.0);
  EXPECT_NEAR(grid.head.centre_v_px, 0.5 * kHeight, 3.0);
  EXPECT_NEAR(grid.head.radius_px, kRingRadiusPx, grid.min_step_px);
  int head_points = 0;
  for (std::size_t i = 0; i < g.crossings.size(); ++i) {
    const GridPoint& point = grid.points[i];
    const double r = DistanceFromCentre(point.crossing.u_px, point.crossing.v_px);
    if (g.on_head[i]) {
      ++head_points;
      EXPECT_EQ(point.cls, PointClass::kRivet) << "head crossing at r = " << r;
      EXPECT_TRUE(HasCandidateNear(point, kHeadShiftPx, 1e-6)) << "r = " << r;
    } else if (r > kRingRadiusPx + 2 * grid.min_step_px) {
      EXPECT_EQ(point.cls, PointClass::kSkin) << "skin crossing at r = " << r;
      EXPECT_TRUE(HasCandidateNear(point, 0.0, 1e-6));
    }
  }
  EXPECT_EQ(grid.rivet_count, head_points);
  // beta = 0: one candidate per lattice period along the azimuth, out to the reach.
  const GridPoint& any = grid.points.front();
  EXPECT_GE(any.candidates_px.size(), 10u);
  for (std::size_t k = 1; k < any.candidates_px.size(); ++k)
    EXPECT_NEAR(std::abs(any.candidates_px[k] - any.candidates_px[k - 1]), p.lattice_a_px[0], 1e-6);
}

TEST(Grid, LinksFollowTheTenPercentBresenhamRule) {
  const ProjectorCalibration p = RedLikeProjector();
  SyntheticGrid g = MakeGrid(p, [](double, double) { return 0.0; });
  // Two skin neighbours along a in the top-left corner: darken 2 px (7 %) of one path and
  // 5 px (18 %) of another.
  auto find = [&](double u, double v) {
    for (std::size_t i = 0; i < g.crossings.size(); ++i)
      if (std::abs(g.crossings[i].u_px - u) < 1.0 && std::abs(g.crossings[i].v_px - v) < 1.0)
        return static_cast<int>(i);
    return -1;
  };
  const double phase = BayerPhasePx(p.channel);
  const double u0 = p.origin_px[0] - phase + 2 * p.lattice_a_px[0],
               v0 = p.origin_px[1] - phase + 2 * p.lattice_b_px[1];
  const double v1 = v0 + p.lattice_b_px[1];
  const int a = find(u0, v0), b = find(u0 + p.lattice_a_px[0], v0);
  const int c = find(u0, v1), d = find(u0 + p.lattice_a_px[0], v1);
  ASSERT_TRUE(a >= 0 && b >= 0 && c >= 0 && d >= 0);
  const int mid_u = static_cast<int>(u0 + phase + 0.5 * p.lattice_a_px[0]);
  g.channel(cv::Rect(mid_u, static_cast<int>(std::floor(v0 + phase)) - 1, 2, 3)) = 0.0f;
  g.channel(cv::Rect(mid_u, static_cast<int>(std::floor(v1 + phase)) - 1, 5, 3)) = 0.0f;
  const ProjectorGrid grid = BuildGrid(g.channel, p, g.crossings, kWidth, kHeight);
  auto linked = [&](int x, int y) {
    const auto& n = grid.points[static_cast<std::size_t>(x)].neighbours;
    return std::find(n.begin(), n.end(), y) != n.end();
  };
  EXPECT_TRUE(linked(a, b)) << "7 % dark keeps the link";
  EXPECT_FALSE(linked(c, d)) << "18 % dark breaks it";
  EXPECT_TRUE(linked(a, c)) << "the path across is untouched";
}

// The default method's crossings carry their level and are linked by the band rule: a thin dark
// streak along a line (brushing: 2 px at 0.3 of the level, over the path's own pixels) leaves
// the mean across the line bright, where the paper's one-pixel rule sees a dark path; a dark band
// across the whole line (the countersink ring on the darkest skin, half its level) over 18 % of
// the path still breaks the link.
TEST(Grid, DefaultCrossingsAreLinkedByTheLinesBandNotOnePixel) {
  const ProjectorCalibration p = RedLikeProjector();
  SyntheticGrid g = MakeGrid(p, [](double, double) { return 0.0; });
  auto find = [&](double u, double v) {
    for (std::size_t i = 0; i < g.crossings.size(); ++i)
      if (std::abs(g.crossings[i].u_px - u) < 1.0 && std::abs(g.crossings[i].v_px - v) < 1.0)
        return static_cast<int>(i);
    return -1;
  };
  const double phase = BayerPhasePx(p.channel);
  const double u0 = p.origin_px[0] - phase + 2 * p.lattice_a_px[0],
               v0 = p.origin_px[1] - phase + 2 * p.lattice_b_px[1];
  const double v1 = v0 + p.lattice_b_px[1];
  const int a = find(u0, v0), b = find(u0 + p.lattice_a_px[0], v0);
  const int c = find(u0, v1), d = find(u0 + p.lattice_a_px[0], v1);
  ASSERT_TRUE(a >= 0 && b >= 0 && c >= 0 && d >= 0);
  const int from_u = static_cast<int>(u0 + phase), length = static_cast<int>(p.lattice_a_px[0]);
  g.channel(cv::Rect(from_u, static_cast<int>(std::floor(v0 + phase)), length, 2)) = 0.3f;
  const int mid_u = static_cast<int>(u0 + phase + 0.5 * p.lattice_a_px[0]);
  g.channel(cv::Rect(mid_u, static_cast<int>(std::floor(v1 + phase)) - 4, 5, 9)) = 0.5f;
  const auto linked = [](const ProjectorGrid& grid, int x, int y) {
    const auto& n = grid.points[static_cast<std::size_t>(x)].neighbours;
    return std::find(n.begin(), n.end(), y) != n.end();
  };
  const ProjectorGrid paper = BuildGrid(g.channel, p, g.crossings, kWidth, kHeight);
  EXPECT_FALSE(linked(paper, a, b)) << "one pixel: the streak darkens the whole path";
  for (Crossing& crossing : g.crossings) crossing.level = 1.0;
  const ProjectorGrid band = BuildGrid(g.channel, p, g.crossings, kWidth, kHeight);
  EXPECT_TRUE(linked(band, a, b)) << "the band's mean stays above 0.65 of the level";
  EXPECT_FALSE(linked(band, c, d)) << "a band dark across the whole line breaks it";
  EXPECT_TRUE(linked(band, a, c)) << "the path across is untouched";
  GridOptions one_pixel;
  one_pixel.link_band_half_width_px = 0;
  EXPECT_FALSE(linked(BuildGrid(g.channel, p, g.crossings, kWidth, kHeight, one_pixel), a, b));
}

// The pattern drifted since calibration (across the azimuth by 7.3 px, a third of a row, and
// along it by 5 px): the frame's lattice is fitted on the skin, the drift is reported, and every
// point still has its true displacement among its candidates.
TEST(Grid, FitsTheFramesLatticeWhereverThePatternLies) {
  const ProjectorCalibration calibrated = RedLikeProjector();
  ProjectorCalibration drifted = calibrated;
  drifted.origin_px = {calibrated.origin_px[0] + 5.0, calibrated.origin_px[1] + 7.3};
  const SyntheticGrid g = MakeGrid(drifted, [](double, double) { return 0.0; });
  const ProjectorGrid grid = BuildGrid(g.channel, calibrated, g.crossings, kWidth, kHeight);
  ASSERT_TRUE(grid.lattice.fitted) << grid.lattice.problem;
  EXPECT_NEAR(grid.lattice.offset_across_px, 7.3, 1e-6);
  EXPECT_NEAR(grid.lattice.step_b.y(), calibrated.lattice_b_px[1], 1e-6);
  EXPECT_GT(grid.lattice.points, 300);
  int head = 0, skin = 0;
  for (std::size_t i = 0; i < g.crossings.size(); ++i) {
    const GridPoint& point = grid.points[i];
    if (point.cls == PointClass::kRivet) {
      ++head;
      // Along the azimuth a drift is the skin's stand-off: 5 px on skin and head alike.
      EXPECT_TRUE(HasCandidateNear(point, kHeadShiftPx + 5.0, 1e-6));
    } else if (point.cls == PointClass::kSkin && point.indexed) {
      ++skin;
      EXPECT_NEAR(point.displacement_px, 5.0, 1e-6);
    }
  }
  EXPECT_GT(head, 100);
  EXPECT_GT(skin, 300);
}

TEST(Grid, ALatticeOfAnotherShapeAsksForARecalibration) {
  const ProjectorCalibration calibrated = RedLikeProjector();
  ProjectorCalibration refocused = calibrated;
  refocused.lattice_b_px = {0.0, calibrated.lattice_b_px[1] * 1.02};  // rows 2 % further apart
  const SyntheticGrid g = MakeGrid(refocused, [](double, double) { return 0.0; });
  GridOptions options;
  options.link_tolerance_px = 6.0;  // so that the rows still link
  const ProjectorGrid grid = BuildGrid(g.channel, calibrated, g.crossings, kWidth, kHeight, options);
  EXPECT_FALSE(grid.lattice.fitted);
  EXPECT_NE(grid.lattice.problem.find("recalibrate"), std::string::npos) << grid.lattice.problem;
}

// A rotated lattice (beta 1.5 deg): along the azimuth the nodes step 0.71 px across per period,
// so a head crossing displaced 0.9 px across (as the countersink ring displaces the row at the
// rim where it runs along the azimuth) fails its own node's test and passes the next node's, a
// height one period off. The walk over the head's links finds it off its node.
TEST(Grid, HeadCrossingsOffTheirNodeAcrossTheAzimuthGetNoCandidates) {
  ProjectorCalibration p = RedLikeProjector();
  const double beta = 1.5 * std::numbers::pi / 180.0;
  p.lattice_a_px = {27.172 * std::cos(beta), 27.172 * std::sin(beta)};
  p.lattice_b_px = {-19.214 * std::sin(beta), 19.214 * std::cos(beta)};
  const Eigen::Vector2d a(p.lattice_a_px[0], p.lattice_a_px[1]), b(p.lattice_b_px[0], p.lattice_b_px[1]);
  const Eigen::Vector2d origin =
      Eigen::Vector2d(p.origin_px[0], p.origin_px[1]) - Eigen::Vector2d::Constant(BayerPhasePx(p.channel));
  cv::Mat1f channel(kHeight, kWidth, 1.0f);
  cv::circle(channel, cv::Point(kWidth / 2, kHeight / 2), static_cast<int>(kRingRadiusPx), cv::Scalar(0.0),
             6);
  constexpr double kDisplacedAcrossPx = 0.9;
  std::vector<Crossing> crossings;
  std::vector<int> kind;  // 0 skin, 1 head, 2 head displaced across
  for (int i = -3; i < 35; ++i) {
    for (int j = -3; j < 35; ++j) {
      const Eigen::Vector2d node = origin + i * a + j * b;
      const double r = DistanceFromCentre(node.x(), node.y());
      if (std::abs(r - kRingRadiusPx) < 10.0) continue;  // hidden by the ring
      const bool head = r < kRingRadiusPx;
      // The head's top row at the rim, where the rim runs along the azimuth.
      const bool displaced = head && r > kRingRadiusPx - 30.0 && node.y() < 0.5 * kHeight - 120.0;
      const Eigen::Vector2d x =
          node + Eigen::Vector2d(head ? kHeadShiftPx : 0.0, displaced ? kDisplacedAcrossPx : 0.0);
      if (x.x() < 2 || x.x() > kWidth - 2 || x.y() < 2 || x.y() > kHeight - 2) continue;
      crossings.push_back({x.x(), x.y(), 1.0});
      kind.push_back(displaced ? 2 : head ? 1 : 0);
    }
  }
  const ProjectorGrid grid = BuildGrid(channel, p, crossings, kWidth, kHeight);
  ASSERT_TRUE(grid.lattice.fitted) << grid.lattice.problem;
  int displaced = 0;
  for (std::size_t i = 0; i < crossings.size(); ++i) {
    const GridPoint& point = grid.points[i];
    if (kind[i] == 2) {
      ++displaced;
      EXPECT_TRUE(point.mislocated) << "displaced crossing " << i;
      EXPECT_TRUE(point.candidates_px.empty()) << "displaced crossing " << i;
    } else if (kind[i] == 1) {
      EXPECT_FALSE(point.mislocated) << "head crossing " << i;
      EXPECT_TRUE(HasCandidateNear(point, kHeadShiftPx, 0.05)) << "head crossing " << i;
    }
  }
  ASSERT_GE(displaced, 2);
  EXPECT_EQ(grid.mislocated_count, displaced);
  // Without the walk (no component is large enough), the displaced crossings keep the node a
  // period along the azimuth and not their own: what the walk prevents.
  GridOptions no_walk;
  no_walk.min_walk_points = static_cast<int>(crossings.size()) + 1;
  const ProjectorGrid unwalked = BuildGrid(channel, p, crossings, kWidth, kHeight, no_walk);
  const double period_px = a.x() - b.x() * a.y() / b.y();  // along the azimuth to the next node on its line
  for (std::size_t i = 0; i < crossings.size(); ++i) {
    if (kind[i] != 2) continue;
    EXPECT_FALSE(HasCandidateNear(unwalked.points[i], kHeadShiftPx, 0.5)) << "displaced crossing " << i;
    EXPECT_TRUE(HasCandidateNear(unwalked.points[i], kHeadShiftPx + period_px, 0.5) ||
                HasCandidateNear(unwalked.points[i], kHeadShiftPx - period_px, 0.5))
        << "displaced crossing " << i;
  }
  EXPECT_EQ(unwalked.mislocated_count, 0);
}

TEST(Grid, RejectsBadOptionsWithAMessage) {
  GridOptions options;
  options.max_dark_fraction = 1.5;
  EXPECT_NE(options.Check().find("dark fraction"), std::string::npos);
  const ProjectorCalibration p = RedLikeProjector();
  EXPECT_THROW(BuildGrid(cv::Mat1f(10, 10, 1.0f), p, {}, 10, 10, options), std::exception);
  EXPECT_TRUE(BuildGrid(cv::Mat1f(10, 10, 1.0f), p, {}, 10, 10).points.empty());
}

// The skin reference on a curved skin with glints: a quadratic follows it under the head, a
// plane cannot, and robust weights ignore the outliers.
TEST(SkinReference, QuadraticFollowsCurvedSkinUnderTheHeadDespiteOutliers) {
  const ProjectorCalibration p = RedLikeProjector();
  auto skin = [](double u, double v) {
    const double x = (u - 400.0) / 400.0, y = (v - 300.0) / 300.0;
    return 0.6 + 0.8 * x - 0.3 * y + 0.9 * x * x + 0.2 * x * y;  // px, a fuselage-like bend
  };
  SyntheticGrid g = MakeGrid(p, skin);
  // Every 23rd skin crossing is a glint, 1.5 px off.
  for (std::size_t i = 0; i < g.crossings.size(); i += 23)
    if (!g.on_head[i]) g.crossings[i].u_px += 1.5;
  ProjectorGrid grid = BuildGrid(g.channel, p, g.crossings, kWidth, kHeight);
  ProjectorGrid grid_for_plane = grid;
  SkinReference quadratic, plane;
  std::string why;
  ASSERT_TRUE(FitSkinReference(grid, 2, 100, quadratic, why)) << why;
  ASSERT_TRUE(FitSkinReference(grid_for_plane, 1, 100, plane, why)) << why;
  double worst_quadratic = 0.0, worst_plane = 0.0;
  for (double u = 250.0; u <= 550.0; u += 25.0) {
    for (double v = 150.0; v <= 450.0; v += 25.0) {
      worst_quadratic = std::max(worst_quadratic, std::abs(quadratic.At(u, v) - skin(u, v)));
      worst_plane = std::max(worst_plane, std::abs(plane.At(u, v) - skin(u, v)));
    }
  }
  EXPECT_LT(worst_quadratic, 0.01) << "px, under the head";
  EXPECT_GT(worst_plane, 0.1) << "a plane cannot follow the bend";
  EXPECT_LT(quadratic.sigma_px, 0.01);
  EXPECT_LT(quadratic.StdAt(400.0, 300.0), 0.01);
  EXPECT_GT(quadratic.inliers, 500);
}

TEST(SkinReference, TooFewSkinPointsSaysWhy) {
  const ProjectorCalibration p = RedLikeProjector();
  SyntheticGrid g = MakeGrid(p, [](double, double) { return 0.0; });
  ProjectorGrid grid = BuildGrid(g.channel, p, g.crossings, kWidth, kHeight);
  SkinReference reference;
  std::string why;
  EXPECT_FALSE(FitSkinReference(grid, 2, 100000, reference, why));
  EXPECT_NE(why.find("skin"), std::string::npos) << why;
}

}  // namespace
}  // namespace rivet::core
