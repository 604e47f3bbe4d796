// StatisticsService's quality RPCs in process: a real RivetServer on a temporary SQLite file,
// results stored beforehand through the repository (constructed values, no frames to render),
// called through the generated stubs. Every bad request is INVALID_ARGUMENT with a message, data
// that make no study or chart is FAILED_PRECONDITION or NOT_FOUND, and what comes back is what
// core/stats computes from the stored values, degraded results left out by id.
#include <gtest/gtest.h>

#include <functional>

#include "core/stats/control_chart.h"
#include "core/stats/type1.h"
#include "rivet/v1/statistics.grpc.pb.h"
#include "server/server.h"
#include "storage/testing/test_records.h"
#include "tests/test_util.h"

namespace rivet::server {
namespace {

namespace v1 = rivet::v1;

class QualityServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerConfig config;
    config.listen_address = "127.0.0.1:0";
    config.database_path = (dir_.path() / "rivet.db").string();
    server_ = std::make_unique<RivetServer>(config);
    statistics_ = v1::StatisticsService::NewStub(server_->InProcessChannel());
    repository_ = storage::OpenSqliteRepository(config.database_path);
    repository_->AddCalibration(storage::testing::MakeCalibration("RH-1"), true,
                                storage::testing::kTestActor);
  }

  // A counted result (both grids, a head) of `rivet` on `serial`, stored now.
  std::string Store(const std::string& rivet, double mean_um, const std::string& study = "",
                    const std::string& appraiser = "", const std::string& serial = "MSN-1",
                    core::GridUse grids = core::GridUse::kBoth, double tolerance_um = 100.0) {
    ++count_;
    storage::MeasurementRecord r =
        storage::testing::MakeMeasurement(rng_, "res-" + std::to_string(count_), "RH-1", 1, count_, 0);
    r.created_at_us = 1'800'000'000'000'000 + count_;
    r.context.request_id.clear();
    r.context.aircraft_serial = serial;
    r.context.part_number = "P-1";
    r.context.rivet_id = rivet;
    r.context.study_id = study;
    r.context.appraiser = appraiser;
    r.result.grids = grids;
    r.result.verdict = core::Verdict::kPass;
    r.result.statistics.rivet_point_count = 40;
    r.result.statistics.mean_height_um = mean_um;
    r.result.tolerance_um = tolerance_um;
    return repository_->AddMeasurement(r, nullptr).record.result_id;
  }

  template <typename Request, typename Response, typename Call>
  grpc::Status Ask(Call call, const Request& request, Response* response) {
    grpc::ClientContext context;
    return ((*statistics_).*call)(&context, request, response);
  }

  grpc::Status Study(const v1::GetGaugeStudyRequest& request, v1::GaugeStudy* study) {
    return Ask(&v1::StatisticsService::Stub::GetGaugeStudy, request, study);
  }
  grpc::Status Chart(const v1::GetControlChartRequest& request, v1::ControlChart* chart) {
    return Ask(&v1::StatisticsService::Stub::GetControlChart, request, chart);
  }

  static void ExpectStatus(const grpc::Status& status, grpc::StatusCode code, const std::string& part) {
    EXPECT_EQ(status.error_code(), code) << status.error_message();
    EXPECT_NE(status.error_message().find(part), std::string::npos) << status.error_message();
  }

  rivet::testing::TempDir dir_;
  std::unique_ptr<RivetServer> server_;
  std::unique_ptr<v1::StatisticsService::Stub> statistics_;
  std::unique_ptr<storage::Repository> repository_;
  std::mt19937_64 rng_ = rivet::testing::MakeRng();
  int count_ = 0;
};

