// Capability against published worked examples and constructed processes.
#include "core/stats/capability.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "core/stats/distributions.h"
#include "core/util/error.h"

namespace rivet::core {
namespace {

// n values with exactly the given mean and sample standard deviation (the normal scores of
// Blom, rescaled): the published examples give only those moments.
std::vector<double> WithMoments(int n, double mean_um, double sigma_um) {
  std::vector<double> z;
  for (int i = 1; i <= n; ++i) z.push_back(StandardNormalQuantile((i - 0.375) / (n + 0.25)));
  double sum = 0.0, squares = 0.0;
  for (const double v : z) sum += v;
  for (const double v : z) squares += (v - sum / n) * (v - sum / n);
  const double s = std::sqrt(squares / (n - 1));
  std::vector<double> values;
  for (const double v : z) values.push_back(mean_um + sigma_um * (v - sum / n) / s);
  return values;
}

// Montgomery, Introduction to Statistical Quality Control, 6th ed. (2009), Example 8.5: USL 62,
// LSL 38, n = 20, s = 1.75: Cp = 2.29, 95 % interval 1.57 <= Cp <= 3.01 (chi-square, eq. 8.19).
// Montgomery's "Cp" is computed from the sample standard deviation of all values: our Pp. He
// multiplies the rounded 2.29 by sqrt(chi2 / 19) (8.91 and 32.85): so is the check.
TEST(Capability, ChiSquareIntervalOfMontgomeryExample8_5) {
  const Capability c = AnalyseCapability(WithMoments(20, 50.0, 1.75), {38.0, 62.0});
  ASSERT_TRUE(c.pp.defined);
  EXPECT_NEAR(c.overall_sigma_um, 1.75, 1e-12);
  EXPECT_NEAR(c.pp.value, 2.29, 5e-3);
  EXPECT_NEAR(2.29 * c.pp.lower / c.pp.value, 1.57, 5e-3);
  EXPECT_NEAR(2.29 * c.pp.upper / c.pp.value, 3.01, 5e-3);
  EXPECT_EQ(c.sample_size, 20);
}

// Montgomery, 6th ed., Example 8.6: n = 20, Cpk = 1.33: 95 % interval 0.88 <= Cpk <= 1.78 (eq.
// 8.25, Bissell's approximation). Mean 62 - 3 * 1.33 * 1.75 against USL 62 gives Ppk = 1.33.
TEST(Capability, BissellIntervalOfMontgomeryExample8_6) {
  const Capability c = AnalyseCapability(WithMoments(20, 62.0 - 3.0 * 1.33 * 1.75, 1.75), {38.0, 62.0});
  ASSERT_TRUE(c.ppk.defined);
  EXPECT_NEAR(c.ppk.value, 1.33, 1e-9);
  EXPECT_NEAR(c.ppk.lower, 0.88, 5e-3);
  EXPECT_NEAR(c.ppk.upper, 1.78, 5e-3);
}

// The within sigma by moving range: Montgomery's Example 6.5 (tests/data/stats) has MRbar 7.79;
// here a short series worked by hand: |2 - 1| + |4 - 2| + |3 - 4| = 4, MRbar 4 / 3.
TEST(Capability, WithinSigmaIsTheMeanMovingRangeOverD2) {
  const Capability c = AnalyseCapability({1.0, 2.0, 4.0, 3.0}, {-10.0, 10.0});
  EXPECT_EQ(c.within_method, WithinSigmaMethod::kMovingRange);
  EXPECT_NEAR(c.within_sigma_um, 4.0 / 3.0 / 1.128, 1e-12);
  EXPECT_DOUBLE_EQ(c.within_degrees_of_freedom, 3.0);
  EXPECT_NEAR(c.cp.value, 20.0 / (6.0 * c.within_sigma_um), 1e-12);
  EXPECT_NEAR(c.cpk.value, (10.0 - 2.5) / (3.0 * c.within_sigma_um), 1e-12);
  EXPECT_FALSE(c.normality.defined);  // 4 values: not tested, so not meaningful
  EXPECT_FALSE(c.meaningful);
  EXPECT_NE(c.note.find("normality not tested"), std::string::npos);
}

// Pooled: subgroups {1, 3} and {10, 14}: squares 2 + 8 over d = 2, Sp = sqrt(5), c4(3) = 0.8862.
TEST(Capability, PooledWithinSigmaOfSubgroups) {
  const Capability c = AnalyseCapabilityInSubgroups({{1.0, 3.0}, {10.0, 14.0}}, {-20.0, 30.0});
  EXPECT_EQ(c.within_method, WithinSigmaMethod::kPooledSubgroups);
  EXPECT_EQ(c.subgroup_count, 2);
  EXPECT_DOUBLE_EQ(c.within_degrees_of_freedom, 2.0);
  EXPECT_NEAR(c.within_sigma_um, std::sqrt(5.0) / 0.886227, 1e-5);
  // One subgroup of two or more values is no subgrouping: the moving range of all, in order.
  const Capability single = AnalyseCapabilityInSubgroups({{1.0, 3.0}, {10.0}}, {-20.0, 30.0});
  EXPECT_EQ(single.within_method, WithinSigmaMethod::kMovingRange);
  EXPECT_NEAR(single.within_sigma_um, (2.0 + 7.0) / 2.0 / 1.128, 1e-12);
}

// 30 aircraft x 20 rivets: the same within-aircraft noise, and a drift of the aircraft's mean
// from -30 to +30 um. The drift widens the overall spread and not the within: Pp < Cp, Ppk < Cpk,
// and the overall sigma's interval does not reach Cp. Without the drift they agree.
std::vector<std::vector<double>> Production(double drift_um_per_aircraft) {
  std::mt19937 random(24);
  std::normal_distribution<double> noise(0.0, 5.0);
  std::vector<std::vector<double>> aircraft(30);
  for (int a = 0; a < 30; ++a) {
    for (int r = 0; r < 20; ++r)
      aircraft[a].push_back(10.0 + drift_um_per_aircraft * (a - 14.5) + noise(random));
  }
  return aircraft;
}

TEST(Capability, DriftMakesPerformanceWorseThanCapability) {
  const SpecificationLimits band{-100.0, 100.0};
  const Capability drifting = AnalyseCapabilityInSubgroups(Production(2.0), band);
  EXPECT_EQ(drifting.within_method, WithinSigmaMethod::kPooledSubgroups);
  EXPECT_NEAR(drifting.within_sigma_um, 5.0, 0.4);  // the noise, not the drift
  EXPECT_GT(drifting.overall_sigma_um, 3.0 * drifting.within_sigma_um);
  EXPECT_LT(drifting.pp.value, drifting.cp.value);
  EXPECT_LT(drifting.ppk.value, drifting.cpk.value);
  EXPECT_LT(drifting.pp.upper, drifting.cp.lower);  // not an accident of the sample
  EXPECT_LT(drifting.ppk.upper, drifting.cpk.lower);

  std::printf(
      "drift 2 um/aircraft: n %d, sigma overall %.2f within %.2f um; Pp %.2f [%.2f, %.2f] "
      "Ppk %.2f [%.2f, %.2f] Cp %.2f [%.2f, %.2f] Cpk %.2f [%.2f, %.2f]; AD p %.4f\n",
      drifting.sample_size, drifting.overall_sigma_um, drifting.within_sigma_um, drifting.pp.value,
      drifting.pp.lower, drifting.pp.upper, drifting.ppk.value, drifting.ppk.lower, drifting.ppk.upper,
      drifting.cp.value, drifting.cp.lower, drifting.cp.upper, drifting.cpk.value, drifting.cpk.lower,
      drifting.cpk.upper, drifting.normality.p_value);
  const Capability steady = AnalyseCapabilityInSubgroups(Production(0.0), band);
  EXPECT_NEAR(steady.pp.value / steady.cp.value, 1.0, 0.1);
  EXPECT_LT(steady.pp.lower, steady.cp.value);
  EXPECT_GT(steady.pp.upper, steady.cp.value);
  EXPECT_TRUE(steady.meaningful) << steady.note;
  // A uniform drift over 60 um of a 5 um noise is far from normal: the indices are flagged.
  EXPECT_TRUE(drifting.normality_rejected);
  EXPECT_FALSE(drifting.meaningful);
}

// The normal scores of 50 values pass; 50 exponential quantiles, skewed, fail.
TEST(Capability, AndersonDarlingSeparatesNormalFromSkewed) {
  const AndersonDarling normal = TestNormality(WithMoments(50, 0.0, 1.0));
  ASSERT_TRUE(normal.defined);
  EXPECT_GT(normal.p_value, 0.9);
  std::vector<double> skewed;
  for (int i = 1; i <= 50; ++i) skewed.push_back(-std::log(1.0 - (i - 0.5) / 50.0));
  const AndersonDarling exponential = TestNormality(skewed);
  EXPECT_LT(exponential.p_value, 0.01);
  EXPECT_NEAR(exponential.a_squared_adjusted, exponential.a_squared * (1.0 + 0.75 / 50 + 2.25 / 2500), 1e-12);
  EXPECT_FALSE(TestNormality({1, 2, 3, 4, 5, 6, 7}).defined);  // below 8 values
}

// The p-value formulas of D'Agostino & Stephens, at the published critical values of A*^2 for the
// normal with both parameters estimated (Stephens 1974; D'Agostino & Stephens 1986, Table 4.7):
// 0.631 at 10 %, 0.752 at 5 %, 1.035 at 1 %.
TEST(Capability, AndersonDarlingPValuesAtPublishedCriticalValues) {
  // No sample has a chosen A*^2, so samples of growing skew are scanned and the p-value read
  // where A*^2 first passes each critical value.
  double previous_p = 1.0;
  bool seen_10 = false, seen_5 = false, seen_1 = false;
  for (int k = 0; k <= 400; ++k) {
    std::vector<double> values;
    for (int i = 1; i <= 40; ++i) {
      const double u = (i - 0.5) / 40.0;
      values.push_back(StandardNormalQuantile(u) + 0.01 * k * -std::log(1.0 - u));
    }
    const AndersonDarling t = TestNormality(values);
    EXPECT_LE(t.p_value, previous_p + 1e-4);  // more skew, smaller p
    previous_p = t.p_value;
    const double a = t.a_squared_adjusted;
    if (!seen_10 && a > 0.631) {
      EXPECT_NEAR(t.p_value, 0.10, 0.01) << "A*^2 " << a;
      seen_10 = true;
    }
    if (!seen_5 && a > 0.752) {
      EXPECT_NEAR(t.p_value, 0.05, 0.005) << "A*^2 " << a;
      seen_5 = true;
    }
    if (!seen_1 && a > 1.035) {
      EXPECT_NEAR(t.p_value, 0.01, 0.001) << "A*^2 " << a;
      seen_1 = true;
    }
  }
  EXPECT_TRUE(seen_10 && seen_5 && seen_1);
}

TEST(Capability, UndefinedWithoutSpreadOrBand) {
  const Capability flat = AnalyseCapability({5.0, 5.0, 5.0}, {0.0, 10.0});
  EXPECT_FALSE(flat.pp.defined);
  EXPECT_FALSE(flat.cp.defined);
  EXPECT_NE(flat.note.find("no spread"), std::string::npos);
  const Capability no_band = AnalyseCapability({1.0, 2.0, 3.0}, {0.0, 0.0});
  EXPECT_FALSE(no_band.pp.defined);
  EXPECT_NE(no_band.note.find("no specification band"), std::string::npos);
  EXPECT_THROW(AnalyseCapability({1.0, 2.0}, {0.0, 1.0}, {.confidence_level = 1.0}), InvalidInputError);
}

}  // namespace
}  // namespace rivet::core
