#include "core/stats/control_chart.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "core/stats/test_data.h"
#include "core/util/error.h"

namespace rivet::core {
namespace {

// Montgomery, Introduction to Statistical Quality Control, 6th ed., section 6.4, Example 6.5
// (Table 6.6, tests/data/stats/individuals_montgomery_6_5.csv): weekly cost of processing
// mortgage loan applications, 20 weeks. Published:
// xbar = 300.5, MRbar = 7.79, UCL = 321.22, LCL = 279.78 (d2 = 1.128), MR chart UCL = 25.45
// (D4 = 3.267). Every point lies inside these limits.
TEST(IndividualsChart, MatchesMontgomeryExample6_5) {
  const std::vector<double> cost = testing::ReadStatsValues("individuals_montgomery_6_5.csv");
  const IndividualsChart chart = BuildIndividualsChart(cost);
  EXPECT_EQ(chart.baseline_points, 20);
  EXPECT_TRUE(chart.baseline_complete);
  EXPECT_NEAR(chart.individuals.centre, 300.5, 5e-3);
  EXPECT_NEAR(chart.mr_centre, 7.79, 5e-3);
  EXPECT_NEAR(chart.individuals.ucl, 321.22, 5e-3);
  EXPECT_NEAR(chart.individuals.lcl, 279.78, 5e-3);
  EXPECT_NEAR(chart.mr_ucl, 25.45, 5e-3);
  ASSERT_EQ(chart.moving_ranges.size(), 19u);
  EXPECT_EQ(chart.moving_ranges[0], 22.0);  // |288 - 310|
  for (const RuleViolation& v : chart.violations) EXPECT_NE(v.rule, 1);
  EXPECT_TRUE(chart.moving_range_beyond.empty());
}

// Constructed series against a frozen baseline (centre 0, sigma 1, limits +-3): each series
// must break exactly the rule it is built for, and its near miss must break none.
ControlChartOptions Frozen() {
  ControlChartOptions options;
  options.frozen = FrozenBaseline{0.0, 1.0};
  return options;
}

std::vector<int> Range(int first, int last) {  // [first, last]
  std::vector<int> v(last - first + 1);
  std::iota(v.begin(), v.end(), first);
  return v;
}

std::vector<RuleViolation> Violations(const std::vector<double>& values) {
  return BuildIndividualsChart(values, Frozen()).violations;
}

void ExpectOnly(const std::vector<RuleViolation>& found, int rule, const std::vector<int>& indices) {
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].rule, rule);
  EXPECT_EQ(found[0].indices, indices);
}

TEST(NelsonTests, Rule1OnePointBeyondThreeSigma) {
  ExpectOnly(Violations({0.5, -0.4, 3.2, 0.1, -0.3}), 1, {2});
  ExpectOnly(Violations({0.5, -0.4, -3.01, 0.1, -0.3}), 1, {2});
  EXPECT_TRUE(Violations({0.5, -0.4, 3.0, 0.1, -0.3}).empty());  // on the limit is not beyond
}

TEST(NelsonTests, Rule2NineOnOneSide) {
  // Nine above the centre, zig-zagging so that no other rule sees a run.
  const std::vector<double> above = {-0.5, 0.4, 0.8, 0.4, 0.8, 0.4, 0.8, 0.4, 0.8, 0.4, -0.5};
  ExpectOnly(Violations(above), 2, Range(1, 9));
  std::vector<double> eight = above;
  eight[5] = -0.4;  // 4 above, one below, 4 above
  EXPECT_TRUE(Violations(eight).empty());
  std::vector<double> on_centre = above;
  on_centre[5] = 0.0;  // a point on the centre line breaks the run
  EXPECT_TRUE(Violations(on_centre).empty());
  // A longer run is one violation holding all of its points.
  const std::vector<double> twelve = {0.4, 0.8, 0.4, 0.8, 0.4, 0.8, 0.4, 0.8, 0.4, 0.8, 0.4, 0.8};
  ExpectOnly(Violations(twelve), 2, Range(0, 11));
}

TEST(NelsonTests, Rule3SixSteadilyIncreasingOrDecreasing) {
  ExpectOnly(Violations({0.5, -1.0, -0.6, -0.2, 0.2, 0.6, 1.0, 0.1}), 3, Range(1, 6));
  ExpectOnly(Violations({-0.5, 1.0, 0.6, 0.2, -0.2, -0.6, -1.0, 0.1}), 3, Range(1, 6));
  EXPECT_TRUE(Violations({0.5, -1.0, -0.6, -0.2, 0.2, 0.6, 0.1}).empty());        // five points
  EXPECT_TRUE(Violations({0.5, -1.0, -0.6, -0.2, -0.2, 0.6, 1.0, 0.1}).empty());  // a tie breaks it
}

