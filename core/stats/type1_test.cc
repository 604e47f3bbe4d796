#include "core/stats/type1.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/stats/test_data.h"
#include "core/util/error.h"

namespace rivet::core {
namespace {

// AIAG, Measurement Systems Analysis Reference Manual, 4th ed. (2010), ch. III section B, bias
// study (independent sample method): one part of reference value 6.00 measured 15 times (the
// data of Table III-B 1, tests/data/stats/bias_aiag_msa4.csv). Published on the same pages: mean 6.0067,
// sigma_r 0.2120, bias 0.0067, t statistic 0.1218 (14 degrees of freedom), bias not significant at alpha
// 0.05.
TEST(Type1Study, BiasMatchesTheAiagExample) {
  const std::vector<double> readings = testing::ReadStatsValues("bias_aiag_msa4.csv");
  Type1StudyOptions options;
  options.minimum_readings = 15;  // AIAG's bias study takes 10 or more; the type 1 default is 25
  // The bias study has no tolerance; 1.0 only lets the call run (Cg and Cgk are not compared).
  const Type1StudyResult r = AnalyseType1Study(readings, 6.00, /*tolerance_width=*/1.0, options);
  EXPECT_EQ(r.readings.count, 15);
  EXPECT_NEAR(r.readings.mean, 6.0067, 5e-5);
  EXPECT_NEAR(r.readings.stddev, 0.2120, 5e-5);
  EXPECT_NEAR(r.bias, 0.0067, 5e-5);
  EXPECT_NEAR(r.bias_t, 0.1218, 5e-5);
  EXPECT_FALSE(r.bias_significant);
  EXPECT_GT(r.bias_p, 0.05);
}

// Minitab, "Example of Type 1 Gage Study" (Minitab 16 help, mirrored at pinzhi.org/Minitab/tool/
// QC_Measurement_Systems_Analysis/Type_1_Gage_Study): a reference shaft of 12.305 mm measured 50
// times, tolerance 0.05 mm, K = 20, L = 6. Published: bias -0.00231, T = 4.506892, p = 0.000,
// Cg = 0.46, Cgk = 0.25, %Var(repeatability) = 43.49 %, %Var(repeatability and bias) = 81 %.
// The page does not print the 50 readings nor their standard deviation; the standard deviation
// follows from the published bias and T alone: s = |bias| sqrt(n) / T. The published bias has 3
// significant digits (+-0.2 %), which bounds how closely %Var(repeatability) can be compared.
TEST(Type1Study, CgAndCgkMatchTheMinitabExample) {
  const double bias = -0.00231, t = 4.506892;
  Type1Moments moments;
  moments.count = 50;
  moments.mean = 12.305 + bias;
  moments.stddev = std::fabs(bias) * std::sqrt(50.0) / t;
  const Type1StudyResult r = AnalyseType1Moments(moments, 12.305, 0.05);
  EXPECT_NEAR(r.cg, 0.46, 5e-3);
  EXPECT_NEAR(r.cgk, 0.25, 5e-3);
  EXPECT_NEAR(r.percent_var_repeatability, 43.49, 0.1);
  EXPECT_NEAR(r.percent_var_repeatability_and_bias, 81.0, 0.5);
  EXPECT_LT(r.bias_p, 0.0005);  // printed as 0.000
  EXPECT_TRUE(r.bias_significant);
  EXPECT_FALSE(r.capable);
}

TEST(Type1Study, CapableAndTheOptions) {
  // 25 readings, 12 at 101.2 um, 12 at 99.2 um and one at 100.2 um, against a reference of
  // 100.0 um and a 60 um band: s = sqrt(24 / 24) = 1 um, 6 s = 6 um against 20 % of 60 = 12 um:
  // Cg = 2, Cgk = (6 - 0.2) / 3 = 1.93 (hand arithmetic).
  std::vector<double> readings;
  for (int i = 0; i < 25; ++i) readings.push_back(100.2 + (i % 2 == 0 ? 1.0 : -1.0));
  readings.back() = 100.2;  // 12 above, 12 below, one at the mean: the mean stays 100.2
  const Type1StudyResult r = AnalyseType1Study(readings, 100.0, 60.0);
  const double s = 1.0;
  EXPECT_NEAR(r.readings.stddev, s, 1e-12);
  EXPECT_NEAR(r.cg, 12.0 / (6.0 * s), 1e-12);
  EXPECT_NEAR(r.cgk, (6.0 - 0.2) / (3.0 * s), 1e-9);
  EXPECT_TRUE(r.capable);
  // K = 10 % halves Cg: no longer capable.
  Type1StudyOptions strict;
  strict.percent_of_tolerance = 10.0;
  const Type1StudyResult s10 = AnalyseType1Study(readings, 100.0, 60.0, strict);
  EXPECT_NEAR(s10.cg, r.cg / 2.0, 1e-12);
  EXPECT_FALSE(s10.capable);
  // A bias beyond K/200 T makes Cgk negative; it is reported as computed.
  const Type1StudyResult far = AnalyseType1Study(readings, 90.0, 60.0);
  EXPECT_LT(far.cgk, 0.0);
  EXPECT_FALSE(far.capable);
}

std::string ErrorOf(const std::vector<double>& readings, double reference, double tolerance,
                    const Type1StudyOptions& options = {}) {
  try {
    AnalyseType1Study(readings, reference, tolerance, options);
  } catch (const InvalidInputError& e) {
    return e.what();
  }
  return "";
}

TEST(Type1Study, Refusals) {
  const std::vector<double> few(10, 1.0);
  EXPECT_NE(ErrorOf(few, 1.0, 1.0).find("at least 25 readings of the reference, this one has 10"),
            std::string::npos);
  std::vector<double> flat(30, 5.0);
  EXPECT_NE(ErrorOf(flat, 5.0, 1.0).find("all 30 readings are equal"), std::string::npos);
  std::vector<double> ok(30);
  for (int i = 0; i < 30; ++i) ok[i] = 5.0 + 0.01 * (i % 3);
  EXPECT_NE(ErrorOf(ok, 5.0, 0.0).find("tolerance width"), std::string::npos);
  ok[3] = std::nan("");
  EXPECT_NE(ErrorOf(ok, 5.0, 1.0).find("reading 4 of the type 1 study is not a finite number"),
            std::string::npos);
  Type1StudyOptions bad;
  bad.sigma_multiplier = 0.0;
  EXPECT_NE(bad.Check(), "");
  EXPECT_NE(ErrorOf(flat, 5.0, 1.0, bad).find("type 1 study options"), std::string::npos);
  EXPECT_EQ(Type1StudyOptions{}.Check(), "");
}

// The resolution check (VDA 5: resolution <= 5 % of T): a 0.001 mm gauge on the 0.05 mm
// tolerance of Minitab's shaft is 2 %, adequate; a 0.005 mm one is 10 %, not; the bound itself
// (0.0025 mm, exactly 5 %) passes. Unset, the check is not made and nothing is claimed.
TEST(Type1Study, ResolutionAgainstFivePercentOfTheTolerance) {
  const Type1Moments shaft{50, 12.30269, 0.003624};
  const auto percent = [&](double resolution) {
    Type1StudyOptions options;
    options.resolution = resolution;
    return AnalyseType1Moments(shaft, 12.305, 0.05, options);
  };
  const Type1StudyResult fine = percent(0.001);
  ASSERT_TRUE(fine.percent_resolution.has_value());
  EXPECT_NEAR(*fine.percent_resolution, 2.0, 1e-9);
  EXPECT_TRUE(*fine.resolution_adequate);
  EXPECT_FALSE(*percent(0.005).resolution_adequate);
  EXPECT_NEAR(*percent(0.005).percent_resolution, 10.0, 1e-9);
  EXPECT_TRUE(*percent(0.0025).resolution_adequate);
  EXPECT_FALSE(AnalyseType1Moments(shaft, 12.305, 0.05).percent_resolution.has_value());
  Type1StudyOptions bad;
  bad.max_resolution_percent = 0.0;
  EXPECT_NE(bad.Check(), "");
}

}  // namespace
}  // namespace rivet::core
