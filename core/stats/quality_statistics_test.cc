// Which stored results make a gauge study's readings and a control chart's points: constructed
// rows where each rule (exclusion, naming, trial numbering, superseding, one point per aircraft)
// must apply, and the cases it must not.
#include "core/stats/quality_statistics.h"

#include <gtest/gtest.h>

#include "core/util/error.h"

namespace rivet::core {
namespace {

MeasurementSummary Row(const std::string& id, const std::string& rivet, const std::string& device,
                       std::int64_t at_us, double mean_um, const std::string& appraiser = "",
                       std::optional<int> trial = std::nullopt) {
  MeasurementSummary m;
  m.result_id = id;
  m.aircraft_serial = "MSN-1";
  m.part_number = "P-1";
  m.rivet_id = rivet;
  m.device_id = device;
  m.created_at_us = at_us;
  m.mean_height_um = mean_um;
  m.verdict = core::Verdict::kPass;
  m.rivet_point_count = 40;
  m.grids = core::GridUse::kBoth;
  m.tolerance_um = 100.0;
  m.study_id = "S";
  m.appraiser = appraiser;
  m.trial = trial;
  return m;
}

std::vector<std::string> Ids(const std::vector<StudyReading>& readings) {
  std::vector<std::string> ids;
  for (const StudyReading& r : readings) ids.push_back(r.measurement.result_id);
  return ids;
}

TEST(QualityExclusion, DegradedAndHeadlessResultsDoNotCount) {
  MeasurementSummary m = Row("a", "R1", "RH-1", 1, 5.0);
  EXPECT_FALSE(QualityExclusion(m));
  m.grids = core::GridUse::kRedOnly;
  EXPECT_EQ(QualityExclusion(m), ExclusionReason::kDegraded);
  m.grids = core::GridUse::kBlueOnly;
  EXPECT_EQ(QualityExclusion(m), ExclusionReason::kDegraded);
  m.grids = core::GridUse::kNone;
  m.verdict = core::Verdict::kInconclusive;
  m.rivet_point_count = 0;
  EXPECT_EQ(QualityExclusion(m), ExclusionReason::kNoHeight);
  // An INCONCLUSIVE result with a head (e.g. within the uncertainty of the limit) has a height.
  m.grids = core::GridUse::kBoth;
  m.rivet_point_count = 12;
  EXPECT_FALSE(QualityExclusion(m));
}

TEST(StudyReadings, TrialsFollowTheOrderOfCountedResultsAndAppraisersDefaultToTheDevice) {
  std::vector<MeasurementSummary> rows = {
      Row("1", "R1", "RH-A", 10, 1.0),
      Row("2", "R1", "RH-B", 11, 2.0),
      Row("3", "R1", "RH-A", 12, 3.0),  // R1 RH-A trial 2
      Row("4", "R2", "RH-A", 13, 4.0),
  };
  rows[2].grids = core::GridUse::kRedOnly;  // left out: R1 RH-A's second trial is the next one
  rows.push_back(Row("5", "R1", "RH-A", 14, 5.0));
  const StudyReadings study = AssembleStudyReadings(rows);
  EXPECT_EQ(Ids(study.readings), (std::vector<std::string>{"1", "5", "2", "4"}));
  EXPECT_EQ(study.readings[1].trial, 2);
  EXPECT_EQ(study.readings[1].appraiser, "RH-A");
  EXPECT_EQ(study.readings[2].appraiser, "RH-B");
  EXPECT_EQ(study.readings[0].part, "R1");  // one aircraft, one part number: the rivet id alone
  ASSERT_EQ(study.excluded.size(), 1u);
  EXPECT_EQ(study.excluded[0].measurement.result_id, "3");
  EXPECT_EQ(study.excluded[0].reason, ExclusionReason::kDegraded);
  EXPECT_EQ(study.common_tolerance_um, 100.0);
  const std::vector<core::GaugeMeasurement> values = study.GaugeMeasurements();
  ASSERT_EQ(values.size(), 4u);
  EXPECT_EQ(values[1].trial, 2);
  EXPECT_EQ(values[1].value, 5.0);
}

TEST(StudyReadings, ExplicitTrialsAreSupersededByALaterResultOfTheSameCell) {
  const std::vector<MeasurementSummary> rows = {
      Row("1", "R1", "RH-A", 10, 1.0, "pos-1", 1),
      Row("2", "R1", "RH-A", 11, 2.0, "pos-1", 2),
      Row("3", "R1", "RH-A", 12, 3.0, "pos-1", 1),  // re-did trial 1
      Row("4", "R1", "RH-A", 13, 4.0, "pos-2", 1),
  };
  const StudyReadings study = AssembleStudyReadings(rows);
  EXPECT_EQ(Ids(study.readings), (std::vector<std::string>{"3", "2", "4"}));
  EXPECT_EQ(study.readings[0].trial, 1);
  EXPECT_EQ(study.readings[2].appraiser, "pos-2");
  ASSERT_EQ(study.excluded.size(), 1u);
  EXPECT_EQ(study.excluded[0].measurement.result_id, "1");
  EXPECT_EQ(study.excluded[0].reason, ExclusionReason::kSuperseded);
}

TEST(StudyReadings, ACellMixingExplicitAndImplicitTrialsIsRefused) {
  const std::vector<MeasurementSummary> rows = {Row("1", "R1", "RH-A", 10, 1.0, "", 1),
                                                Row("2", "R1", "RH-A", 11, 2.0)};
  try {
    AssembleStudyReadings(rows);
    FAIL() << "mixed trials were accepted";
  } catch (const core::InvalidInputError& error) {
    EXPECT_NE(std::string(error.what()).find("part 'R1', appraiser 'RH-A'"), std::string::npos)
        << error.what();
  }
  // Other cells may use the other way.
  EXPECT_NO_THROW(
      AssembleStudyReadings({Row("1", "R1", "RH-A", 10, 1.0, "", 1), Row("2", "R2", "RH-A", 11, 2.0)}));
}

TEST(StudyReadings, PartsAcrossAircraftAreNamedInFullAndTolerancesMustAgree) {
  std::vector<MeasurementSummary> rows = {Row("1", "R1", "RH-A", 10, 1.0), Row("2", "R1", "RH-A", 11, 2.0)};
  rows[1].aircraft_serial = "MSN-2";
  rows[1].tolerance_um = 80.0;
  const StudyReadings study = AssembleStudyReadings(rows);
  ASSERT_EQ(study.readings.size(), 2u);
  EXPECT_EQ(study.readings[0].part, "MSN-1/P-1/R1");
  EXPECT_EQ(study.readings[1].part, "MSN-2/P-1/R1");
  EXPECT_EQ(study.readings[1].trial, 1);  // another rivet
  EXPECT_FALSE(study.common_tolerance_um);
}

TEST(ChartSeries, ARivetPositionHasOnePointPerAircraftItsLatestCountedResult) {
  std::vector<MeasurementSummary> rows = {Row("1", "R1", "RH-A", 10, 1.0), Row("2", "R1", "RH-A", 20, 2.0),
                                          Row("3", "R1", "RH-A", 30, 3.0), Row("4", "R1", "RH-A", 40, 4.0)};
  rows[0].aircraft_serial = "MSN-1";
  rows[1].aircraft_serial = "MSN-2";
  rows[2].aircraft_serial = "MSN-1";  // re-measured: replaces #1
  rows[3].aircraft_serial = "MSN-2";
  rows[3].grids = core::GridUse::kBlueOnly;  // degraded: MSN-2 keeps #2
  const ChartSeries series = AssembleChartSeries(rows, ChartSeriesKind::kRivetPosition);
  ASSERT_EQ(series.points.size(), 2u);
  EXPECT_EQ(series.points[0].result_id, "2");  // in the order they were measured
  EXPECT_EQ(series.points[1].result_id, "3");
  ASSERT_EQ(series.excluded.size(), 2u);
  EXPECT_EQ(series.excluded[0].measurement.result_id, "4");
  EXPECT_EQ(series.excluded[0].reason, ExclusionReason::kDegraded);
  EXPECT_EQ(series.excluded[1].measurement.result_id, "1");
  EXPECT_EQ(series.excluded[1].reason, ExclusionReason::kSuperseded);

  const ChartSeries device = AssembleChartSeries(rows, ChartSeriesKind::kDevice);
  ASSERT_EQ(device.points.size(), 3u);  // every counted result
  EXPECT_EQ(device.excluded.size(), 1u);
}

}  // namespace
}  // namespace rivet::core