TEST_F(QualityServiceTest, GaugeStudyRequestsAreCheckedAndIncompleteStudiesNamed) {
  v1::GaugeStudy study;
  v1::GetGaugeStudyRequest request;
  ExpectStatus(Study(request, &study), grpc::StatusCode::INVALID_ARGUMENT, "study_id is required");
  request.set_study_id("S");
  request.set_tolerance_width_um(-1.0);
  ExpectStatus(Study(request, &study), grpc::StatusCode::INVALID_ARGUMENT,
               "tolerance_width_um must be a positive");
  request.clear_tolerance_width_um();
  request.set_interaction_pool_alpha(2.0);
  ExpectStatus(Study(request, &study), grpc::StatusCode::INVALID_ARGUMENT, "interaction_pool_alpha");
  request.clear_interaction_pool_alpha();
  ExpectStatus(Study(request, &study), grpc::StatusCode::NOT_FOUND,
               "no measurement is tagged with study_id 'S'");

  // Two rivets, two appraisers, two trials, but one trial of R2 by B was measured degraded.
  const double values[2][2][2] = {{{10.0, 10.4}, {10.9, 10.2}}, {{30.1, 29.6}, {30.5, 29.9}}};
  std::string degraded;
  for (int part = 0; part < 2; ++part) {
    for (int appraiser = 0; appraiser < 2; ++appraiser) {
      for (int trial = 0; trial < 2; ++trial) {
        const bool last = part == 1 && appraiser == 1 && trial == 1;
        const std::string id =
            Store(part == 0 ? "R1" : "R2", values[part][appraiser][trial], "S", appraiser == 0 ? "A" : "B",
                  "MSN-1", last ? core::GridUse::kRedOnly : core::GridUse::kBoth);
        if (last) degraded = id;
      }
    }
  }
  ExpectStatus(Study(request, &study), grpc::StatusCode::FAILED_PRECONDITION,
               "part 'R2', appraiser 'B', trial 2 is missing (1 of 8 cells missing)");
  ExpectStatus(Study(request, &study), grpc::StatusCode::FAILED_PRECONDITION,
               "; 1 result(s) were left out (1 degraded)");
  // Measured again: the study is complete, the degraded result listed as left out.
  Store("R2", values[1][1][1], "S", "B");
  ASSERT_TRUE(Study(request, &study).ok());
  EXPECT_EQ(study.parts(), 2);
  EXPECT_EQ(study.appraisers(), 2);
  EXPECT_EQ(study.trials(), 2);
  EXPECT_EQ(study.readings_size(), 8);
  EXPECT_EQ(study.tolerance_width_um(), 200.0);  // twice the results' tolerance
  ASSERT_EQ(study.excluded_size(), 1);
  EXPECT_EQ(study.excluded(0).result_id(), degraded);
  EXPECT_EQ(study.excluded(0).reason(), v1::DEGRADED);
  double sum = 0.0;
  for (const auto& reading : study.readings()) sum += reading.mean_height_um();
  EXPECT_NEAR(study.grand_mean_um(), sum / 8.0, 1e-12);
  EXPECT_TRUE(study.grr().has_percent_tolerance());
  EXPECT_EQ(study.interaction_pool_alpha(), 0.25);
  // Beside the ANOVA, the AIAG average-and-range method on the same readings: the cell ranges
  // 0.4, 0.7, 0.5, 0.6 average 0.55; appraiser averages 20.025 (A) and 20.375 (B); part averages
  // 10.375 and 30.025; EV = 0.55 K1(2 trials) = 0.55 x 0.8862.
  ASSERT_TRUE(study.has_range_method());
  const v1::GaugeRangeMethod& ranges = study.range_method();
  EXPECT_NEAR(ranges.average_range_um(), 0.55, 1e-12);
  EXPECT_NEAR(ranges.appraiser_average_difference_um(), 0.35, 1e-12);
  EXPECT_NEAR(ranges.part_average_range_um(), 19.65, 1e-12);
  EXPECT_EQ(ranges.k1(), 0.8862);
  EXPECT_NEAR(ranges.repeatability().sd_um(), 0.55 * 0.8862, 1e-12);
  EXPECT_TRUE(ranges.grr().has_percent_tolerance());
  EXPECT_NE(ranges.verdict(), v1::GAUGE_VERDICT_UNSPECIFIED);
  // The MLS intervals at the default 95 %, around the components they are of.
  EXPECT_EQ(study.intervals().confidence_level(), 0.95);
  EXPECT_EQ(study.intervals().repeatability_variance_um2().estimate(), study.repeatability().variance_um2());
  EXPECT_LT(study.intervals().repeatability_variance_um2().lower(), study.repeatability().variance_um2());
  EXPECT_GT(study.intervals().percent_grr().upper(), study.grr().percent_total_variation());
  request.set_confidence_level(1.5);
  ExpectStatus(Study(request, &study), grpc::StatusCode::INVALID_ARGUMENT, "confidence_level");
  request.clear_confidence_level();
  ASSERT_TRUE(Study(request, &study).ok());

  // Another result judged against another tolerance: the width must then be given.
  Store("R1", 10.1, "S", "A", "MSN-1", core::GridUse::kBoth, 80.0);
  ExpectStatus(Study(request, &study), grpc::StatusCode::FAILED_PRECONDITION, "give tolerance_width_um");
}