TEST(NelsonTests, Rule4FourteenAlternating) {
  std::vector<double> zigzag;
  for (int i = 0; i < 14; ++i) zigzag.push_back(i % 2 == 0 ? -0.5 - 0.01 * i : 0.5 + 0.01 * i);
  ExpectOnly(Violations(zigzag), 4, Range(0, 13));
  zigzag.pop_back();  // thirteen
  EXPECT_TRUE(Violations(zigzag).empty());
}

TEST(NelsonTests, RunLengthsAreOptions) {
  ControlChartOptions options = Frozen();
  options.rule2_run = 4;
  const IndividualsChart chart = BuildIndividualsChart({-0.5, 0.4, 0.8, 0.4, 0.8, -0.5}, options);
  ASSERT_EQ(chart.violations.size(), 1u);
  EXPECT_EQ(chart.violations[0].rule, 2);
  EXPECT_EQ(chart.violations[0].indices, Range(1, 4));
  options.rule3_run = 3;
  const IndividualsChart steps = BuildIndividualsChart({0.5, -0.2, 0.1, 0.4, -0.1}, options);
  ASSERT_EQ(steps.violations.size(), 1u);
  EXPECT_EQ(steps.violations[0].rule, 3);
  EXPECT_EQ(steps.violations[0].indices, Range(1, 3));
}

// Rules 5 to 8 are off by default; these series run all eight, so that each must break its own
// rule and no other.
std::vector<RuleViolation> AllRuleViolations(const std::vector<double>& values) {
  ControlChartOptions options = Frozen();
  options.enabled_rules = {1, 2, 3, 4, 5, 6, 7, 8};
  return BuildIndividualsChart(values, options).violations;
}

void ExpectOnlyOfAll(const std::vector<double>& values, int rule, const std::vector<int>& indices) {
  ExpectOnly(AllRuleViolations(values), rule, indices);
}

TEST(NelsonTests, Rule5TwoOfThreeBeyondTwoSigmaOnOneSide) {
  ExpectOnlyOfAll({0.5, -0.4, 2.5, 0.3, 2.4, -0.5, 0.2}, 5, Range(2, 4));
  ExpectOnlyOfAll({0.5, -0.4, -2.5, -2.1, 0.5}, 5, Range(2, 3));
  // Groups that share a point (0 and 2, 2 and 4) are one violation.
  ExpectOnlyOfAll({2.5, 0.1, 2.5, 0.1, 2.5, -0.5}, 5, Range(0, 4));
  EXPECT_TRUE(AllRuleViolations({0.5, -0.4, 2.5, 0.3, -2.4, -0.5, 0.2}).empty());  // opposite sides
  EXPECT_TRUE(AllRuleViolations({0.5, 2.5, 0.3, -0.2, 2.4, -0.5}).empty());        // 2 of 4
  EXPECT_TRUE(AllRuleViolations({0.5, -0.4, 2.0, 0.3, 2.4, -0.5}).empty());        // 2 sigma is not beyond
  EXPECT_TRUE(Violations({0.5, -0.4, 2.5, 0.3, 2.4, -0.5, 0.2}).empty());          // off by default
}

TEST(NelsonTests, Rule6FourOfFiveBeyondOneSigmaOnOneSide) {
  ExpectOnlyOfAll({-0.3, 1.5, 1.2, 0.4, 1.6, 1.3, -0.2, 0.5}, 6, Range(1, 5));
  ExpectOnlyOfAll({0.3, -1.5, -1.2, -0.4, -1.6, -1.3, 0.2, -0.5}, 6, Range(1, 5));
  EXPECT_TRUE(AllRuleViolations({-0.3, 1.5, 1.2, 0.4, -1.6, 1.3, -0.2, 0.5}).empty());  // one opposite
  EXPECT_TRUE(AllRuleViolations({-0.3, 1.5, 1.2, 0.4, 0.6, 1.3, -0.2}).empty());        // 3 of 5
  EXPECT_TRUE(AllRuleViolations({-0.3, 1.5, 1.2, 0.4, 0.3, 1.6, 1.3, -0.2}).empty());   // 4 of 6
}

// 0.5, 0.6, -0.5, -0.6, ...: within 1 sigma, at most two on a side, two steps one way, three
// points alternating, so that only rule 7 can see a run.
std::vector<double> WithinOneSigma(int count) {
  const double cycle[] = {0.5, 0.6, -0.5, -0.6};
  std::vector<double> values;
  for (int i = 0; i < count; ++i) values.push_back(cycle[i % 4]);
  return values;
}

