// rivetctl's result display from the API's messages: the grid use, DEGRADED from the API's own
// flag, and the pattern offsets in px, with um where the conversion had the calibration's pitch.
#include <gtest/gtest.h>

#include "api/conversion.h"
#include "clients/cli/context_flags.h"

namespace rivet::client {
namespace {

core::MeasurementResult BlueOnly() {
  core::MeasurementResult result;
  result.verdict = core::Verdict::kPass;
  result.grids = core::GridUse::kBlueOnly;
  result.red.problem = "no grid in the red channel";
  result.blue.usable = true;
  result.blue.lattice_fitted = true;
  result.blue.pattern_offset_across_px = 0.25;
  result.blue.saturated_crossing_count = 4;
  return result;
}

TEST(ResultText, ADegradedResultIsFlaggedAndOffsetsComeInUmWithThePitch) {
  rivet::v1::MeasurementRecord record;
  api::ToProto(BlueOnly(), record.mutable_result(), 9.8);
  const rivet::v1::MeasurementResult& result = record.result();
  EXPECT_EQ(result.grids(), rivet::v1::MeasurementResult::BLUE_ONLY);
  EXPECT_TRUE(result.degraded());
  ASSERT_EQ(result.projectors_size(), 2);
  EXPECT_DOUBLE_EQ(result.projectors(1).pattern_offset_across_um(), 0.25 * 9.8);
  EXPECT_EQ(result.projectors(1).saturated_crossing_count(), 4);
  EXPECT_EQ(GridUseText(result), "grids blue only, DEGRADED (one grid, no red/blue cross-check)");
  EXPECT_EQ(PatternOffsetText(result.projectors(1)), "+0.250 px (+2.45 um)");
  EXPECT_EQ(PatternOffsetText(result.projectors(0)), "n/a (no lattice fitted)");
  const std::string line = RecordLine(record, false);
  EXPECT_NE(
      line.find("; grids blue only, DEGRADED (one grid, no red/blue cross-check); pattern offset across: "
                "red n/a (no lattice fitted), blue +0.250 px (+2.45 um)"),
      std::string::npos)
      << line;
}

TEST(ResultText, WithoutThePitchOffsetsArePxOnlyAndBothGridsAreNotDegraded) {
  core::MeasurementResult both = BlueOnly();
  both.grids = core::GridUse::kBoth;
  both.red.usable = true;
  rivet::v1::MeasurementResult result;
  api::ToProto(both, &result);
  EXPECT_FALSE(result.degraded());
  EXPECT_FALSE(result.projectors(1).has_pattern_offset_across_um());
  EXPECT_EQ(GridUseText(result), "grids both");
  EXPECT_EQ(PatternOffsetText(result.projectors(1)), "+0.250 px");
  for (const core::GridUse grids : {core::GridUse::kRedOnly, core::GridUse::kNone}) {
    both.grids = grids;
    rivet::v1::MeasurementResult other;
    api::ToProto(both, &other);
    EXPECT_EQ(other.degraded(), grids == core::GridUse::kRedOnly) << core::GridUseName(grids);
  }
}

}  // namespace
}  // namespace rivet::client
