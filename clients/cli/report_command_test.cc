// rivetctl report against a fake rivetd on loopback that answers with the synthetic part: what
// the command asks for (part, serial, tolerance, the worst rivets' overlays), what it writes,
// and how each failure maps to an exit code. The real server's test is in tests/integration.
#include "clients/cli/report_command.h"

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "clients/cli/exit_codes.h"
#include "clients/report/page_probe.h"
#include "clients/report/sample_report.h"
#include "core/util/error.h"
#include "tests/test_util.h"

namespace rivet::client {
namespace {

using grpc::ServerContext;
using grpc::Status;
using grpc::StatusCode;

// What the fake serves and what it was asked.
struct FakeState {
  std::mutex mutex;
  report::PartReportInput sample = report::SamplePartReport(false);
  std::set<std::string> archived;  // result ids with an overlay
  StatusCode statistics_error = StatusCode::OK;
  StatusCode overlay_error = StatusCode::OK;
  std::vector<rivet::v1::GetPartStatisticsRequest> statistics_requests;
  std::vector<rivet::v1::ExportMeasurementsRequest> export_requests;
  std::vector<std::string> overlay_requests;
  std::vector<std::string> calibration_devices;
};

std::string OverlayPng(int width_px, int height_px) {
  cv::Mat picture(height_px, width_px, CV_8UC3, cv::Scalar(40, 40, 40));
  cv::circle(picture, {width_px / 2, height_px / 2}, height_px / 4, cv::Scalar(0, 0, 255), 3);
  std::vector<unsigned char> png;
  cv::imencode(".png", picture, png);
  return std::string(png.begin(), png.end());
}

class FakeSystem : public rivet::v1::SystemService::Service {
  Status GetServerInfo(ServerContext*, const rivet::v1::GetServerInfoRequest*,
                       rivet::v1::ServerInfo* info) override {
    info->set_software_version("9.8.7-fake");
    return Status::OK;
  }
};

class FakeStatistics : public rivet::v1::StatisticsService::Service {
 public:
  explicit FakeStatistics(FakeState& state) : state_(state) {}
  Status GetPartStatistics(ServerContext*, const rivet::v1::GetPartStatisticsRequest* request,
                           rivet::v1::PartStatistics* response) override {
    std::lock_guard lock(state_.mutex);
    state_.statistics_requests.push_back(*request);
    if (state_.statistics_error != StatusCode::OK) return Status(state_.statistics_error, "no such part");
    *response = state_.sample.statistics;
    return Status::OK;
  }

 private:
  FakeState& state_;
};

class FakeMeasurements : public rivet::v1::MeasurementService::Service {
 public:
  explicit FakeMeasurements(FakeState& state) : state_(state) {}
  Status ExportMeasurements(ServerContext*, const rivet::v1::ExportMeasurementsRequest* request,
                            grpc::ServerWriter<rivet::v1::MeasurementRecord>* writer) override {
    std::lock_guard lock(state_.mutex);
    state_.export_requests.push_back(*request);
    for (const auto& record : state_.sample.measurements) writer->Write(record);
    return Status::OK;
  }
  Status GetOverlay(ServerContext*, const rivet::v1::GetOverlayRequest* request,
                    rivet::v1::GetOverlayResponse* response) override {
    std::lock_guard lock(state_.mutex);
    state_.overlay_requests.push_back(request->result_id());
    if (state_.overlay_error != StatusCode::OK) return Status(state_.overlay_error, "re-analysis failed");
    if (state_.archived.count(request->result_id()) == 0)
      return Status(StatusCode::NOT_FOUND, "not archived");
    response->set_overlay_png(OverlayPng(640, 480));
    return Status::OK;
  }

 private:
  FakeState& state_;
};

class FakeCalibrations : public rivet::v1::CalibrationService::Service {
 public:
  explicit FakeCalibrations(FakeState& state) : state_(state) {}
  Status ListCalibrations(ServerContext*, const rivet::v1::ListCalibrationsRequest* request,
                          rivet::v1::ListCalibrationsResponse* response) override {
    std::lock_guard lock(state_.mutex);
    state_.calibration_devices.push_back(request->device_id());
    for (const auto& record : state_.sample.calibrations) {
      if (request->device_id().empty() || record.device_id() == request->device_id()) {
        *response->add_calibrations() = record;
      }
    }
    return Status::OK;
  }