TEST(NelsonTests, Rule7FifteenWithinOneSigma) {
  std::vector<double> fifteen = WithinOneSigma(15);
  fifteen.insert(fifteen.begin(), 1.5);
  fifteen.push_back(1.5);
  ExpectOnlyOfAll(fifteen, 7, Range(1, 15));
  std::vector<double> fourteen = WithinOneSigma(14);
  fourteen.insert(fourteen.begin(), 1.5);
  fourteen.push_back(1.5);
  EXPECT_TRUE(AllRuleViolations(fourteen).empty());
}

TEST(NelsonTests, Rule8EightBeyondOneSigmaEitherSide) {
  const std::vector<double> eight = {0.2, 1.5, 1.4, -1.5, -1.4, 1.5, 1.4, -1.5, -1.4, 0.2};
  ExpectOnlyOfAll(eight, 8, Range(1, 8));
  std::vector<double> broken = eight;
  broken[4] = -0.9;  // within 1 sigma: 3 and 4 beyond
  EXPECT_TRUE(AllRuleViolations(broken).empty());
  broken[4] = -1.0;  // on 1 sigma is within
  EXPECT_TRUE(AllRuleViolations(broken).empty());
}

TEST(NelsonTests, EveryRuleHasAName) {
  for (int rule = 1; rule <= kNelsonRuleCount; ++rule)
    EXPECT_NE(NelsonRuleName(rule), "unknown rule") << rule;
  EXPECT_EQ(NelsonRuleName(9), "unknown rule");
}

TEST(IndividualsChart, LimitsFromTheFirstPointsAndAShiftAfterThem) {
  // A baseline of 10 points (moving ranges all 0.2), then a shift of +2 sigma held for 9 points.
  std::vector<double> values;
  for (int i = 0; i < 10; ++i) values.push_back(i % 2 == 0 ? 10.0 : 10.2);
  for (int i = 0; i < 9; ++i) values.push_back(i % 2 == 0 ? 10.45 : 10.55);
  ControlChartOptions options;
  options.baseline_count = 10;
  const IndividualsChart chart = BuildIndividualsChart(values, options);
  EXPECT_EQ(chart.baseline_points, 10);
  EXPECT_NEAR(chart.individuals.centre, 10.1, 1e-12);
  EXPECT_NEAR(chart.mr_centre, 0.2, 1e-12);
  EXPECT_NEAR(chart.individuals.sigma, 0.2 / 1.128, 1e-12);
  EXPECT_NEAR(chart.individuals.ucl, 10.1 + 3 * 0.2 / 1.128, 1e-12);
  EXPECT_NEAR(chart.mr_ucl, 3.267 * 0.2, 1e-12);
  // The baseline's own alternation (10 points) is below rule 4's 14; the shifted points are on
  // one side of the centre, with the last baseline point (10.2) before them: points 9 to 18.
  ExpectOnly(chart.violations, 2, Range(9, 18));
  // The jump from 10.2 to 10.45 is 0.25, within 3.267 x 0.2: no moving-range alarm.
  EXPECT_TRUE(chart.moving_range_beyond.empty());
}

TEST(IndividualsChart, ShortSeriesAndMovingRangeAlarm) {
  ControlChartOptions options;  // N = 20, only 6 points: all of them, flagged incomplete
  const IndividualsChart chart = BuildIndividualsChart({1.0, 1.1, 1.0, 1.1, 1.0, 3.0}, options);
  EXPECT_EQ(chart.baseline_points, 6);
  EXPECT_FALSE(chart.baseline_complete);
  // MRs 0.1 x4 and 2.0: MRbar 0.48, UCL 1.568: the last step is beyond.
  EXPECT_NEAR(chart.mr_centre, 0.48, 1e-12);
  EXPECT_EQ(chart.moving_range_beyond, std::vector<int>{5});
}

std::string ErrorOf(const std::vector<double>& values, const ControlChartOptions& options = {}) {
  try {
    BuildIndividualsChart(values, options);
  } catch (const InvalidInputError& e) {
    return e.what();
  }
  return "";
}