TEST_F(QualityServiceTest, Type1StudyIsTheCoresOnTheStoredValues) {
  std::vector<double> readings;
  for (int i = 0; i < 25; ++i) {
    readings.push_back(40.0 + 0.1 * ((i * 7) % 11 - 5));
    Store("REF", readings.back(), "T1");
  }
  v1::GetType1StudyRequest request;
  request.set_study_id("T1");
  v1::Type1Study study;
  ExpectStatus(Ask(&v1::StatisticsService::Stub::GetType1Study, request, &study),
               grpc::StatusCode::INVALID_ARGUMENT, "reference_um");
  request.set_reference_um(40.0);
  ASSERT_TRUE(Ask(&v1::StatisticsService::Stub::GetType1Study, request, &study).ok());
  const core::Type1StudyResult expected = core::AnalyseType1Study(readings, 40.0, 200.0);
  EXPECT_EQ(study.count(), 25);
  EXPECT_DOUBLE_EQ(study.cg(), expected.cg);
  EXPECT_DOUBLE_EQ(study.cgk(), expected.cgk);
  EXPECT_DOUBLE_EQ(study.bias_um(), expected.bias);
  EXPECT_EQ(study.part(), "REF");
  EXPECT_EQ(study.appraiser(), "RH-1");
  EXPECT_FALSE(study.has_percent_resolution());  // no resolution stated: not checked
  // The resolution check: 1 um of a 200 um tolerance width is 0.5 %, adequate; 12 um is 6 %, not.
  request.set_resolution_um(1.0);
  ASSERT_TRUE(Ask(&v1::StatisticsService::Stub::GetType1Study, request, &study).ok());
  EXPECT_DOUBLE_EQ(study.percent_resolution(), 0.5);
  EXPECT_TRUE(study.resolution_adequate());
  request.set_resolution_um(12.0);
  ASSERT_TRUE(Ask(&v1::StatisticsService::Stub::GetType1Study, request, &study).ok());
  EXPECT_FALSE(study.resolution_adequate());
  EXPECT_EQ(study.max_resolution_percent(), 5.0);
  request.set_resolution_um(-1.0);
  ExpectStatus(Ask(&v1::StatisticsService::Stub::GetType1Study, request, &study),
               grpc::StatusCode::INVALID_ARGUMENT, "resolution_um must be a positive");
  request.set_resolution_um(1.0);
  request.set_max_resolution_percent(0.0);
  ExpectStatus(Ask(&v1::StatisticsService::Stub::GetType1Study, request, &study),
               grpc::StatusCode::INVALID_ARGUMENT, "max_resolution_percent");
  request.clear_max_resolution_percent();
  Store("OTHER", 40.0, "T1");
  ExpectStatus(Ask(&v1::StatisticsService::Stub::GetType1Study, request, &study),
               grpc::StatusCode::FAILED_PRECONDITION, "one reference rivet measured by one appraiser");
}