 private:
  FakeState& state_;
};

class ReportCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    // The worst rivets 1, 2 and 4 have an archived frame.
    for (const int rank : {0, 1, 3})
      state_.archived.insert(state_.sample.statistics.worst_rivets(rank).result_id());
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    for (grpc::Service* service :
         std::initializer_list<grpc::Service*>{&system_, &statistics_, &measurements_, &calibrations_}) {
      builder.RegisterService(service);
    }
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    options_.address = "127.0.0.1:" + std::to_string(port);
    options_.timeout_s = 10.0;
    flags_.part_number = "D5347001-200";
    flags_.output_dir = (dir_.path() / "out").string();
  }
  void TearDown() override {
    if (server_) server_->Shutdown();
  }

  // Runs the command; its stdout goes to `printed`.
  int Run() {
    RivetClient client(options_);
    ::testing::internal::CaptureStdout();
    const int code = RunReport(client, flags_);
    printed_ = ::testing::internal::GetCapturedStdout();
    return code;
  }

  std::string Page() const {
    std::ifstream in(std::filesystem::path(flags_.output_dir) / "index.html");
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }

  FakeState state_;
  FakeSystem system_;
  FakeStatistics statistics_{state_};
  FakeMeasurements measurements_{state_};
  FakeCalibrations calibrations_{state_};
  std::unique_ptr<grpc::Server> server_;
  testing::TempDir dir_;
  ClientOptions options_;
  ReportFlags flags_;
  std::string printed_;
};

TEST_F(ReportCommand, WritesThePageAndTheJsonFromWhatTheServerAnswers) {
  flags_.aircraft_serial = "MSN0421";
  flags_.tolerance_um = 80.0;
  ASSERT_EQ(Run(), kExitOk);
  const std::filesystem::path page = std::filesystem::path(flags_.output_dir) / "index.html";
  EXPECT_EQ(printed_, page.string() + "\n");

  // It asked for the part, the serial and the tolerance, and exported the same rivets.
  ASSERT_EQ(state_.statistics_requests.size(), 1u);
  EXPECT_EQ(state_.statistics_requests[0].part_number(), "D5347001-200");
  EXPECT_EQ(state_.statistics_requests[0].aircraft_serial(), "MSN0421");
  ASSERT_TRUE(state_.statistics_requests[0].has_tolerance_um());
  EXPECT_EQ(state_.statistics_requests[0].tolerance_um(), 80.0);
  ASSERT_EQ(state_.export_requests.size(), 1u);
  EXPECT_EQ(state_.export_requests[0].filter().part_number(), "D5347001-200");
  EXPECT_EQ(state_.export_requests[0].filter().aircraft_serial(), "MSN0421");
  EXPECT_FALSE(state_.export_requests[0].include_points());
  // One calibration listing per device involved; one overlay per worst rivet, in order.
  EXPECT_EQ(state_.calibration_devices, (std::vector<std::string>{"RH-0001", "RH-0002"}));
  std::vector<std::string> worst_ids;
  for (const auto& rivet : state_.sample.statistics.worst_rivets()) worst_ids.push_back(rivet.result_id());
  EXPECT_EQ(state_.overlay_requests, worst_ids);

  const std::string html = Page();
  EXPECT_NE(html.find("rivetd 9.8.7-fake"), std::string::npos);
  EXPECT_NE(html.find("aircraft serial MSN0421"), std::string::npos);
  EXPECT_EQ(report::Tags(report::SvgOf(html, "run-chart"), "<circle class=\"point\"").size(),
            state_.sample.measurements.size() - 1);
  // Three overlays as small thumbnails, two placeholders for the frames not archived.
  const std::vector<std::string> images = report::Tags(html, "<img class=\"thumbnail\"");
  EXPECT_EQ(images.size(), 3u);
  EXPECT_EQ(report::Tags(html, "<div class=\"thumbnail missing\"").size(), 2u);
  EXPECT_LT(html.size(), 400000u);
  // Every calibration version used has its record; the unused RH-0001 v3 is not on the page.
  EXPECT_EQ(report::Tags(report::TableOf(html, "calibrations"), "<tr class=\"calibration\"").size(), 3u);
  EXPECT_EQ(html.find("record not available"), std::string::npos);

  std::ifstream json_file(std::filesystem::path(flags_.output_dir) / "report.json");
  const nlohmann::json json = nlohmann::json::parse(json_file);
  EXPECT_EQ(json["partNumber"], "D5347001-200");
  EXPECT_EQ(json["rivetsMeasured"], 24);
  EXPECT_EQ(json["worstRivets"].size(), 5u);
}

