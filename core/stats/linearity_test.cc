#include "core/stats/linearity.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/stats/test_data.h"
#include "core/util/error.h"

namespace rivet::core {
namespace {

std::vector<LinearityReading> AiagLinearity() {
  std::vector<LinearityReading> readings;
  for (const testing::DataRow& row : testing::ReadStatsData("linearity_aiag_msa4.csv"))
    readings.push_back({std::stod(row.at(0)), std::stod(row.at(1))});
  return readings;
}

// AIAG MSA 4th ed., ch. III B, linearity example (tests/data/stats/linearity_aiag_msa4.csv):
// bias averages 0.491667, 0.125, 0.025, -0.291667, -0.616667 (references 2 ... 10); the fitted
// line bias = 0.736667 - 0.131667 reference, s = 0.23954, R^2 0.714; t(slope) = -12.04, t(b) =
// 10.158 against t(58, 0.975) = 2.00172, so the slope and intercept differ from zero and the
// gauge's linearity is not acceptable. Minitab, "Example of Gage Linearity and Bias Study" (same
// data, process variation 14.1941): Constant coef 0.73667 SE coef 0.07252, Slope -0.13167 SE
// 0.01093, S 0.23954, R-Sq 71.4 %, Linearity 1.86889, %Linearity 13.2; average bias -0.053333;
// %Bias 3.5, 0.9, 0.2, 2.1, 4.3 for references 2 ... 10.
TEST(LinearityStudy, MatchesTheAiagExampleAndMinitab) {
  LinearityStudyOptions options;
  options.process_variation = 14.1941;
  const LinearityStudyResult r = AnalyseLinearityStudy(AiagLinearity(), options);
  EXPECT_EQ(r.readings, 60);
  ASSERT_EQ(r.references.size(), 5u);
  const double bias[] = {0.491667, 0.125, 0.025, -0.291667, -0.616667};
  const double percent[] = {3.5, 0.9, 0.2, 2.1, 4.3};
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(r.references[i].reference, 2.0 * (i + 1));
    EXPECT_NEAR(r.references[i].mean_bias, bias[i], 5e-7) << i;
    ASSERT_TRUE(r.references[i].percent_bias.has_value());
    EXPECT_NEAR(*r.references[i].percent_bias, percent[i], 0.05) << i;
  }
  EXPECT_NEAR(r.slope.value, -0.131667, 5e-7);
  EXPECT_NEAR(r.intercept.value, 0.736667, 5e-7);
  EXPECT_NEAR(r.slope.standard_error, 0.01093, 5e-6);
  EXPECT_NEAR(r.intercept.standard_error, 0.07252, 5e-6);
  EXPECT_NEAR(r.residual_sd, 0.23954, 5e-6);
  EXPECT_NEAR(r.r_squared, 0.714, 5e-4);
  EXPECT_NEAR(r.slope.t, -12.04, 5e-3);
  EXPECT_NEAR(r.intercept.t, 10.158, 5e-4);
  EXPECT_NEAR(r.t_critical, 2.00172, 5e-6);
  EXPECT_NEAR(r.mean_bias, -0.053333, 5e-7);
  ASSERT_TRUE(r.linearity.has_value());
  EXPECT_NEAR(*r.linearity, 1.86889, 5e-6);
  EXPECT_NEAR(*r.percent_linearity, 13.2, 0.05);
  EXPECT_TRUE(r.slope_significant);
  EXPECT_TRUE(r.intercept_significant);
  EXPECT_FALSE(r.bias_zero_within_band);  // AIAG: "the bias = 0 line is not within the bands"
  EXPECT_FALSE(r.acceptable);
}

// Whether 0 is within the band at every one of 4001 points of [lo, hi], from the readings (an
// independent scan of what AnalyseLinearityStudy decides in closed form).
bool ZeroWithinScannedBand(const std::vector<LinearityReading>& readings, const LinearityStudyResult& r) {
  double n = 0.0, x_mean = 0.0, lo = readings.front().reference, hi = lo;
  for (const LinearityReading& reading : readings) {
    n += 1.0;
    x_mean += reading.reference;
    lo = std::min(lo, reading.reference);
    hi = std::max(hi, reading.reference);
  }
  x_mean /= n;
  double s_xx = 0.0;
  for (const LinearityReading& reading : readings)
    s_xx += (reading.reference - x_mean) * (reading.reference - x_mean);
  for (int i = 0; i <= 4000; ++i) {
    const double x = lo + (hi - lo) * i / 4000.0;
    const double half =
        r.t_critical * r.residual_sd * std::sqrt(1.0 / n + (x - x_mean) * (x - x_mean) / s_xx);
    if (std::fabs(r.intercept.value + r.slope.value * x) > half) return false;
  }
  return true;
}

// A gauge with a constant offset but no linearity problem: the biases scatter about an offset at
// every reference. The band is narrowest mid-range, so a growing offset leaves it there first,
// while zero is still inside the band at both ends: the decision must match a dense scan for
// every offset, including those where the ends alone would say "inside".
TEST(LinearityStudy, TheBandTestIsExactOverTheRange) {
  std::vector<LinearityReading> readings;
  const double noise[] = {-0.2, 0.1, 0.0, 0.15, -0.05, 0.05};
  for (double reference = 0.0; reference <= 40.0; reference += 10.0)
    for (const double e : noise) readings.push_back({reference, reference + 0.3 + e});
  const LinearityStudyResult r = AnalyseLinearityStudy(readings);
  EXPECT_FALSE(r.slope_significant);
  EXPECT_TRUE(r.intercept_significant);
  EXPECT_FALSE(r.bias_zero_within_band);
  // No offset: zero within the band everywhere, acceptable.
  for (LinearityReading& reading : readings) reading.value -= 0.3;
  const LinearityStudyResult centred = AnalyseLinearityStudy(readings);
  EXPECT_TRUE(centred.bias_zero_within_band);
  EXPECT_TRUE(centred.acceptable);
  EXPECT_FALSE(centred.percent_linearity.has_value());  // no process variation given
  int ends_inside_middle_out = 0;
  for (int step = 0; step <= 30; ++step) {
    std::vector<LinearityReading> shifted = readings;
    for (LinearityReading& reading : shifted) reading.value += 0.01 * step;
    const LinearityStudyResult s = AnalyseLinearityStudy(shifted);
    EXPECT_EQ(s.bias_zero_within_band, ZeroWithinScannedBand(shifted, s)) << 0.01 * step;
    const bool ends = s.band_lower_at_min <= 0.0 && 0.0 <= s.band_upper_at_min &&
                      s.band_lower_at_max <= 0.0 && 0.0 <= s.band_upper_at_max;
    if (ends && !s.bias_zero_within_band) ++ends_inside_middle_out;
  }
  EXPECT_GT(ends_inside_middle_out, 0);  // the case the exact test is there for occurs
}

TEST(LinearityStudy, Refusals) {
  std::vector<LinearityReading> two = {{1.0, 1.1}, {1.0, 0.9}, {2.0, 2.1}, {2.0, 1.9}};
  EXPECT_THROW(AnalyseLinearityStudy(two), InvalidInputError);  // 2 references
  two.push_back({3.0, 3.0});
  EXPECT_THROW(AnalyseLinearityStudy(two), InvalidInputError);  // reference 3 read once
  two.push_back({3.0, std::nan("")});
  EXPECT_THROW(AnalyseLinearityStudy(two), InvalidInputError);
  const std::vector<LinearityReading> exact = {{1.0, 1.0}, {1.0, 1.0}, {2.0, 2.0},
                                               {2.0, 2.0}, {3.0, 3.0}, {3.0, 3.0}};
  EXPECT_THROW(AnalyseLinearityStudy(exact), InvalidInputError);
  LinearityStudyOptions bad;
  bad.alpha = 1.0;
  EXPECT_NE(bad.Check(), "");
  EXPECT_EQ(LinearityStudyOptions{}.Check(), "");
}

}  // namespace
}  // namespace rivet::core