TEST_F(QualityServiceTest, ControlChartRequestsAreCheckedAndViolationsNameTheirResults) {
  v1::ControlChart chart;
  v1::GetControlChartRequest request;
  ExpectStatus(Chart(request, &chart), grpc::StatusCode::INVALID_ARGUMENT, "name the series");
  request.set_rivet_id("R1");
  ExpectStatus(Chart(request, &chart), grpc::StatusCode::INVALID_ARGUMENT, "needs part_number with rivet_id");
  request.set_part_number("P-1");
  request.set_frozen_centre_um(0.0);
  ExpectStatus(Chart(request, &chart), grpc::StatusCode::INVALID_ARGUMENT, "needs both frozen_centre_um");
  request.set_frozen_sigma_um(0.0);
  ExpectStatus(Chart(request, &chart), grpc::StatusCode::INVALID_ARGUMENT,
               "frozen_sigma_um must be a positive");
  request.clear_frozen_centre_um();
  request.clear_frozen_sigma_um();
  ExpectStatus(Chart(request, &chart), grpc::StatusCode::NOT_FOUND, "no measurement of rivet R1 of part P-1");

  Store("R1", 10.0, "", "", "MSN-1");
  ExpectStatus(Chart(request, &chart), grpc::StatusCode::FAILED_PRECONDITION, "cannot be analysed");

  // Eleven aircraft; the ninth far off (rule 1), the last one measured degraded.
  const std::vector<double> heights = {10.0, 10.6, 9.7, 10.3, 9.9, 10.2, 9.8, 10.4, 25.0, 10.1};
  std::vector<std::string> ids;
  for (std::size_t i = 0; i < heights.size(); ++i) {
    ids.push_back(Store("R1", heights[i], "", "", "MSN-" + std::to_string(i + 2)));
  }
  const std::string degraded = Store("R1", 10.0, "", "", "MSN-20", core::GridUse::kBlueOnly);
  request.set_baseline_count(8);
  ASSERT_TRUE(Chart(request, &chart).ok());
  ASSERT_EQ(chart.points_size(), 11);  // MSN-1 and the ten
  ASSERT_EQ(chart.excluded_size(), 1);
  EXPECT_EQ(chart.excluded(0).result_id(), degraded);
  std::vector<double> values = {10.0};
  values.insert(values.end(), heights.begin(), heights.end());
  core::ControlChartOptions options;
  options.baseline_count = 8;
  const core::IndividualsChart expected = core::BuildIndividualsChart(values, options);
  EXPECT_DOUBLE_EQ(chart.ucl_um(), expected.individuals.ucl);
  EXPECT_EQ(chart.baseline_points(), 8);
  bool rule1 = false;
  for (const auto& violation : chart.violations()) {
    if (violation.rule() != 1) continue;
    rule1 = true;
    ASSERT_EQ(violation.result_ids_size(), 1);
    EXPECT_EQ(violation.result_ids(0), ids[8]);
  }
  EXPECT_TRUE(rule1);
  EXPECT_EQ(chart.points(9).result_id(), ids[8]);
  ASSERT_EQ(chart.points(9).rules_size(), 1);
  EXPECT_EQ(chart.points(9).rules(0), 1);
  EXPECT_TRUE(chart.points(9).moving_range_beyond());

  request.set_baseline_count(1);
  ExpectStatus(Chart(request, &chart), grpc::StatusCode::INVALID_ARGUMENT,
               "baseline_count 1 must be within 2..");
}