// Phase I with an assignable cause: the flagged point leaves the centre and both moving ranges
// it takes part in; it stays on the chart and is still tested. Values chosen so that each sum is
// read off: the other baseline points 10, 11, 10, 11, 10 | 11, 10, 11 around a spike of 40.
TEST(IndividualsChart, AssignableCausesLeaveTheBaseline) {
  const std::vector<double> values = {10.0, 11.0, 10.0, 11.0, 40.0, 10.0, 11.0, 10.0, 11.0, 10.0, 60.0};
  ControlChartOptions options;
  options.baseline_count = 10;
  const IndividualsChart all = BuildIndividualsChart(values, options);
  EXPECT_NEAR(all.individuals.centre, 134.0 / 10.0, 1e-12);
  EXPECT_NEAR(all.mr_centre, (3.0 + 29.0 + 30.0 + 4.0) / 9.0, 1e-12);  // spike-inflated

  options.assignable_causes = {4, 10};  // 10 lies beyond the baseline: no effect on the limits
  const IndividualsChart chart = BuildIndividualsChart(values, options);
  EXPECT_EQ(chart.baseline_span, 10);
  EXPECT_EQ(chart.baseline_points, 9);
  EXPECT_EQ(chart.baseline_excluded, std::vector<int>{4});
  EXPECT_EQ(chart.baseline_moving_ranges, 7);  // 9 less MR_4 and MR_5
  EXPECT_NEAR(chart.individuals.centre, 94.0 / 9.0, 1e-12);
  EXPECT_NEAR(chart.mr_centre, 7.0 / 7.0, 1e-12);
  EXPECT_NEAR(chart.individuals.sigma, 1.0 / 1.128, 1e-12);
  EXPECT_NEAR(chart.individuals.ucl, 94.0 / 9.0 + 3.0 / 1.128, 1e-12);
  EXPECT_LT(chart.individuals.ucl, all.individuals.ucl - 10.0);
  // The flagged points are still charted and tested: both break rule 1.
  bool spike = false, last = false;
  for (const RuleViolation& v : chart.violations) {
    spike |= v.rule == 1 && v.indices == std::vector<int>{4};
    last |= v.rule == 1 && v.indices == std::vector<int>{10};
  }
  EXPECT_TRUE(spike);
  EXPECT_TRUE(last);

  // Flags that leave no two baseline points in a row are refused with why.
  options.baseline_count = 3;
  options.assignable_causes = {1};
  EXPECT_THROW(BuildIndividualsChart(values, options), InvalidInputError);
  try {
    BuildIndividualsChart(values, options);
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("less the 1 with an assignable cause leave no two in a row"),
              std::string::npos)
        << e.what();
  }
}

TEST(IndividualsChart, Refusals) {
  EXPECT_NE(ErrorOf({1.0}).find("at least 2 values"), std::string::npos);
  EXPECT_NE(ErrorOf({1.0, std::nan(""), 2.0}).find("value 2 of the series is not a finite number"),
            std::string::npos);
  EXPECT_NE(ErrorOf({4.0, 4.0, 4.0, 5.0},
                    [] {
                      ControlChartOptions o;
                      o.baseline_count = 3;
                      return o;
                    }())
                .find("baseline values are all equal"),
            std::string::npos);
  ControlChartOptions bad;
  bad.frozen = FrozenBaseline{0.0, 0.0};
  EXPECT_NE(ErrorOf({1.0, 2.0}, bad).find("frozen baseline needs"), std::string::npos);
  bad = {};
  bad.baseline_count = 1;
  EXPECT_NE(bad.Check(), "");
  // Each rule's bound names its field, and the smallest accepted value passes.
  bad = {};
  bad.rule3_run = 2;
  EXPECT_EQ(bad.Check().rfind("rule3_run 2 must be >= 3", 0), 0u) << bad.Check();
  bad.rule3_run = 3;
  EXPECT_EQ(bad.Check(), "");
  bad = {};
  bad.rule5_points = 4;  // 4 of 3
  EXPECT_EQ(bad.CheckRules().rfind("rule5_window 3 must be >= 4", 0), 0u) << bad.CheckRules();
  bad = {};
  bad.rule6_points = 0;
  EXPECT_EQ(bad.Check().rfind("rule6_points 0 must be >= 1", 0), 0u) << bad.Check();
  bad = {};
  bad.rule7_run = 1;
  EXPECT_EQ(bad.Check().rfind("rule7_run 1 must be >= 2", 0), 0u) << bad.Check();
  bad = {};
  bad.rule8_run = 1;
  EXPECT_EQ(bad.Check().rfind("rule8_run 1 must be >= 2", 0), 0u) << bad.Check();
  bad.rule8_run = 2;
  EXPECT_EQ(bad.Check(), "");
  bad = {};
  bad.enabled_rules = {1, 9};
  EXPECT_NE(bad.Check().find("enabled rule 9"), std::string::npos);
  EXPECT_EQ(ControlChartOptions{}.Check(), "");
}

}  // namespace
}  // namespace rivet::core
