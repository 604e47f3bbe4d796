// The interim-check gate (server/device_gate.h) on a real SQLite repository: who is gated, and
// each reason a device is not verified, the calibration version among them.
#include "server/device_gate.h"

#include <gtest/gtest.h>

#include "core/util/clock.h"
#include "server/status.h"
#include "storage/testing/test_records.h"
#include "tests/test_util.h"

namespace rivet::server {
namespace {

constexpr std::int64_t kHourUs = 3'600'000'000;

class DeviceGateTest : public ::testing::Test {
 protected:
  DeviceGateTest() : repository_(storage::OpenSqliteRepository((dir_.path() / "rivet.db").string())) {
    repository_->AddCalibration(storage::testing::MakeCalibration("RH-0001"), true,
                                storage::testing::kTestActor);
  }

  void SetChecks(std::int64_t interval_s) {
    storage::DeviceCheckSetting setting;
    setting.device_id = "RH-0001";
    setting.interval_s = interval_s;
    setting.mpe_um = 5.0;
    setting.artefact_id = "STEP-7";
    setting.certified_height_um = 100.0;
    setting.certified_uncertainty_um = 0.5;
    setting.set_by = "cn:qa-admin";
    repository_->AddDeviceCheckSetting(setting);
  }

  storage::DeviceCheckRecord Check(bool passed, int calibration_version) {
    storage::DeviceCheckRecord check;
    check.device_id = "RH-0001";
    check.calibration_version = calibration_version;
    check.artefact_id = "STEP-7";
    check.certified_height_um = 100.0;
    check.certified_uncertainty_um = 0.5;
    check.frame_count = 1;
    check.measured_height_um = passed ? 100.4 : 109.9;
    check.bias_um = check.measured_height_um - 100.0;
    check.max_abs_error_um = std::abs(check.bias_um);
    check.mpe_um = 5.0;
    check.passed = passed;
    check.reason = passed ? "within the MPE" : "error exceeds the MPE";
    check.checked_by = "cn:operator-1";
    return repository_->AddDeviceCheck(check);
  }

  DeviceGateState Gate(std::optional<int> version = std::nullopt, bool required = false,
                       std::int64_t later_us = 0) {
    return EvaluateDeviceGate(*repository_, "RH-0001", version, required, core::NowUs() + later_us);
  }

  const rivet::testing::TempDir dir_;
  std::unique_ptr<storage::Repository> repository_;
};

TEST_F(DeviceGateTest, ADeviceWithoutSettingsIsGatedOnlyWhenChecksAreRequired) {
  EXPECT_TRUE(Gate().verified);
  EXPECT_FALSE(Gate().checks_required);
  const DeviceGateState required = Gate(std::nullopt, true);
  EXPECT_FALSE(required.verified);
  EXPECT_NE(required.problem.find("--require-device-checks"), std::string::npos) << required.problem;
}

TEST_F(DeviceGateTest, ACheckPassedWithTheVersionInUseAndWithinItsIntervalVerifies) {
  SetChecks(8 * 3600);
  EXPECT_NE(Gate().problem.find("no interim check"), std::string::npos) << Gate().problem;
  Check(true, 1);
  const DeviceGateState now = Gate();
  EXPECT_TRUE(now.verified) << now.problem;
  EXPECT_EQ(now.calibration_version, 1);
  const DeviceGateState later = Gate(std::nullopt, false, 9 * kHourUs);
  EXPECT_FALSE(later.verified);
  EXPECT_NE(later.problem.find("overdue since"), std::string::npos) << later.problem;
  Check(false, 1);
  EXPECT_NE(Gate().problem.find("failed since"), std::string::npos) << Gate().problem;
}

TEST_F(DeviceGateTest, AnotherCalibrationVersionNeedsItsOwnCheck) {
  SetChecks(8 * 3600);
  Check(true, 1);
  ASSERT_TRUE(Gate().verified);
  // A recalibration activates version 2: the check of version 1 does not verify it.
  repository_->AddCalibration(storage::testing::MakeCalibration("RH-0001", 7.4), true,
                              storage::testing::kTestActor);
  DeviceGateState state = Gate();
  EXPECT_FALSE(state.verified);
  EXPECT_EQ(state.calibration_version, 2);
  EXPECT_NE(state.problem.find("not verified with calibration version 2"), std::string::npos)
      << state.problem;
  // Still verified for version 1 when a request asks for it explicitly.
  EXPECT_TRUE(Gate(1).verified);
  // Checked with version 2: verified for it, and no longer for version 1.
  Check(true, 2);
  EXPECT_TRUE(Gate().verified);
  EXPECT_FALSE(Gate(1).verified);
}

TEST_F(DeviceGateTest, AdmitRefusesUnlessTheRequestMeasuresUnverified) {
  SetChecks(8 * 3600);
  Check(false, 1);
  try {
    AdmitDevice(*repository_, "RH-0001", 1, false, false);
    ADD_FAILURE() << "admitted a device whose check failed";
  } catch (const StatusError& error) {
    EXPECT_EQ(error.code(), grpc::StatusCode::FAILED_PRECONDITION);
    EXPECT_NE(std::string(error.what()).find("measure_unverified"), std::string::npos) << error.what();
  }
  EXPECT_TRUE(AdmitDevice(*repository_, "RH-0001", 1, false, true));
}

}  // namespace
}  // namespace rivet::server