// The rules to run and their run lengths come from the request, are checked there (each field
// named), and the chart states what it applied.
TEST_F(QualityServiceTest, ControlChartRunsTheRulesAndRunLengthsAskedForAndSaysWhich) {
  // Against a frozen centre 0 and sigma 1, so that each run below can be read off the values.
  const std::vector<double> heights = {0.2, -0.3, 1.5, -1.6, 1.7, -1.4, 0.1, 2.5, 2.6, 0.0, 0.5, -0.5};
  std::vector<std::string> ids;
  for (std::size_t i = 0; i < heights.size(); ++i) {
    ids.push_back(Store("R7", heights[i], "", "", "MSN-" + std::to_string(i + 1)));
  }
  v1::GetControlChartRequest request;
  request.set_part_number("P-1");
  request.set_rivet_id("R7");
  request.set_frozen_centre_um(0.0);
  request.set_frozen_sigma_um(1.0);
  v1::ControlChart chart;
  ASSERT_TRUE(Chart(request, &chart).ok());
  // Unasked: Nelson's 1-4 at Nelson's lengths, stated; none of them fires here.
  EXPECT_EQ(std::vector<int>(chart.rules().enabled().begin(), chart.rules().enabled().end()),
            (std::vector<int>{1, 2, 3, 4}));
  EXPECT_EQ(chart.rules().rule2_run(), 9);
  EXPECT_EQ(chart.rules().rule5_window(), 3);
  EXPECT_EQ(chart.rules().rule8_run(), 8);
  EXPECT_EQ(chart.violations_size(), 0);

  // 5-8 at Nelson's lengths: only the two points beyond 2 sigma (rule 5).
  for (const int rule : {5, 6, 7, 8}) request.mutable_rules()->add_enabled(rule);
  ASSERT_TRUE(Chart(request, &chart).ok());
  ASSERT_EQ(chart.violations_size(), 1);
  EXPECT_EQ(chart.violations(0).rule(), 5);
  EXPECT_EQ(std::vector<std::string>(chart.violations(0).result_ids().begin(),
                                     chart.violations(0).result_ids().end()),
            (std::vector<std::string>{ids[7], ids[8]}));

  // Shorter runs: 2 of 3 beyond 1 sigma (6), 3 within (7), 4 beyond either side (8).
  request.mutable_rules()->set_rule6_points(2);
  request.mutable_rules()->set_rule6_window(3);
  request.mutable_rules()->set_rule7_run(3);
  request.mutable_rules()->set_rule8_run(4);
  ASSERT_TRUE(Chart(request, &chart).ok());
  const std::vector<std::pair<int, std::vector<int>>> expected = {
      {6, {2, 3, 4}}, {8, {2, 3, 4, 5}}, {6, {3, 4, 5}}, {5, {7, 8}}, {6, {7, 8}}, {7, {9, 10, 11}}};
  ASSERT_EQ(chart.violations_size(), static_cast<int>(expected.size()));
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const v1::RuleViolation& v = chart.violations(static_cast<int>(i));
    EXPECT_EQ(v.rule(), expected[i].first) << i;
    std::vector<std::string> want;
    for (const int index : expected[i].second) want.push_back(ids[static_cast<std::size_t>(index)]);
    EXPECT_EQ(std::vector<std::string>(v.result_ids().begin(), v.result_ids().end()), want) << i;
  }
  EXPECT_EQ(chart.rules().rule6_points(), 2);
  EXPECT_EQ(chart.rules().rule6_window(), 3);
  EXPECT_EQ(chart.rules().rule7_run(), 3);
  EXPECT_EQ(chart.rules().rule8_run(), 4);
  EXPECT_EQ(chart.rules().rule2_run(), 9);  // not asked: Nelson's
  EXPECT_EQ(std::vector<int>(chart.points(4).rules().begin(), chart.points(4).rules().end()),
            (std::vector<int>{6, 8}));

  // Each bad field is INVALID_ARGUMENT naming it.
  const auto refused = [&](const std::function<void(v1::NelsonRules&)>& change, const std::string& message) {
    v1::GetControlChartRequest bad = request;
    change(*bad.mutable_rules());
    ExpectStatus(Chart(bad, &chart), grpc::StatusCode::INVALID_ARGUMENT, message);
  };
  refused([](v1::NelsonRules& r) { r.set_rule2_run(1); }, "rules.rule2_run 1 must be >= 2");
  refused([](v1::NelsonRules& r) { r.set_rule3_run(2); }, "rules.rule3_run 2 must be >= 3");
  refused([](v1::NelsonRules& r) { r.set_rule6_window(1); }, "rules.rule6_window 1 must be >= 2");
  refused([](v1::NelsonRules& r) { r.set_rule8_run(-4); }, "rules.rule8_run -4 must be >= 2");
  refused([](v1::NelsonRules& r) { r.add_enabled(9); }, "rules.enabled rule 9 is not one of Nelson's tests");
  refused([](v1::NelsonRules& r) { r.add_enabled(0); }, "rules.enabled rule 0 is not one of Nelson's tests");
  refused([](v1::NelsonRules& r) { r.add_enabled(5); }, "rules.enabled names rule 5 twice");
}

