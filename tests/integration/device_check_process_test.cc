// The interim-check gate end to end (issue 13 item 3), on the built rivetd started with
// --require-device-checks (loopback, a real SQLite file) and the built rivetctl:
//   - a device with no check settings, then with settings but no check: Measure refused;
//   - `rivetctl verify --simulated` on the simulator's step artefact with a good calibration:
//     the check passes, and Measure and Capture measure;
//   - the same artefact with a biased calibration (the target's pillar pitch entered 10 % too
//     large, so every height is 10 % too large): the check fails, and Measure is refused with
//     FAILED_PRECONDITION naming the check, its result and since when;
//   - measure_unverified: stored, marked, listed, and not in the part's statistics;
//   - a check older than the interval: refused as overdue;
//   - a recalibration (a new active version): refused until the device is verified with it.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <thread>

#include "api/conversion.h"
#include "clients/cli/client.h"
#include "core/sim/calibration_set.h"
#include "tests/integration/server_process.h"
#include "tests/sim_support.h"

namespace rivet::testing {
namespace {

std::string Unique(const std::string& stem) {
  static const std::string run = std::to_string(::getpid());
  return stem + "-" + run;
}

class DeviceCheckProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (std::getenv("RIVET_TEST_ADDRESS") != nullptr)
      GTEST_SKIP() << "needs its own rivetd started with --require-device-checks";
    server_ = std::make_unique<ServerProcess>(std::vector<std::string>{
        "--require-device-checks", "--camera", "simulated", "--camera-scene", "nominal"});
    client::ClientOptions options;
    options.address = server_->address();
    options.timeout_s = 120.0;
    client_ = std::make_unique<client::RivetClient>(options);
    nominal_png_ = RenderPresetPng("nominal");
  }

  void Calibrate(const std::string& device, double pitch_factor) {
    static const CalibrationFrames frames = RenderCalibrationFrames(sim::CalibrationSetSpec());
    rivet::v1::CalibrateRequest request;
    request.set_device_id(device);
    request.set_pillars_image(std::string(frames.pillars_png.begin(), frames.pillars_png.end()));
    request.set_flat_image(std::string(frames.flat_png.begin(), frames.flat_png.end()));
    core::TargetSpec target = frames.target;
    target.pillar_pitch_um *= pitch_factor;
    api::ToProto(target, request.mutable_target());
    request.set_activate(true);
    rivet::v1::CalibrationRecord record;
    const grpc::Status status =
        client_->calibrations().Calibrate(client_->NewContext().get(), request, &record);
    ASSERT_TRUE(status.ok()) << status.error_message();
  }

  grpc::Status Measure(const std::string& device, bool unverified, rivet::v1::MeasureResponse* response) {
    rivet::v1::MeasureRequest request;
    auto& c = *request.mutable_context();
    c.set_aircraft_serial("MSN-1");
    c.set_part_number(Part());
    char rivet[16];  // not "R" + std::to_string: GCC 12's -Wrestrict false positive
    std::snprintf(rivet, sizeof(rivet), "R%d", ++rivet_);
    c.set_rivet_id(rivet);
    c.set_device_id(device);
    request.set_image(std::string(nominal_png_.begin(), nominal_png_.end()));
    request.set_simulated(true);
    request.mutable_options()->set_measure_unverified(unverified);
    return client_->measurements().Measure(client_->NewContext().get(), request, response);
  }

  CommandResult Ctl(std::vector<std::string> args) {
    args.insert(args.begin(),
                {(BinaryDir() / "rivetctl").string(), "--address", server_->address(), "--timeout", "120"});
    return RunCommand(args);
  }

  CommandResult SetChecks(const std::string& device, const std::string& interval_h) {
    return Ctl({"verify-settings", "--device", device, "--interval-h", interval_h, "--mpe-um", "5",
                "--artefact", "SIM-STEP-100", "--certified-um", "100.0", "--uncertainty-um", "0.5"});
  }

  static const std::string& Part() {
    static const std::string part = Unique("P-VERIFY");
    return part;
  }

  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<client::RivetClient> client_;
  std::vector<std::uint8_t> nominal_png_;
  int rivet_ = 0;
};

