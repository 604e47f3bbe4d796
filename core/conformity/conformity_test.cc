// The decision rule at and around its boundaries, worked by hand: T = 100 um, U = 5 um.
#include "core/conformity/conformity.h"

#include <gtest/gtest.h>

namespace rivet::core {
namespace {

const Limits kBand{-100.0, 100.0};
const Limits kUpperOnly{std::nullopt, 100.0};

TEST(Conformity, Iso14253GuardBandsOfU) {
  const auto judge = [](double value_um) { return Judge(value_um, kBand, 5.0, DecisionRule::kIso14253); };
  EXPECT_EQ(judge(50.0), Conformity::kPass);
  EXPECT_EQ(judge(94.9), Conformity::kPass);
  EXPECT_EQ(judge(95.0), Conformity::kIndeterminate);  // strict: inside by more than U
  EXPECT_EQ(judge(100.0), Conformity::kIndeterminate);
  EXPECT_EQ(judge(105.0), Conformity::kIndeterminate);
  EXPECT_EQ(judge(105.1), Conformity::kFail);
  EXPECT_EQ(judge(-96.0), Conformity::kIndeterminate);  // within U of the lower limit
  EXPECT_EQ(judge(-105.1), Conformity::kFail);
  // One-sided (max |h|): no guard band at 0, where |h| ends.
  EXPECT_EQ(Judge(1.0, kUpperOnly, 5.0, DecisionRule::kIso14253), Conformity::kPass);
  EXPECT_EQ(Judge(96.0, kUpperOnly, 5.0, DecisionRule::kIso14253), Conformity::kIndeterminate);
}

TEST(Conformity, SimpleRuleIgnoresU) {
  EXPECT_EQ(Judge(100.0, kBand, 5.0, DecisionRule::kSimple), Conformity::kPass);
  EXPECT_EQ(Judge(100.01, kBand, 5.0, DecisionRule::kSimple), Conformity::kFail);
  EXPECT_EQ(Judge(-100.01, kBand, 5.0, DecisionRule::kSimple), Conformity::kFail);
}

// A rivet INCONCLUSIVE for another reason than its worst point (here inside by more than U) is
// not decided by the value; PASS and FAIL are.
TEST(Conformity, ValueDecidesVerdictOnlyWhereTheRuleGivesIt) {
  EXPECT_TRUE(ValueDecidesVerdict(Verdict::kPass, 30.0, 100.0, 5.0, DecisionRule::kIso14253));
  EXPECT_TRUE(ValueDecidesVerdict(Verdict::kFail, 130.0, 100.0, 5.0, DecisionRule::kIso14253));
  EXPECT_TRUE(ValueDecidesVerdict(Verdict::kInconclusive, 98.0, 100.0, 5.0, DecisionRule::kIso14253));
  EXPECT_FALSE(ValueDecidesVerdict(Verdict::kInconclusive, 30.0, 100.0, 5.0, DecisionRule::kIso14253));
  EXPECT_EQ(std::string(ConformityName(Conformity::kIndeterminate)), "INDETERMINATE");
}

}  // namespace
}  // namespace rivet::core