// A flagged point leaves the Phase I limits (its moving ranges too), is still charted and marked;
// a withdrawal is a record of its own that brings it back. Bad flags store nothing.
TEST_F(QualityServiceTest, AssignableCausesLeaveThePhaseOneLimitsAndAreStatedPerPoint) {
  const std::vector<double> heights = {10.0, 11.0, 10.0, 11.0, 40.0, 10.0, 11.0, 10.0, 11.0, 10.0};
  std::vector<std::string> ids;
  for (std::size_t i = 0; i < heights.size(); ++i) {
    ids.push_back(Store("R5", heights[i], "", "", "MSN-" + std::to_string(i + 1)));
  }
  const auto flag = [&](const std::string& id, const std::string& reason, bool withdraw,
                        v1::AssignableCause* stored) {
    v1::FlagAssignableCauseRequest request;
    request.set_result_id(id);
    request.set_reason(reason);
    request.set_withdraw(withdraw);
    return Ask(&v1::StatisticsService::Stub::FlagAssignableCause, request, stored);
  };
  v1::AssignableCause stored;
  ExpectStatus(flag(ids[4], "", false, &stored), grpc::StatusCode::INVALID_ARGUMENT, "reason is required");
  ExpectStatus(flag("", "x", false, &stored), grpc::StatusCode::INVALID_ARGUMENT, "result_id is required");
  ExpectStatus(flag("res-none", "worn nosepiece", false, &stored), grpc::StatusCode::NOT_FOUND,
               "no measurement has result id 'res-none'");
  EXPECT_TRUE(repository_->ListAssignableCauses(ids[4]).empty());

  v1::GetControlChartRequest request;
  request.set_part_number("P-1");
  request.set_rivet_id("R5");
  request.set_baseline_count(10);
  v1::ControlChart chart;
  ASSERT_TRUE(Chart(request, &chart).ok());
  EXPECT_EQ(chart.baseline_points(), 10);
  EXPECT_EQ(chart.baseline_excluded(), 0);
  EXPECT_NEAR(chart.centre_um(), 134.0 / 10.0, 1e-9);

  ASSERT_TRUE(flag(ids[4], "rivet gun pressure low", false, &stored).ok());
  EXPECT_TRUE(stored.flagged());
  EXPECT_EQ(stored.device_id(), "RH-1");
  EXPECT_FALSE(stored.flagged_by().empty());
  ASSERT_TRUE(Chart(request, &chart).ok());
  EXPECT_EQ(chart.baseline_points(), 9);
  EXPECT_EQ(chart.baseline_excluded(), 1);
  EXPECT_NEAR(chart.centre_um(), 94.0 / 9.0, 1e-9);
  EXPECT_NEAR(chart.mr_centre_um(), 1.0, 1e-9);  // the seven ranges between 10s and 11s
  ASSERT_EQ(chart.points_size(), 10);
  EXPECT_EQ(chart.points(4).result_id(), ids[4]);
  EXPECT_TRUE(chart.points(4).assignable_cause().flagged());
  EXPECT_EQ(chart.points(4).assignable_cause().reason(), "rivet gun pressure low");
  EXPECT_FALSE(chart.points(4).baseline());
  EXPECT_TRUE(chart.points(3).baseline());
  EXPECT_FALSE(chart.points(3).has_assignable_cause());
  ASSERT_FALSE(chart.points(4).rules().empty());  // still tested: beyond the tighter limits
  EXPECT_EQ(chart.points(4).rules(0), 1);

  // Withdrawn: a second record; the chart is as before the flag, the point says why.
  ASSERT_TRUE(flag(ids[4], "pressure log was fine", true, &stored).ok());
  EXPECT_FALSE(stored.flagged());
  ASSERT_TRUE(Chart(request, &chart).ok());
  EXPECT_EQ(chart.baseline_points(), 10);
  EXPECT_EQ(chart.baseline_excluded(), 0);
  EXPECT_NEAR(chart.centre_um(), 134.0 / 10.0, 1e-9);
  EXPECT_TRUE(chart.points(4).baseline());
  EXPECT_FALSE(chart.points(4).assignable_cause().flagged());
  EXPECT_EQ(chart.points(4).assignable_cause().reason(), "pressure log was fine");
  EXPECT_EQ(repository_->ListAssignableCauses(ids[4]).size(), 2u);
}