TEST_F(DeviceCheckProcessTest, GateRefusesUncheckedFailedAndOverdueDevices) {
  const std::string good = Unique("RH-GOOD"), biased = Unique("RH-BIASED");
  Calibrate(good, 1.0);
  Calibrate(biased, 1.10);
  rivet::v1::MeasureResponse response;

  // No settings, and rivetd requires checks of every device.
  grpc::Status status = Measure(good, false, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("--require-device-checks"), std::string::npos)
      << status.error_message();
  // Settings, but no check yet.
  ASSERT_EQ(SetChecks(good, "8").exit_code, 0);
  ASSERT_EQ(SetChecks(biased, "8").exit_code, 0);
  status = Measure(good, false, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("no interim check"), std::string::npos) << status.error_message();

  // A passing check on the simulated artefact: the device measures, verified.
  const CommandResult passed = Ctl({"verify", "--device", good, "--simulated", "--frames", "2"});
  EXPECT_EQ(passed.exit_code, 0) << passed.output;
  EXPECT_NE(passed.output.find("PASSED"), std::string::npos) << passed.output;
  std::printf("%s", passed.output.c_str());  // the figures, for the log
  status = Measure(good, false, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_FALSE(response.record().unverified());
  rivet::v1::CaptureRequest capture;
  capture.mutable_context()->set_aircraft_serial("MSN-1");
  capture.mutable_context()->set_part_number(Part());
  capture.mutable_context()->set_rivet_id("R-captured");
  capture.mutable_context()->set_device_id(good);
  status = client_->measurements().Capture(client_->NewContext().get(), capture, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();

  // A second check: the head's checks on their own control chart, each point a check's bias.
  ASSERT_EQ(Ctl({"verify", "--device", good, "--simulated", "--frames", "1"}).exit_code, 0);
  rivet::v1::GetDeviceCheckStatusRequest status_request;
  status_request.set_device_id(good);
  rivet::v1::DeviceCheckStatus check_status;
  ASSERT_TRUE(client_->device_checks()
                  .GetDeviceCheckStatus(client_->NewContext().get(), status_request, &check_status)
                  .ok());
  const CommandResult check_chart = Ctl({"stats", "--chart", "--device", good, "--checks", "--json"});
  ASSERT_EQ(check_chart.exit_code, 0) << check_chart.output;
  const nlohmann::json checks =
      nlohmann::json::parse(check_chart.output.substr(check_chart.output.find('{')));
  ASSERT_EQ(checks["points"].size(), 2u) << checks.dump(2);
  const nlohmann::json& last = checks["points"][1];
  EXPECT_EQ(std::stoll(last["checkId"].get<std::string>()), check_status.latest_check().check_id());
  EXPECT_EQ(last["valueUm"].get<double>(), check_status.latest_check().bias_um());
  EXPECT_EQ(last.value("resultId", ""), "");  // a check, no result
  const CommandResult check_text = Ctl({"stats", "--chart", "--device", good, "--checks"});
  EXPECT_NE(check_text.output.find("control chart of the interim checks of device " + good +
                                   " (bias, um): 2 points"),
            std::string::npos)
      << check_text.output;

  // The biased calibration reads the 100 um step about 10 um too high: the check fails, is
  // stored, and the gate names it.
  const CommandResult failed = Ctl({"verify", "--device", biased, "--simulated", "--frames", "1"});
  EXPECT_EQ(failed.exit_code, 1) << failed.output;
  EXPECT_NE(failed.output.find("FAILED"), std::string::npos) << failed.output;
  EXPECT_NE(failed.output.find("exceeds the MPE"), std::string::npos) << failed.output;
  std::printf("%s", failed.output.c_str());
  status = Measure(biased, false, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  std::printf("refused: %s\n", status.error_message().c_str());
  for (const char* part :
       {"interim check ", "FAILED", "failed since", "exceeds the MPE", "measure_unverified"})
    EXPECT_NE(status.error_message().find(part), std::string::npos)
        << part << " in: " << status.error_message();
  capture.mutable_context()->set_device_id(biased);
  status = client_->measurements().Capture(client_->NewContext().get(), capture, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << status.error_message();
  const CommandResult not_verified = Ctl({"verify-status", "--device", biased});
  EXPECT_EQ(not_verified.exit_code, 1) << not_verified.output;
  EXPECT_NE(not_verified.output.find("NOT VERIFIED"), std::string::npos) << not_verified.output;

  // Measured anyway on request: stored, marked, listed, never in the statistics.
  status = Measure(biased, true, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_TRUE(response.record().unverified());
  const std::string unverified_id = response.record().result_id();
  rivet::v1::GetMeasurementRequest get;
  get.set_result_id(unverified_id);
  rivet::v1::MeasurementRecord stored;
  ASSERT_TRUE(client_->measurements().GetMeasurement(client_->NewContext().get(), get, &stored).ok());
  EXPECT_TRUE(stored.unverified());
  const CommandResult history = Ctl({"history", "--part", Part()});
  EXPECT_NE(history.output.find(unverified_id), std::string::npos) << history.output;
  rivet::v1::GetPartStatisticsRequest stats_request;
  stats_request.set_part_number(Part());
  rivet::v1::PartStatistics stats;
  status = client_->statistics().GetPartStatistics(client_->NewContext().get(), stats_request, &stats);
  ASSERT_TRUE(status.ok()) << status.error_message();
  const auto& all = stats.all_measurements();
  EXPECT_EQ(all.pass() + all.fail() + all.inconclusive(), 2)
      << "the measured and the captured, not the unverified";

  // Overdue: an interval of one second, and the passed check is older than that.
  ASSERT_EQ(SetChecks(good, "0.0003").exit_code, 0);  // 1 s
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  status = Measure(good, false, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("overdue since"), std::string::npos) << status.error_message();
  EXPECT_NE(status.error_message().find("passed"), std::string::npos) << status.error_message();

  // The part report shows the device's check status as it is now: overdue, not verified.
  const TempDir report_dir;
  const CommandResult report = Ctl({"report", Part(), "-o", report_dir.path().string(), "--no-thumbnails"});
  ASSERT_EQ(report.exit_code, 0) << report.output;
  std::ifstream page(report_dir.path() / "index.html");
  const std::string html((std::istreambuf_iterator<char>(page)), std::istreambuf_iterator<char>());
  EXPECT_NE(html.find("data-check=\"not-verified\""), std::string::npos);
  EXPECT_NE(html.find("overdue since"), std::string::npos);
  EXPECT_NE(html.find("<figure class=\"control-chart\" data-series=\"checks " + good + "\""),
            std::string::npos)
      << "the good head's two checks charted beside its status";

  // A recalibration activates version 2: the checks so far were of version 1, so the device is
  // not verified for the version it now measures with.
  Calibrate(good, 1.0);
  status = Measure(good, false, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("not verified with calibration version 2"), std::string::npos)
      << status.error_message();
}

}  // namespace
}  // namespace rivet::testing
