// Interim checks in storage (migration 8), on both backends (a real SQLite file, a real
// PostgreSQL server): settings append-only with the
// latest in force, checks immutable and newest first, both refused for unknown calibrations, and
// unverified measurements kept and listed but left out of every statistics query.
#include <gtest/gtest.h>

#include "core/stats/quality_statistics.h"
#include "storage/testing/backend_test.h"
#include "storage/testing/test_records.h"
#include "tests/test_util.h"

namespace rivet::storage {
namespace {

using testing::MakeCalibration;
using testing::MakeMeasurement;

class DeviceCheckStoreTest : public testing::BackendTest {
 protected:
  void SetUp() override {
    BackendTest::SetUp();
    if (IsSkipped()) return;
    repository_ = db_->Open();
    repository_->AddCalibration(MakeCalibration("RH-0001"), true, testing::kTestActor);
  }

  static DeviceCheckSetting Setting(std::int64_t interval_s, double mpe_um) {
    DeviceCheckSetting setting;
    setting.device_id = "RH-0001";
    setting.interval_s = interval_s;
    setting.mpe_um = mpe_um;
    setting.artefact_id = "STEP-7";
    setting.certified_height_um = 100.0;
    setting.certified_uncertainty_um = 0.5;
    setting.set_by = "cn:qa-admin";
    return setting;
  }

  static DeviceCheckRecord Check(bool passed, double bias_um) {
    DeviceCheckRecord check;
    check.device_id = "RH-0001";
    check.calibration_version = 1;
    check.artefact_id = "STEP-7";
    check.certified_height_um = 100.0;
    check.certified_uncertainty_um = 0.5;
    check.frame_count = 3;
    check.measured_height_um = 100.0 + bias_um;
    check.bias_um = bias_um;
    check.repeatability_um = 0.8;
    check.max_abs_error_um = std::abs(bias_um) + 0.5;
    check.mpe_um = 5.0;
    check.passed = passed;
    check.reason = passed ? "within" : "error exceeds the MPE";
    check.checked_by = "cn:operator-1";
    return check;
  }

  std::unique_ptr<Repository> repository_;
};

TEST_P(DeviceCheckStoreTest, SettingsAreAppendOnlyAndTheLatestIsInForce) {
  EXPECT_FALSE(repository_->GetDeviceCheckSetting("RH-0001"));
  const DeviceCheckSetting first = repository_->AddDeviceCheckSetting(Setting(86400, 5.0));
  const DeviceCheckSetting second = repository_->AddDeviceCheckSetting(Setting(3600, 4.0));
  EXPECT_GT(second.setting_id, first.setting_id);
  const std::optional<DeviceCheckSetting> now = repository_->GetDeviceCheckSetting("RH-0001");
  ASSERT_TRUE(now);
  EXPECT_EQ(now->interval_s, 3600);
  EXPECT_DOUBLE_EQ(now->mpe_um, 4.0);
  EXPECT_EQ(now->artefact_id, "STEP-7");
  EXPECT_EQ(now->set_by, "cn:qa-admin");
  EXPECT_GT(now->set_at_us, 0);

  EXPECT_THROW(repository_->AddDeviceCheckSetting([] {
    DeviceCheckSetting unknown = Setting(60, 5.0);
    unknown.device_id = "RH-9999";
    return unknown;
  }()),
               NotFoundError);
  DeviceCheckSetting anonymous = Setting(60, 5.0);
  anonymous.set_by.clear();
  EXPECT_THROW(repository_->AddDeviceCheckSetting(anonymous), std::invalid_argument);

  EXPECT_THROW(db_->Execute("UPDATE device_check_settings SET mpe_um = 50"), std::runtime_error);
  EXPECT_THROW(db_->Execute("DELETE FROM device_check_settings"), std::runtime_error);
  EXPECT_EQ(Count("device_check_settings"), 2);
}

TEST_P(DeviceCheckStoreTest, ChecksAreImmutableAndListedNewestFirst) {
  EXPECT_FALSE(repository_->GetLatestDeviceCheck("RH-0001"));
  const DeviceCheckRecord passed = repository_->AddDeviceCheck(Check(true, 1.2));
  const DeviceCheckRecord failed = repository_->AddDeviceCheck(Check(false, 6.1));
  EXPECT_GT(failed.check_id, passed.check_id);
  const std::optional<DeviceCheckRecord> latest = repository_->GetLatestDeviceCheck("RH-0001");
  ASSERT_TRUE(latest);
  EXPECT_EQ(latest->check_id, failed.check_id);
  EXPECT_FALSE(latest->passed);
  EXPECT_DOUBLE_EQ(latest->bias_um, 6.1);
  EXPECT_EQ(latest->reason, "error exceeds the MPE");
  EXPECT_EQ(latest->frame_count, 3);
  EXPECT_EQ(latest->checked_by, "cn:operator-1");
  const std::vector<DeviceCheckRecord> all = repository_->ListDeviceChecks("RH-0001", 10);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[1].check_id, passed.check_id);
  EXPECT_TRUE(all[1].passed);