// The interim checks of a head on their own chart: one point per stored check, its bias; a check
// whose frames did not measure the artefact (no bias) left out and counted.
TEST_F(QualityServiceTest, InterimChecksOfADeviceAreChartedByTheirBias) {
  const std::vector<double> biases = {0.4, -0.2, 0.1, 0.3, -0.1, 0.2, 0.0, 4.5};
  std::vector<std::int64_t> check_ids;
  const auto add_check = [&](double bias_um, bool measured) {
    storage::DeviceCheckRecord check;
    check.device_id = "RH-1";
    check.calibration_version = 1;
    check.artefact_id = "STEP-7";
    check.certified_height_um = 100.0;
    check.certified_uncertainty_um = 0.5;
    check.frame_count = 3;
    check.measured_height_um = measured ? 100.0 + bias_um : 0.0;
    check.bias_um = measured ? bias_um : 0.0;
    check.mpe_um = 5.0;
    check.max_abs_error_um = std::abs(bias_um);
    check.passed = measured;
    check.reason = measured ? "within" : "frame 2: not measured with both grids (red)";
    check.checked_by = "cn:operator-1";
    return repository_->AddDeviceCheck(check).check_id;
  };
  for (std::size_t i = 0; i < biases.size(); ++i) {
    check_ids.push_back(add_check(biases[i], true));
    if (i == 2) add_check(0.0, false);
  }
  v1::GetControlChartRequest request;
  request.set_device_id("RH-1");
  request.set_interim_checks(true);
  request.set_baseline_count(7);
  v1::ControlChart chart;
  ASSERT_TRUE(Chart(request, &chart).ok());
  ASSERT_EQ(chart.points_size(), 8);
  EXPECT_EQ(chart.checks_left_out(), 1);
  core::ControlChartOptions options;
  options.baseline_count = 7;
  const core::IndividualsChart expected = core::BuildIndividualsChart(biases, options);
  EXPECT_DOUBLE_EQ(chart.centre_um(), expected.individuals.centre);
  EXPECT_DOUBLE_EQ(chart.ucl_um(), expected.individuals.ucl);
  for (int i = 0; i < chart.points_size(); ++i) {
    EXPECT_EQ(chart.points(i).check_id(), check_ids[static_cast<std::size_t>(i)]) << i;  // oldest first
    EXPECT_EQ(chart.points(i).value_um(), biases[static_cast<std::size_t>(i)]) << i;
    EXPECT_TRUE(chart.points(i).result_id().empty());
  }
  // The drifted last check breaks rule 1, named by its check id.
  ASSERT_FALSE(chart.violations().empty());
  EXPECT_EQ(chart.violations(0).rule(), 1);
  ASSERT_EQ(chart.violations(0).check_ids_size(), 1);
  EXPECT_EQ(chart.violations(0).check_ids(0), check_ids.back());
  EXPECT_EQ(chart.violations(0).result_ids_size(), 0);

  request.set_part_number("P-1");
  ExpectStatus(Chart(request, &chart), grpc::StatusCode::INVALID_ARGUMENT, "leave part_number empty");
  request.clear_part_number();
  request.set_device_id("RH-none");
  ExpectStatus(Chart(request, &chart), grpc::StatusCode::NOT_FOUND, "no interim check of device RH-none");
}

}  // namespace
}  // namespace rivet::server
