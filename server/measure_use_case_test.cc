// The measure use case without a server: Prepare and MeasureFrame on a real SQLite database and
// a simulated device, in the order Measure and Capture run them.
#include "server/measure_use_case.h"

#include <gtest/gtest.h>

#include <variant>

#include "server/status.h"
#include "storage/repository.h"
#include "tests/sim_support.h"
#include "tests/test_util.h"

namespace rivet::server {
namespace {

class MeasureUseCaseTest : public ::testing::Test {
 protected:
  MeasureUseCaseTest() : repository_(storage::OpenRepository((dir_.path() / "rivet.db").string())) {}

  static storage::MeasurementContext Context(const std::string& request_id = "") {
    storage::MeasurementContext context;
    context.aircraft_serial = "MSN0001";
    context.part_number = "P-100";
    context.rivet_id = "R1";
    context.device_id = "RH-0001";
    context.request_id = request_id;
    return context;
  }

  static Frame PngFrame() {
    static const std::vector<std::uint8_t> png = testing::RenderPresetPng("nominal");
    Frame frame;
    frame.png = png;
    frame.simulated = true;
    frame.acquisition_start = std::chrono::steady_clock::now();
    return frame;
  }

  void Calibrate() {
    static const core::Calibration calibration = testing::CalibrateSimulatedDevice({});
    core::Calibration device = calibration;
    device.device_id = "RH-0001";
    repository_->AddCalibration(device, true, "test");
  }

  // Prepare, counting the admissions it asks for.
  std::variant<storage::MeasurementRecord, Prepared> Prepare(const storage::MeasurementContext& context,
                                                             const Frame* frame,
                                                             const RequestedOptions& requested = {}) {
    return server::Prepare(deps_, context, requested, storage::FrameSource::kRequest, frame, [this] {
      ++admissions_;
      return std::shared_ptr<void>();
    });
  }

  static grpc::StatusCode CodeOf(const std::function<void()>& call) {
    try {
      call();
    } catch (const StatusError& error) {
      return error.code();
    }
    return grpc::StatusCode::OK;
  }

  testing::TempDir dir_;
  std::unique_ptr<storage::Repository> repository_;
  ServerMetrics metrics_;
  MeasurementServiceOptions options_;
  MeasureDeps deps_{*repository_, metrics_, options_};
  int admissions_ = 0;
};

TEST_F(MeasureUseCaseTest, MeasuresAndStoresAPreparedFrame) {
  Calibrate();
  const Frame frame = PngFrame();
  const auto prepared = Prepare(Context("order-1/R1"), &frame);
  ASSERT_TRUE(std::holds_alternative<Prepared>(prepared));
  EXPECT_EQ(admissions_, 1);
  EXPECT_EQ(std::get<Prepared>(prepared).calibration.version, 1);
  EXPECT_DOUBLE_EQ(std::get<Prepared>(prepared).options.tolerance_um, options_.default_tolerance_um);

  const Measured measured = MeasureFrame(deps_, Context("order-1/R1"), std::get<Prepared>(prepared), frame);
  EXPECT_FALSE(measured.outcome.replayed);
  EXPECT_EQ(measured.outcome.record.result.verdict, core::Verdict::kPass);
  EXPECT_EQ(measured.outcome.record.image_sha256, frame.Sha256());
  EXPECT_TRUE(measured.outcome.record.simulated);
  EXPECT_EQ(repository_->GetMeasurement(measured.outcome.record.result_id, false).context.rivet_id, "R1");
}

TEST_F(MeasureUseCaseTest, ARepeatedRequestIdAnswersTheStoredResultWithoutAdmission) {
  Calibrate();
  const Frame frame = PngFrame();
  const Measured first = MeasureFrame(deps_, Context("order-2/R1"),
                                      std::get<Prepared>(Prepare(Context("order-2/R1"), &frame)), frame);
  admissions_ = 0;
  const auto again = Prepare(Context("order-2/R1"), &frame);
  ASSERT_TRUE(std::holds_alternative<storage::MeasurementRecord>(again));
  EXPECT_EQ(std::get<storage::MeasurementRecord>(again).result_id, first.outcome.record.result_id);
  EXPECT_EQ(admissions_, 0);

  storage::MeasurementContext other = Context("order-2/R1");
  other.rivet_id = "R2";  // the same request id for another measurement
  EXPECT_EQ(CodeOf([&] { Prepare(other, &frame); }), grpc::StatusCode::ALREADY_EXISTS);
}

TEST_F(MeasureUseCaseTest, RefusesInOrderBeforeAdmission) {
  Frame empty;
  EXPECT_EQ(CodeOf([&] { Prepare(Context(), &empty); }), grpc::StatusCode::INVALID_ARGUMENT);
  const Frame frame = PngFrame();
  RequestedOptions bad_tolerance;
  bad_tolerance.tolerance_um = -1.0;
  EXPECT_EQ(CodeOf([&] { Prepare(Context(), &frame, bad_tolerance); }), grpc::StatusCode::INVALID_ARGUMENT);
  // No calibration: refused before a frame is needed (Capture's case: no frame yet).
  EXPECT_EQ(CodeOf([&] { Prepare(Context(), nullptr); }), grpc::StatusCode::FAILED_PRECONDITION);
  Calibrate();
  options_.require_device_checks = true;  // the device has no passed interim check
  EXPECT_EQ(CodeOf([&] { Prepare(Context(), nullptr); }), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(admissions_, 0);
  RequestedOptions unverified;
  unverified.measure_unverified = true;
  const auto prepared = Prepare(Context(), nullptr, unverified);
  ASSERT_TRUE(std::holds_alternative<Prepared>(prepared));
  EXPECT_TRUE(std::get<Prepared>(prepared).unverified);
  EXPECT_EQ(admissions_, 1);
}

TEST_F(MeasureUseCaseTest, ChecksTheContext) {
  storage::MeasurementContext context = Context();
  EXPECT_EQ(CodeOf([&] { CheckContext(context); }), grpc::StatusCode::OK);
  context.rivet_id.clear();
  EXPECT_EQ(CodeOf([&] { CheckContext(context); }), grpc::StatusCode::INVALID_ARGUMENT);
  context = Context();
  context.trial = 2;  // a trial without a study
  EXPECT_EQ(CodeOf([&] { CheckContext(context); }), grpc::StatusCode::INVALID_ARGUMENT);
}

}  // namespace
}  // namespace rivet::server
