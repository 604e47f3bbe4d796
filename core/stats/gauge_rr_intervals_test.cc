// The MLS intervals of the crossed gauge study. No printed MLS figures for a data set could be
// found to check against in this session (Burdick, Borror and Montgomery's book and JQT review
// were not readable here), so the intervals are checked by an independent route: their coverage
// over simulated studies of the random model with known components. MLS intervals are
// approximate; Burdick et al. report coverage close to the nominal level for these designs, so a
// 95 % interval must cover the true value in 93 % to 98 % of the studies (4000 studies: the
// coverage's standard error is 0.35 %; the band is set by the method's accuracy, not fitted).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "core/stats/distributions.h"
#include "core/stats/gauge_rr.h"
#include "core/stats/test_data.h"

namespace rivet::core {
namespace {

struct Truth {
  double part = 0.0, appraiser = 0.0, interaction = 0.0, error = 0.0;
  double grr() const { return appraiser + interaction + error; }
  double total() const { return part + grr(); }
};

// name + number, appended (GCC 12's -Wrestrict misfires on "literal" + std::to_string at -O3).
std::string Name(const char* prefix, int number) {
  std::string name = prefix;
  name += std::to_string(number);
  return name;
}

std::vector<GaugeMeasurement> Simulate(const Truth& truth, int p, int k, int n, std::mt19937_64& rng) {
  std::normal_distribution<double> z(0.0, 1.0);
  std::vector<double> appraiser(k);
  for (double& a : appraiser) a = std::sqrt(truth.appraiser) * z(rng);
  std::vector<GaugeMeasurement> readings;
  for (int i = 0; i < p; ++i) {
    const double part = std::sqrt(truth.part) * z(rng);
    for (int j = 0; j < k; ++j) {
      const double cell = part + appraiser[j] + std::sqrt(truth.interaction) * z(rng);
      for (int t = 1; t <= n; ++t)
        readings.push_back({Name("P", i), Name("A", j), t, 100.0 + cell + std::sqrt(truth.error) * z(rng)});
    }
  }
  return readings;
}

struct Coverage {
  int repeatability = 0, part = 0, grr = 0, total = 0, percent_grr = 0, ndc = 0, studies = 0;
};

bool Covers(const ConfidenceInterval& interval, double value) {
  return interval.lower <= value && value <= interval.upper;
}

Coverage Simulated(const Truth& truth, double pool_alpha, int studies) {
  std::mt19937_64 rng(20260424);
  GaugeStudyOptions options;
  options.interaction_pool_alpha = pool_alpha;
  const double percent_grr = 100.0 * std::sqrt(truth.grr() / truth.total());
  const double ndc = 1.41 * std::sqrt(truth.part / truth.grr());
  Coverage c;
  c.studies = studies;
  for (int s = 0; s < studies; ++s) {
    const GaugeStudyIntervals i = AnalyseGaugeStudy(Simulate(truth, 10, 3, 3, rng), options).intervals;
    c.repeatability += Covers(i.repeatability_variance, truth.error);
    c.part += Covers(i.part_variance, truth.part);
    c.grr += Covers(i.grr_variance, truth.grr());
    c.total += Covers(i.total_variance, truth.total());
    c.percent_grr += Covers(i.percent_grr, percent_grr);
    c.ndc += Covers(i.ndc_ratio, ndc);
  }
  return c;
}

void ExpectNearNominal(const Coverage& c) {
  for (const auto& [name, count] :
       {std::pair{"EV^2", c.repeatability}, std::pair{"PV^2", c.part}, std::pair{"GRR^2", c.grr},
        std::pair{"TV^2", c.total}, std::pair{"%GRR", c.percent_grr}, std::pair{"ndc", c.ndc}}) {
    const double coverage = static_cast<double>(count) / c.studies;
    EXPECT_GE(coverage, 0.93) << name;
    EXPECT_LE(coverage, 0.98) << name;
    std::printf("coverage of the 95 %% MLS interval of %s: %.4f\n", name, coverage);
  }
}

// 10 parts x 3 appraisers x 3 trials, as AIAG's study, with a real interaction kept in the model.
TEST(GaugeStudyIntervals, CoverNearTheNominalLevelWithInteraction) {
  ExpectNearNominal(Simulated({4.0, 0.25, 0.1, 0.5}, /*pool_alpha=*/1.0, 4000));
}

// No interaction, and the model without it (always pooled).
TEST(GaugeStudyIntervals, CoverNearTheNominalLevelPooled) {
  ExpectNearNominal(Simulated({4.0, 0.25, 0.0, 0.5}, /*pool_alpha=*/0.0, 4000));
}

// The repeatability interval is exact: n_E S_E / chi-square quantiles (an independent formula).
TEST(GaugeStudyIntervals, RepeatabilityIsTheChiSquareInterval) {
  const GaugeStudyResult r = AnalyseGaugeStudy(testing::ReadGaugeStudy("gauge_rr_houf_burman_1988.csv"));
  const AnovaRow& e = r.final_table().repeatability;
  EXPECT_NEAR(r.intervals.repeatability_variance.lower, e.ss / ChiSquareQuantile(0.975, e.df), 1e-9);
  EXPECT_NEAR(r.intervals.repeatability_variance.upper, e.ss / ChiSquareQuantile(0.025, e.df), 1e-9);
  EXPECT_EQ(r.intervals.confidence_level, 0.95);
  for (const ConfidenceInterval& i :
       {r.intervals.part_variance, r.intervals.grr_variance, r.intervals.total_variance,
        r.intervals.percent_grr, r.intervals.ndc_ratio}) {
    EXPECT_LE(i.lower, i.estimate);
    EXPECT_GE(i.upper, i.estimate);
  }
}

}  // namespace
}  // namespace rivet::core