  DeviceCheckRecord unknown_version = Check(true, 0.0);
  unknown_version.calibration_version = 2;
  EXPECT_THROW(repository_->AddDeviceCheck(unknown_version), NotFoundError);
  EXPECT_THROW(repository_->ListDeviceChecks("RH-0001", 0), std::invalid_argument);

  EXPECT_THROW(db_->Execute("UPDATE device_checks SET reason = 'edited'"), std::runtime_error);
  EXPECT_THROW(db_->Execute("DELETE FROM device_checks"), std::runtime_error);
  EXPECT_EQ(Count("device_checks"), 2);
}

TEST_P(DeviceCheckStoreTest, UnverifiedMeasurementsAreListedButNotCounted) {
  std::mt19937_64 rng = rivet::testing::MakeRng();
  MeasurementRecord verified = MakeMeasurement(rng, "r-verified", "RH-0001", 1, 1, 10);
  verified.context.part_number = "P-1";
  verified.context.request_id.clear();
  verified.context.study_id = "GRR-1";
  MeasurementRecord unverified = MakeMeasurement(rng, "r-unverified", "RH-0001", 1, 2, 10);
  unverified.context.part_number = "P-1";
  unverified.context.request_id.clear();
  unverified.context.study_id = "GRR-1";
  unverified.unverified = true;
  repository_->AddMeasurement(verified, nullptr);
  repository_->AddMeasurement(unverified, nullptr);

  EXPECT_TRUE(repository_->GetMeasurement("r-unverified", false).unverified);
  EXPECT_FALSE(repository_->GetMeasurement("r-verified", false).unverified);
  MeasurementFilter part;
  part.part_number = "P-1";
  EXPECT_EQ(repository_->ListMeasurements(part, 10, "", false).records.size(), 2u);
  const auto ids = [](const std::vector<MeasurementSummary>& rows) {
    std::vector<std::string> out;
    for (const MeasurementSummary& row : rows) out.push_back(row.result_id);
    return out;
  };
  const std::vector<std::string> only_verified = {"r-verified"};
  EXPECT_EQ(ids(repository_->PartMeasurements(part)), only_verified);
  MeasurementFilter device;
  device.device_id = "RH-0001";
  EXPECT_EQ(ids(repository_->Summaries(device)), only_verified);
  // A study reads both, the unverified marked: it lists that one as excluded.
  const std::vector<MeasurementSummary> study = repository_->StudyMeasurements("GRR-1");
  ASSERT_EQ(study.size(), 2u);
  for (const MeasurementSummary& row : study) {
    const bool is_unverified = row.result_id == "r-unverified";
    EXPECT_EQ(row.unverified, is_unverified) << row.result_id;
    // (The verified record may be left out for another reason: MakeMeasurement draws its grids.)
    EXPECT_EQ(core::QualityExclusion(row) == core::ExclusionReason::kUnverified, is_unverified)
        << row.result_id;
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, DeviceCheckStoreTest, testing::kBackends, testing::BackendTestName);

}  // namespace
}  // namespace rivet::storage