TEST_F(ReportCommand, DefaultsAskForNoToleranceAndNoSerial) {
  ASSERT_EQ(Run(), kExitOk);
  ASSERT_EQ(state_.statistics_requests.size(), 1u);
  EXPECT_FALSE(state_.statistics_requests[0].has_tolerance_um());
  EXPECT_EQ(state_.statistics_requests[0].aircraft_serial(), "");
  EXPECT_NE(Page().find("every aircraft serial"), std::string::npos);
}

TEST_F(ReportCommand, NoThumbnailsFetchesNoOverlay) {
  flags_.thumbnails = false;
  ASSERT_EQ(Run(), kExitOk);
  EXPECT_TRUE(state_.overlay_requests.empty());
  const std::string html = Page();
  EXPECT_EQ(report::Tags(html, "<img class=\"thumbnail\"").size(), 0u);
  EXPECT_EQ(report::Tags(html, "<div class=\"thumbnail missing\"").size(), 5u);
  EXPECT_NE(html.find("thumbnails not requested"), std::string::npos);
}

TEST_F(ReportCommand, FailuresMapToExitCodesAndWriteNothing) {
  state_.statistics_error = StatusCode::NOT_FOUND;
  EXPECT_EQ(Run(), kExitServerError);
  EXPECT_FALSE(std::filesystem::exists(flags_.output_dir));

  state_.statistics_error = StatusCode::OK;
  state_.overlay_error = StatusCode::INTERNAL;  // not "not archived": a failure worth reporting
  EXPECT_EQ(Run(), kExitServerError);
  EXPECT_FALSE(std::filesystem::exists(flags_.output_dir));

  state_.overlay_error = StatusCode::OK;
  state_.statistics_error = StatusCode::INVALID_ARGUMENT;
  EXPECT_EQ(Run(), kExitBadInput);

  // A server without the statistics service (UNIMPLEMENTED) is refused, not unreachable.
  state_.statistics_error = StatusCode::UNIMPLEMENTED;
  EXPECT_EQ(Run(), kExitServerError);

  server_->Shutdown();
  server_.reset();
  options_.timeout_s = 2.0;
  EXPECT_EQ(Run(), kExitUnavailable);
}

TEST_F(ReportCommand, AnUnwritableFolderIsBadInput) {
  const std::filesystem::path file = dir_.path() / "a-file";
  std::ofstream(file) << "x";
  flags_.output_dir = (file / "out").string();
  EXPECT_THROW(WritePartReport(state_.sample, flags_.output_dir), core::InvalidInputError);
}

TEST(OverlayThumbnail, CutsToTheHeadAndScales) {
  const std::string overlay = OverlayPng(640, 480);
  rivet::v1::MeasurementResult result;
  auto size_of = [](const std::string& png) {
    const cv::Mat picture =
        cv::imdecode(std::vector<unsigned char>(png.begin(), png.end()), cv::IMREAD_COLOR);
    return picture.size();
  };
  // No head: the whole frame, scaled to 240 px wide.
  EXPECT_EQ(size_of(OverlayThumbnail(overlay, result)), cv::Size(240, 180));
  // A 300 px head at the centre: a 420 px square around it, scaled to 240.
  result.set_head_found(true);
  result.set_head_diameter_px(300.0);
  result.set_head_centre_u(320.0);
  result.set_head_centre_v(240.0);
  EXPECT_EQ(size_of(OverlayThumbnail(overlay, result)), cv::Size(240, 240));
  // A 100 px head: its 140 px square, not scaled up.
  result.set_head_diameter_px(100.0);
  EXPECT_EQ(size_of(OverlayThumbnail(overlay, result)), cv::Size(140, 140));
  // Near a corner: cut by the frame.
  result.set_head_centre_u(10.0);
  result.set_head_centre_v(10.0);
  EXPECT_EQ(size_of(OverlayThumbnail(overlay, result)), cv::Size(80, 80));
  EXPECT_EQ(OverlayThumbnail("not a picture", result), "");
  EXPECT_EQ(OverlayThumbnail("", result), "");
}

}  // namespace
}  // namespace rivet::client
