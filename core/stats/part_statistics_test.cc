// ComputePartStatistics against values worked out by hand from a small part: seven measurements
// of five rivets on two aircraft, one rivet re-measured after rework, one without a head.
#include "core/stats/part_statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

namespace rivet::core {
namespace {

using core::Verdict;

MeasurementSummary Row(const std::string& result_id, const std::string& serial, const std::string& rivet,
                       std::int64_t created_at_us, const std::string& device, int version, Verdict verdict,
                       double mean_um, double max_abs_um, double oot_pct, int points,
                       double tolerance_um = 80.0) {
  MeasurementSummary m;
  m.result_id = result_id;
  m.aircraft_serial = serial;
  m.rivet_id = rivet;
  m.created_at_us = created_at_us;
  m.device_id = device;
  m.calibration_version = version;
  m.verdict = verdict;
  m.mean_height_um = mean_um;
  m.max_abs_height_um = max_abs_um;
  m.out_of_tolerance_pct = oot_pct;
  m.rivet_point_count = points;
  m.tolerance_um = tolerance_um;
  return m;
}

// #1 is MSN-1 R-1 before rework, #2 the same rivet after; #7 is older than #6 though given after
// it; #4 found no head; #2 is the latest of all and carries the tolerance of 100 um.
std::vector<MeasurementSummary> Part() {
  return {
      Row("m1", "MSN-1", "R-1", 100, "RH-A", 1, Verdict::kFail, 120.0, 150.0, 60.0, 50),
      Row("m2", "MSN-1", "R-1", 500, "RH-A", 2, Verdict::kPass, 10.0, 30.0, 0.0, 40, 100.0),
      Row("m3", "MSN-1", "R-2", 200, "RH-A", 1, Verdict::kPass, -20.0, 40.0, 10.0, 50),
      Row("m4", "MSN-1", "R-3", 300, "RH-B", 1, Verdict::kInconclusive, 0.0, 0.0, 0.0, 0),
      Row("m5", "MSN-2", "R-1", 400, "RH-B", 1, Verdict::kPass, 30.0, 70.0, 20.0, 25),
      Row("m6", "MSN-2", "R-2", 250, "RH-A", 10, Verdict::kFail, -70.0, 130.0, 40.0, 75),
      Row("m7", "MSN-2", "R-2", 150, "RH-A", 2, Verdict::kPass, 50.0, 60.0, 5.0, 60),
  };
}

// By hand: current heights 10, -20, 30, -70 (R-3 has none). Mean -12.5; deviations 22.5, -7.5,
// 42.5, -57.5, squares summing to 5675, so s = sqrt(5675 / 3).
const double kMean = -12.5;
const double kStddev = std::sqrt(5675.0 / 3.0);

TEST(PartStatistics, CountsRivetsByTheirLatestMeasurement) {
  const PartStatistics stats = ComputePartStatistics("P-1", Part(), {});
  EXPECT_EQ(stats.part_number, "P-1");
  EXPECT_EQ(stats.tolerance_um, 100.0);  // the latest measurement's (m2), not the others' 80
  EXPECT_EQ(stats.rivets_measured, 5);
  EXPECT_EQ(stats.current.pass, 3);          // m2, m3, m5
  EXPECT_EQ(stats.current.fail, 1);          // m6
  EXPECT_EQ(stats.current.inconclusive, 1);  // m4
  EXPECT_EQ(stats.all.pass, 4);
  EXPECT_EQ(stats.all.fail, 2);
  EXPECT_EQ(stats.all.inconclusive, 1);
  EXPECT_EQ(stats.all.total(), 7);
  ASSERT_EQ(stats.rivets.size(), 5u);
  const std::vector<std::string> current = {"m2", "m3", "m4", "m5", "m6"};  // by serial, then rivet
  for (std::size_t i = 0; i < current.size(); ++i) EXPECT_EQ(stats.rivets[i].result_id, current[i]);
}

TEST(PartStatistics, HeightSummaryAndCapabilityByHand) {
  const PartStatistics stats = ComputePartStatistics("P-1", Part(), {});
  const HeightSummary& h = stats.mean_height;
  EXPECT_EQ(h.count, 4);
  EXPECT_DOUBLE_EQ(h.mean_um, kMean);
  EXPECT_DOUBLE_EQ(h.stddev_um, kStddev);
  EXPECT_EQ(h.min_um, -70.0);
  EXPECT_EQ(h.max_um, 30.0);
  // Type 7 on -70, -20, 10, 30: h = 3 p. p05: -70 + 0.15 * 50; p50: -20 + 0.5 * 30; p95: 10 + 0.85 * 20.
  EXPECT_DOUBLE_EQ(h.p05_um, -62.5);
  EXPECT_DOUBLE_EQ(h.p50_um, -5.0);
  EXPECT_DOUBLE_EQ(h.p95_um, 27.0);
  // Pp / Ppk from the overall s; Cp / Cpk from the sigma pooled within aircraft: MSN-1 has -20,
  // 10 (squares 450 about -5), MSN-2 -70, 30 (5000 about -20); d = 2, c4(3) = 0.886227.
  const Capability& c = stats.capability;
  ASSERT_TRUE(c.pp.defined && c.cp.defined);
  EXPECT_EQ(c.sample_size, 4);
  EXPECT_DOUBLE_EQ(c.pp.value, 200.0 / (6.0 * kStddev));
  EXPECT_DOUBLE_EQ(c.ppk.value, 87.5 / (3.0 * kStddev));  // min(100 + 12.5, 100 - 12.5) = 87.5
  EXPECT_NEAR(c.pp.value, 0.7664, 1e-4);
  EXPECT_EQ(c.within_method, WithinSigmaMethod::kPooledSubgroups);
  EXPECT_NEAR(c.within_sigma_um, std::sqrt(5450.0 / 2.0) / 0.886227, 1e-4);
  EXPECT_NEAR(c.cpk.value, 87.5 / (3.0 * c.within_sigma_um), 1e-12);
  // are on both aircraft: MSN-2's R-2 (-70) was measured before MSN-1's (-20).
  ASSERT_EQ(stats.by_rivet_position.size(), 2u);
  EXPECT_EQ(stats.by_rivet_position[1].rivet_id, "R-2");
  EXPECT_NEAR(stats.by_rivet_position[1].capability.within_sigma_um, 50.0 / 1.128, 1e-12);
  // RH-B: m4 has no head, m5 alone has a height: one value, nothing to say.
  ASSERT_EQ(stats.by_device.size(), 2u);
  EXPECT_EQ(stats.by_device[1].capability.sample_size, 1);
  EXPECT_FALSE(stats.by_device[1].capability.pp.defined);
  // Points beyond tolerance of the current rivets: 0 of 40, 5 of 50, 5 of 25, 30 of 75.
  EXPECT_DOUBLE_EQ(stats.out_of_tolerance_points_pct, 100.0 * 40.0 / 190.0);
}

TEST(PartStatistics, HistogramOverOneAndAHalfTolerances) {
  const PartStatistics stats = ComputePartStatistics("P-1", Part(), {});
  // T = 100: 20 bins of 15 um from -150. 10 -> [0, 15) bin 10; -20 -> [-30, -15) bin 8;
  // 30 -> [30, 45) bin 12 (a lower edge belongs to its bin); -70 -> [-75, -60) bin 5.
  ASSERT_EQ(stats.histogram.edges_um.size(), 21u);
  EXPECT_EQ(stats.histogram.edges_um.front(), -150.0);
  EXPECT_EQ(stats.histogram.edges_um[1], -135.0);
  EXPECT_EQ(stats.histogram.edges_um.back(), 150.0);
  std::vector<int> expected(20, 0);
  expected[10] = expected[8] = expected[12] = expected[5] = 1;
  EXPECT_EQ(stats.histogram.counts, expected);
  EXPECT_EQ(stats.histogram.underflow, 0);
  EXPECT_EQ(stats.histogram.overflow, 0);

  // T = 20, 4 bins: edges -30, -15, 0, 15, 30. -20 bin 0, 10 bin 2, 30 the closed top of bin 3,
  // -70 below.
  PartStatisticsOptions options;
  options.tolerance_um = 20.0;
  options.histogram_bins = 4;
  const PartStatistics narrow = ComputePartStatistics("P-1", Part(), options);
  EXPECT_EQ(narrow.tolerance_um, 20.0);
  EXPECT_EQ(narrow.histogram.edges_um, (std::vector<double>{-30.0, -15.0, 0.0, 15.0, 30.0}));
  EXPECT_EQ(narrow.histogram.counts, (std::vector<int>{1, 0, 1, 1}));
  EXPECT_EQ(narrow.histogram.underflow, 1);
  EXPECT_EQ(narrow.histogram.overflow, 0);
  EXPECT_DOUBLE_EQ(narrow.capability.pp.value, 40.0 / (6.0 * kStddev));
  EXPECT_DOUBLE_EQ(narrow.capability.ppk.value, 7.5 / (3.0 * kStddev));  // min(20 + 12.5, 20 - 12.5)

  // T = 10: [-15, 15]; 30 above, -20 and -70 below, 10 in [7.5, 15].
  options.tolerance_um = 10.0;
  const PartStatistics tight = ComputePartStatistics("P-1", Part(), options);
  EXPECT_EQ(tight.histogram.counts, (std::vector<int>{0, 0, 0, 1}));
  EXPECT_EQ(tight.histogram.underflow, 2);
  EXPECT_EQ(tight.histogram.overflow, 1);
  EXPECT_LT(tight.capability.ppk.value, 0.0);  // the mean is outside the band
  EXPECT_LT(tight.capability.cpk.value, 0.0);
}

TEST(PartStatistics, WorstRivetsHaveTheLargestMaxHeight) {
  PartStatisticsOptions options;
  options.worst_count = 2;
  const PartStatistics stats = ComputePartStatistics("P-1", Part(), options);
  // Current |max|: m6 130, m5 70, m3 40, m2 30; m4 has no head and is not ranked.
  ASSERT_EQ(stats.worst.size(), 2u);
  EXPECT_EQ(stats.worst[0].result_id, "m6");
  EXPECT_EQ(stats.worst[1].result_id, "m5");
  options.worst_count = 10;
  EXPECT_EQ(ComputePartStatistics("P-1", Part(), options).worst.size(), 4u);
}

TEST(PartStatistics, BreakdownsByCalibrationAndDevice) {
  const PartStatistics stats = ComputePartStatistics("P-1", Part(), {});
  ASSERT_EQ(stats.by_calibration.size(), 4u);
  // Device, then version as a number: v10 after v2.
  EXPECT_EQ(stats.by_calibration[0].key, "RH-A v1");
  EXPECT_EQ(stats.by_calibration[1].key, "RH-A v2");
  EXPECT_EQ(stats.by_calibration[2].key, "RH-A v10");
  EXPECT_EQ(stats.by_calibration[3].key, "RH-B v1");
  const Breakdown& v1 = stats.by_calibration[0];  // m1 FAIL 120, m3 PASS -20
  EXPECT_EQ(v1.measurements.pass, 1);
  EXPECT_EQ(v1.measurements.fail, 1);
  EXPECT_EQ(v1.mean_height.count, 2);
  EXPECT_DOUBLE_EQ(v1.mean_height.mean_um, 50.0);
  EXPECT_DOUBLE_EQ(v1.mean_height.stddev_um, std::sqrt(70.0 * 70.0 * 2.0));
  EXPECT_DOUBLE_EQ(v1.mean_height.p50_um, 50.0);
  const Breakdown& b1 = stats.by_calibration[3];  // m4 no head, m5 PASS 30
  EXPECT_EQ(b1.measurements.inconclusive, 1);
  EXPECT_EQ(b1.measurements.pass, 1);
  EXPECT_EQ(b1.mean_height.count, 1);
  EXPECT_EQ(b1.mean_height.p05_um, 30.0);
  EXPECT_EQ(b1.mean_height.stddev_um, 0.0);

  ASSERT_EQ(stats.by_device.size(), 2u);
  EXPECT_EQ(stats.by_device[0].key, "RH-A");  // m1, m2, m3, m6, m7
  EXPECT_EQ(stats.by_device[0].measurements.pass, 3);
  EXPECT_EQ(stats.by_device[0].measurements.fail, 2);
  EXPECT_DOUBLE_EQ(stats.by_device[0].mean_height.mean_um, (120.0 + 10.0 - 20.0 - 70.0 + 50.0) / 5.0);
  EXPECT_EQ(stats.by_device[1].key, "RH-B");
  EXPECT_EQ(stats.by_device[1].measurements.total(), 2);
}

// One grid only is degraded; no grid (m4, no head found) is not a measurement to degrade.
TEST(PartStatistics, DegradedResultsAreCountedPerRivetMeasurementAndBreakdown) {
  std::vector<MeasurementSummary> rows = Part();
  const std::map<std::string, core::GridUse> grids = {
      {"m1", core::GridUse::kRedOnly}, {"m2", core::GridUse::kBoth}, {"m3", core::GridUse::kBoth},
      {"m4", core::GridUse::kNone},    {"m5", core::GridUse::kBoth}, {"m6", core::GridUse::kBlueOnly},
      {"m7", core::GridUse::kRedOnly}};
  for (MeasurementSummary& row : rows) row.grids = grids.at(row.result_id);
  const PartStatistics stats = ComputePartStatistics("P-1", rows, {});
  EXPECT_EQ(stats.degraded_measurements, 3);  // m1, m6, m7
  EXPECT_EQ(stats.degraded_rivets, 1);        // MSN-2 R-2 (m6); MSN-1 R-1 was re-measured on both (m2)
  ASSERT_EQ(stats.rivets.size(), 5u);
  EXPECT_EQ(stats.rivets[4].result_id, "m6");
  EXPECT_EQ(stats.rivets[4].grids, core::GridUse::kBlueOnly);  // each rivet's row says which
  std::vector<int> by_calibration;
  for (const Breakdown& b : stats.by_calibration) by_calibration.push_back(b.degraded_measurements);
  EXPECT_EQ(by_calibration, (std::vector<int>{1, 1, 1, 0}));  // RH-A v1: m1; v2: m7; v10: m6; RH-B v1
  ASSERT_EQ(stats.by_device.size(), 2u);
  EXPECT_EQ(stats.by_device[0].degraded_measurements, 3);
  EXPECT_EQ(stats.by_device[1].degraded_measurements, 0);

  EXPECT_FALSE(core::IsDegraded(core::GridUse::kNone));
  EXPECT_FALSE(core::IsDegraded(core::GridUse::kBoth));
  EXPECT_TRUE(core::IsDegraded(core::GridUse::kRedOnly));
  EXPECT_TRUE(core::IsDegraded(core::GridUse::kBlueOnly));
  EXPECT_EQ(ComputePartStatistics("P-1", Part(), {}).degraded_measurements, 0);  // kNone by default
}

TEST(PartStatistics, InputOrderDoesNotMatter) {
  std::vector<MeasurementSummary> rows = Part();
  // A second measurement of MSN-1 R-2 at the very microsecond of m3: the larger id is current.
  rows.push_back(Row("m3b", "MSN-1", "R-2", 200, "RH-A", 1, Verdict::kFail, -90.0, 95.0, 50.0, 50));
  std::vector<MeasurementSummary> reversed(rows.rbegin(), rows.rend());
  const PartStatistics a = ComputePartStatistics("P-1", rows, {});
  const PartStatistics b = ComputePartStatistics("P-1", reversed, {});
  EXPECT_EQ(a.rivets[1].result_id, "m3b");
  EXPECT_EQ(b.rivets[1].result_id, "m3b");
  EXPECT_EQ(a.mean_height.mean_um, b.mean_height.mean_um);
  EXPECT_EQ(a.histogram.counts, b.histogram.counts);
}

TEST(PartStatistics, TooFewHeightsLeaveCapabilityUndefined) {
  const PartStatistics empty = ComputePartStatistics("P-9", {}, {});
  EXPECT_EQ(empty.rivets_measured, 0);
  EXPECT_EQ(empty.mean_height.count, 0);
  EXPECT_FALSE(empty.capability.pp.defined);
  EXPECT_FALSE(empty.capability.cp.defined);
  EXPECT_TRUE(empty.histogram.counts.empty());  // no tolerance to bin against
  EXPECT_EQ(empty.out_of_tolerance_points_pct, 0.0);

  const std::vector<MeasurementSummary> one = {
      Row("a", "S", "R-1", 1, "D", 1, Verdict::kPass, 5.0, 9.0, 0, 30)};
  const PartStatistics single = ComputePartStatistics("P-9", one, {});
  EXPECT_FALSE(single.capability.pp.defined);
  EXPECT_FALSE(single.capability.cpk.defined);
  EXPECT_EQ(single.mean_height.p05_um, 5.0);
  EXPECT_EQ(single.mean_height.p95_um, 5.0);
  EXPECT_EQ(single.histogram.counts.size(), 20u);

  std::vector<MeasurementSummary> equal = one;
  equal.push_back(Row("b", "S", "R-2", 2, "D", 1, Verdict::kPass, 5.0, 9.0, 0, 30));
  EXPECT_FALSE(ComputePartStatistics("P-9", equal, {}).capability.pp.defined);  // s == 0
}

TEST(PartStatistics, BadOptionsAreInvalid) {
  PartStatisticsOptions options;
  options.histogram_bins = 0;
  EXPECT_THROW(ComputePartStatistics("P-1", Part(), options), std::invalid_argument);
  options = {};
  options.worst_count = -1;
  EXPECT_THROW(ComputePartStatistics("P-1", Part(), options), std::invalid_argument);
  options = {};
  options.tolerance_um = std::nan("");
  EXPECT_THROW(ComputePartStatistics("P-1", Part(), options), std::invalid_argument);
}

}  // namespace
}  // namespace rivet::core
