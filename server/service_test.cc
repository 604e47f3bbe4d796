// The services in process: a real RivetServer on a temporary SQLite file, called through an
// in-process channel with the generated stubs, as a client would over the network.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "api/conversion.h"
#include "core/image/frame.h"
#include "core/sim/renderer.h"
#include "core/sim/scene.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "rivet/v1/calibration.grpc.pb.h"
#include "rivet/v1/measurement_service.grpc.pb.h"
#include "rivet/v1/statistics.grpc.pb.h"
#include "server/logging.h"
#include "server/server.h"
#include "storage/repository.h"
#include "storage/sqlite/sqlite.h"
#include "storage/testing/test_records.h"
#include "tests/service_support.h"
#include "tests/sim_support.h"
#include "tests/test_util.h"

namespace rivet::server {
namespace {

namespace v1 = rivet::v1;

struct Frames {
  testing::CalibrationFrames calibration;
  std::vector<std::uint8_t> nominal_png;   // +40 um, PASS at 100 um
  std::vector<std::uint8_t> proud150_png;  // +150 um, FAIL at 100 um
};

const Frames& SharedFrames() {
  static const Frames frames = [] {
    Frames f;
    f.calibration = testing::RenderCalibrationFrames({});
    f.nominal_png = testing::RenderPresetPng("nominal");
    f.proud150_png = testing::RenderPresetPng("proud_150");
    return f;
  }();
  return frames;
}

std::string AsString(const std::vector<std::uint8_t>& bytes) { return {bytes.begin(), bytes.end()}; }

class ServiceTest : public ::testing::Test {
 protected:
  void SetUp() override { Start(ServerConfig{}); }

  void Start(ServerConfig config) {
    server_.reset();
    config.listen_address = "127.0.0.1:0";
    config.database_path = (dir_.path() / "rivet.db").string();
    server_ = std::make_unique<RivetServer>(config);
    auto channel = server_->InProcessChannel();
    measurements_ = v1::MeasurementService::NewStub(channel);
    calibrations_ = v1::CalibrationService::NewStub(channel);
    statistics_ = v1::StatisticsService::NewStub(channel);
    health_ = grpc::health::v1::Health::NewStub(channel);
  }

  grpc::Status Calibrate(const std::string& device_id, bool activate, v1::CalibrationRecord* record) {
    const Frames& frames = SharedFrames();
    v1::CalibrateRequest request;
    request.set_device_id(device_id);
    request.set_pillars_image(AsString(frames.calibration.pillars_png));
    request.set_flat_image(AsString(frames.calibration.flat_png));
    api::ToProto(frames.calibration.target, request.mutable_target());
    request.set_activate(activate);
    grpc::ClientContext context;
    return calibrations_->Calibrate(&context, request, record);
  }

  static v1::MeasureRequest Request(const std::vector<std::uint8_t>& png, const std::string& rivet_id,
                                    const std::string& request_id = "") {
    v1::MeasureRequest request;
    v1::MeasurementContext* c = request.mutable_context();
    c->set_aircraft_program("A350");
    c->set_aircraft_serial("MSN0001");
    c->set_part_number("P-100");
    c->set_rivet_id(rivet_id);
    c->set_device_id("RH-0001");
    c->set_request_id(request_id);
    request.set_image(AsString(png));
    return request;
  }

  grpc::Status Measure(const v1::MeasureRequest& request, v1::MeasureResponse* response) {
    grpc::ClientContext context;
    return measurements_->Measure(&context, request, response);
  }

  grpc::health::v1::HealthCheckResponse::ServingStatus Health() {
    grpc::ClientContext context;
    grpc::health::v1::HealthCheckResponse response;
    const grpc::Status status = health_->Check(&context, {}, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response.status();
  }

  int StoredCount() { return testing::StoredCount(*measurements_); }

  testing::TempDir dir_;
  std::unique_ptr<RivetServer> server_;
  std::unique_ptr<v1::MeasurementService::Stub> measurements_;
  std::unique_ptr<v1::CalibrationService::Stub> calibrations_;
  std::unique_ptr<v1::StatisticsService::Stub> statistics_;
  std::unique_ptr<grpc::health::v1::Health::Stub> health_;
};

TEST_F(ServiceTest, MeasureNeedsAnActiveCalibrationAndStoresNothingWithout) {
  v1::MeasureResponse response;
  const grpc::Status status = Measure(Request(SharedFrames().nominal_png, "R1"), &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << status.error_message();
  EXPECT_NE(status.error_message().find("RH-0001"), std::string::npos);
  EXPECT_EQ(StoredCount(), 0);

  // Capture refuses before the camera spends a frame on it: an empty spool folder would
  // otherwise answer UNAVAILABLE.
  ServerConfig config;
  config.camera.kind = "directory";
  config.camera.spool_dir = (dir_.path() / "spool").string();
  Start(config);
  v1::CaptureRequest capture;
  *capture.mutable_context() = Request({}, "R1").context();
  grpc::ClientContext capture_context;
  EXPECT_EQ(measurements_->Capture(&capture_context, capture, &response).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
}

TEST_F(ServiceTest, CalibrationsAreVersionedWithOneActivePerDevice) {
  v1::CalibrationRecord first, second;
  ASSERT_TRUE(Calibrate("RH-0001", false, &first).ok());
  EXPECT_EQ(first.version(), 1);
  EXPECT_TRUE(first.active()) << "a device's first version is made active";
  EXPECT_NEAR(first.pixel_pitch_um().value(), 9.857, 0.01);
  EXPECT_EQ(first.pillars_sha256().size(), 64u);
  ASSERT_TRUE(Calibrate("RH-0001", false, &second).ok());
  EXPECT_EQ(second.version(), 2);
  EXPECT_FALSE(second.active());

  grpc::ClientContext get_context;
  v1::GetCalibrationRequest get;
  get.set_device_id("RH-0001");
  v1::CalibrationRecord active;
  ASSERT_TRUE(calibrations_->GetCalibration(&get_context, get, &active).ok());
  EXPECT_EQ(active.version(), 1);

  grpc::ClientContext activate_context;
  v1::ActivateCalibrationRequest activate;
  activate.set_device_id("RH-0001");
  activate.set_version(2);
  v1::CalibrationRecord activated;
  ASSERT_TRUE(calibrations_->ActivateCalibration(&activate_context, activate, &activated).ok());
  EXPECT_TRUE(activated.active());
  // In process there is no certificate: the caller is this process, with full access.
  EXPECT_EQ(activated.created_by(), "anonymous@in-process");
  EXPECT_EQ(activated.activated_by(), "anonymous@in-process");

  grpc::ClientContext list_context;
  v1::ListCalibrationsRequest list;
  list.set_device_id("RH-0001");
  v1::ListCalibrationsResponse listed;
  ASSERT_TRUE(calibrations_->ListCalibrations(&list_context, list, &listed).ok());
  ASSERT_EQ(listed.calibrations_size(), 2);
  EXPECT_FALSE(listed.calibrations(0).active());
  EXPECT_TRUE(listed.calibrations(1).active());

  grpc::ClientContext unknown_context;
  activate.set_version(7);
  v1::CalibrationRecord unknown;
  EXPECT_EQ(calibrations_->ActivateCalibration(&unknown_context, activate, &unknown).error_code(),
            grpc::StatusCode::NOT_FOUND);
}

TEST_F(ServiceTest, CalibrateRejectsBadFramesWithAMessage) {
  v1::CalibrateRequest request;
  request.set_device_id("RH-0002");
  request.set_pillars_image("not a png");
  request.set_flat_image("not a png either");
  request.mutable_target()->set_pillar_pitch_um(3000);
  request.mutable_target()->set_pillar_height_um(300);
  request.mutable_target()->set_pillar_diameter_um(400);
  request.mutable_target()->set_rows(4);
  request.mutable_target()->set_cols(6);
  grpc::ClientContext context;
  v1::CalibrationRecord record;
  const grpc::Status status = calibrations_->Calibrate(&context, request, &record);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_FALSE(status.error_message().empty());
  grpc::ClientContext list_context;
  v1::ListCalibrationsResponse listed;
  ASSERT_TRUE(calibrations_->ListCalibrations(&list_context, {}, &listed).ok());
  EXPECT_EQ(listed.calibrations_size(), 0);
}

TEST_F(ServiceTest, MeasuresStoresAndReadsBack) {
  v1::CalibrationRecord calibration;
  ASSERT_TRUE(Calibrate("RH-0001", true, &calibration).ok());
  v1::MeasureRequest request = Request(SharedFrames().nominal_png, "R1", "job-1/R1");
  request.mutable_context()->set_part_x_mm(120.5);
  request.mutable_options()->set_return_overlay(true);
  v1::MeasureResponse response;
  ASSERT_TRUE(Measure(request, &response).ok());
  const v1::MeasurementRecord& record = response.record();
  EXPECT_FALSE(response.replayed());
  EXPECT_EQ(record.result().verdict(), v1::MeasurementResult::PASS) << record.result().reason();
  EXPECT_NEAR(record.result().mean_height_um(), 40.0, 1.5);
  EXPECT_EQ(record.calibration_version(), 1);
  EXPECT_EQ(record.result_id().size(), 36u);
  EXPECT_EQ(record.image_width_px(), 2048);
  EXPECT_GT(record.result().points_size(), 100);
  EXPECT_DOUBLE_EQ(record.context().part_x_mm(), 120.5);
  EXPECT_FALSE(record.context().has_part_y_mm());
  const core::ColourFrame overlay = core::DecodeFrame(std::span(
      reinterpret_cast<const std::uint8_t*>(response.overlay_png().data()), response.overlay_png().size()));
  EXPECT_EQ(overlay.red.cols, 2048);

  grpc::ClientContext get_context;
  v1::GetMeasurementRequest get;
  get.set_result_id(record.result_id());
  get.set_include_points(true);
  v1::MeasurementRecord read;
  ASSERT_TRUE(measurements_->GetMeasurement(&get_context, get, &read).ok());
  EXPECT_EQ(read.result().verdict(), record.result().verdict());
  EXPECT_NEAR(read.result().mean_height_um(), record.result().mean_height_um(), 1e-9);
  ASSERT_EQ(read.result().points_size(), record.result().points_size());
  EXPECT_NEAR(read.result().points(7).height_um(), record.result().points(7).height_um(), 1e-3);
  EXPECT_EQ(read.created_at().seconds(), record.created_at().seconds());

  grpc::ClientContext missing_context;
  get.set_result_id("00000000-0000-4000-8000-000000000000");
  EXPECT_EQ(measurements_->GetMeasurement(&missing_context, get, &read).error_code(),
            grpc::StatusCode::NOT_FOUND);
}

// How often each key of a `key=value key='quoted value' ...` log message occurs: a quoted value
// runs to the next quote (core::Quoted writes a quote inside a value as \x27... never raw).
std::map<std::string, int> KeyCounts(const std::string& message) {
  std::map<std::string, int> counts;
  std::size_t i = 0;
  while (i < message.size()) {
    const std::size_t space = message.find(' ', i), equals = message.find('=', i);
    if (equals == std::string::npos) break;
    if (space != std::string::npos && space < equals) {
      i = space + 1;
      continue;
    }
    ++counts[message.substr(i, equals - i)];
    i = equals + 1;
    if (i < message.size() && message[i] == '\'') i = message.find('\'', i + 1);
    if (i == std::string::npos) break;
    i = message.find(' ', i);
    if (i == std::string::npos) break;
    ++i;
  }
  return counts;
}

// Issue 23: a client's value is one key's value in the `measured` line, whatever it holds, in the
// text and in the JSON log format.
TEST_F(ServiceTest, AClientValueIsOneKeysValueInTheMeasuredLogLine) {
  v1::CalibrationRecord calibration;
  ASSERT_TRUE(Calibrate("RH-0001", true, &calibration).ok());
  const std::string forged = "P-INJ verdict=FAIL device=RH-FORGED";
  for (const std::string format : {"text", "json"}) {
    ConfigureLogging("info", format);
    v1::MeasureRequest request = Request(SharedFrames().nominal_png, "R-LOG-" + format);
    request.mutable_context()->set_part_number(forged);
    v1::MeasureResponse response;
    ::testing::internal::CaptureStderr();
    const grpc::Status status = Measure(request, &response);
    const std::string output = ::testing::internal::GetCapturedStderr();
    ASSERT_TRUE(status.ok()) << status.error_message();
    std::string line;
    std::istringstream lines(output);
    for (std::string l; std::getline(lines, l);)
      if (l.find("measured result_id=") != std::string::npos) line = l;
    ASSERT_FALSE(line.empty()) << format << ": " << output;
    std::string message = line.substr(line.find("measured result_id="));
    if (format == "json") message = nlohmann::json::parse(line).at("msg").get<std::string>();
    const std::map<std::string, int> counts = KeyCounts(message);
    for (const char* key : {"part", "verdict", "device", "rivet", "serial", "result_id"})
      EXPECT_EQ(counts.count(key) ? counts.at(key) : 0, 1) << format << " key " << key << ": " << message;
    EXPECT_NE(message.find("part='" + forged + "'"), std::string::npos) << format << ": " << message;
  }
  ConfigureLogging("info", "text");
}

TEST_F(ServiceTest, ARetryWithTheSameRequestIdIsAnsweredFromTheStore) {
  // Room for the four concurrent retries below to be admitted on any machine (the default on two
  // cores is one slot and two waiting, and a third waiting call would wait past the target).
  ServerConfig config;
  config.admission.max_in_flight = 2;
  config.admission.max_queued = 4;
  Start(config);
  v1::CalibrationRecord calibration;
  ASSERT_TRUE(Calibrate("RH-0001", true, &calibration).ok());
  v1::MeasureResponse first, retry, concurrent[4];
  ASSERT_TRUE(Measure(Request(SharedFrames().nominal_png, "R1", "job-7/R1"), &first).ok());
  ASSERT_TRUE(Measure(Request(SharedFrames().nominal_png, "R1", "job-7/R1"), &retry).ok());
  EXPECT_TRUE(retry.replayed());
  EXPECT_EQ(retry.record().result_id(), first.record().result_id());

  // Concurrent retries of a new job: one stored, every answer the same result.
  std::vector<std::thread> threads;
  grpc::Status statuses[4];
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] {
      statuses[i] = Measure(Request(SharedFrames().nominal_png, "R2", "job-8/R2"), &concurrent[i]);
    });
  }
  for (auto& thread : threads) thread.join();
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(statuses[i].ok()) << statuses[i].error_message();
    EXPECT_EQ(concurrent[i].record().result_id(), concurrent[0].record().result_id());
  }
  EXPECT_EQ(StoredCount(), 2);

  v1::MeasureResponse conflict;
  const grpc::Status status = Measure(Request(SharedFrames().nominal_png, "R3", "job-7/R1"), &conflict);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::ALREADY_EXISTS);
  EXPECT_NE(status.error_message().find("new request_id"), std::string::npos);
  EXPECT_EQ(StoredCount(), 2);
}

TEST_F(ServiceTest, BadRequestsGetInvalidArgumentStoreNothingAndTheServerStaysUp) {
  v1::CalibrationRecord calibration;
  ASSERT_TRUE(Calibrate("RH-0001", true, &calibration).ok());
  const std::vector<std::uint8_t>& png = SharedFrames().nominal_png;
  struct Case {
    const char* what;
    v1::MeasureRequest request;
    const char* message_part;
    grpc::StatusCode code = grpc::StatusCode::INVALID_ARGUMENT;
  };
  std::vector<Case> cases;
  cases.push_back({"empty image", Request({}, "R1"), "image"});
  cases.push_back(
      {"not a PNG", Request(std::vector<std::uint8_t>{'G', 'I', 'F', '8', '9', 'a'}, "R1"), "PNG"});
  std::vector<std::uint8_t> truncated(png.begin(), png.begin() + static_cast<std::ptrdiff_t>(png.size() / 2));
  cases.push_back({"truncated PNG", Request(truncated, "R1"), ""});
  cases.push_back({"no part", Request(png, "R1"), "part_number"});
  cases.back().request.mutable_context()->clear_part_number();
  cases.push_back({"no rivet", Request(png, ""), "rivet_id"});
  cases.push_back({"bad method", Request(png, "R1"), "method"});
  cases.back().request.mutable_options()->set_method("fastest");
  cases.push_back({"negative tolerance", Request(png, "R1"), "tolerance"});
  cases.back().request.mutable_options()->set_tolerance_um(-5);
  cases.push_back(
      {"unknown calibration version", Request(png, "R1"), "version", grpc::StatusCode::NOT_FOUND});
  cases.back().request.mutable_options()->set_calibration_version(9);
  const cv::Mat small(100, 120, CV_8UC3, cv::Scalar(90, 90, 90));
  cases.push_back({"wrong frame size", Request(core::EncodePng(small), "R1"), "2048"});
  for (const Case& c : cases) {
    v1::MeasureResponse response;
    const grpc::Status status = Measure(c.request, &response);
    EXPECT_EQ(status.error_code(), c.code) << c.what << ": " << status.error_message();
    EXPECT_NE(status.error_message().find(c.message_part), std::string::npos)
        << c.what << ": " << status.error_message();
  }
  EXPECT_EQ(StoredCount(), 0);
  v1::MeasureResponse response;
  EXPECT_TRUE(Measure(Request(png, "R1"), &response).ok()) << "still serving after the bad requests";
}

// The store rule (measurement_service.h): a result is stored if and only if the core finished
// it, whatever the caller's deadline. So a call whose deadline passes mid-way may or may not
// have been stored, and its retry under the same request id must settle it: the stored result
// (replayed) or a new measurement, never a second row and never an error.
TEST_F(ServiceTest, ARetryAfterDeadlineExceededReturnsTheOneStoredResult) {
  v1::CalibrationRecord calibration;
  ASSERT_TRUE(Calibrate("RH-0001", true, &calibration).ok());
  // How long a whole Measure takes here, warm (the faster of two): the deadlines below are
  // fractions of it, so that each passes at another stage of the call (before the decode, in the
  // core, near the store) whatever the machine's speed. Fixed deadlines of 10 to 55 ms stopped
  // passing at all once a Measure took 52 ms.
  double whole_ms = 1e9;
  for (const char* rivet : {"R-warm-1", "R-warm-2"}) {
    v1::MeasureResponse response;
    const auto start = std::chrono::steady_clock::now();
    ASSERT_TRUE(Measure(Request(SharedFrames().nominal_png, rivet), &response).ok());
    whole_ms =
        std::min(whole_ms,
                 std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  const int warm_rows = 2;
  int replayed = 0;
  for (int attempt = 0; attempt < 4; ++attempt) {
    const std::string request_id = "deadline-" + std::to_string(attempt);
    const v1::MeasureRequest request =
        Request(SharedFrames().nominal_png, "R" + std::to_string(attempt), request_id);
    grpc::ClientContext context;
    const double deadline_ms = whole_ms * (0.05 + 0.2 * attempt);  // 5 % to 65 % of a whole call
    context.set_deadline(std::chrono::system_clock::now() +
                         std::chrono::microseconds(static_cast<long long>(1000.0 * deadline_ms)));
    v1::MeasureResponse response;
    const grpc::Status status = measurements_->Measure(&context, request, &response);
    ASSERT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED)
        << "attempt " << attempt << ", deadline " << deadline_ms << " ms of a " << whole_ms << " ms call";
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // let the server finish the call
    const int stored_before_retry = StoredCount();

    // The retry may still meet the first call in flight on a loaded machine: then the two race
    // for the request id, and storage answers the loser with the winner's row.
    v1::MeasureResponse retry;
    const grpc::Status retried = Measure(request, &retry);
    ASSERT_TRUE(retried.ok()) << retried.error_message();
    EXPECT_EQ(StoredCount(), warm_rows + attempt + 1) << "one row per request id";
    if (stored_before_retry == warm_rows + attempt + 1) {
      EXPECT_TRUE(retry.replayed()) << "a result stored past the deadline is what the retry returns";
    }
    replayed += retry.replayed() ? 1 : 0;
  }
  std::printf("deadline attempts stored before the retry: %d of 4\n", replayed);
}

TEST_F(ServiceTest, OneThreadServesMeasurementsAndHealth) {
  ServerConfig config;
  config.admission.max_in_flight = 1;
  Start(config);
  v1::CalibrationRecord calibration;
  ASSERT_TRUE(Calibrate("RH-0001", true, &calibration).ok());
  v1::MeasureResponse response;
  const grpc::Status status = Measure(Request(SharedFrames().nominal_png, "R1"), &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(Health(), grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST_F(ServiceTest, CallsPastTheQueueAreRefusedWithARetryHintAndStoreNothing) {
  ServerConfig config;
  config.admission.max_in_flight = 1;
  config.admission.max_queued = 0;
  Start(config);
  v1::CalibrationRecord calibration;
  ASSERT_TRUE(Calibrate("RH-0001", true, &calibration).ok());

  constexpr int kClients = 4;
  std::vector<grpc::Status> statuses(kClients);
  std::vector<std::string> retry_after(kClients);
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.emplace_back([&, i] {
      grpc::ClientContext context;
      v1::MeasureResponse response;
      statuses[i] = measurements_->Measure(
          &context, Request(SharedFrames().nominal_png, "R" + std::to_string(i)), &response);
      const auto& trailers = context.GetServerTrailingMetadata();
      if (const auto it = trailers.find("retry-after-ms"); it != trailers.end()) {
        retry_after[i] = std::string(it->second.data(), it->second.size());
      }
    });
  }
  for (std::thread& client : clients) client.join();
  int admitted = 0, refused = 0;
  for (int i = 0; i < kClients; ++i) {
    if (statuses[i].ok()) {
      ++admitted;
      continue;
    }
    ASSERT_EQ(statuses[i].error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << statuses[i].error_message();
    EXPECT_NE(statuses[i].error_message().find("retry after about"), std::string::npos);
    EXPECT_GT(std::stoi(retry_after[i]), 0) << "trailing metadata retry-after-ms";
    ++refused;
  }
  EXPECT_GE(admitted, 1);
  EXPECT_GE(refused, 1) << "four calls at once on one slot without a queue";
  EXPECT_EQ(StoredCount(), admitted);
  EXPECT_EQ(Health(), grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST_F(ServiceTest, HealthIsNotServingWhileTheDatabaseCannotServe) {
  EXPECT_EQ(Health(), grpc::health::v1::HealthCheckResponse::SERVING);
  const std::string path = (dir_.path() / "rivet.db").string();
  const auto set_schema_version = [&](int version) {
    storage::Connection connection(path);
    connection.Execute("PRAGMA user_version=" + std::to_string(version));
  };
  const int version = [&] {
    storage::Connection connection(path);
    return storage::SchemaVersion(connection);
  }();
  const auto wait_for = [&](grpc::health::v1::HealthCheckResponse::ServingStatus wanted) {
    const auto give_up = std::chrono::steady_clock::now() + 3 * RivetServer::kHealthCheckInterval;
    while (Health() != wanted && std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return Health();
  };
  set_schema_version(version + 1);  // as a newer rivetd sharing the file would leave it
  EXPECT_EQ(wait_for(grpc::health::v1::HealthCheckResponse::NOT_SERVING),
            grpc::health::v1::HealthCheckResponse::NOT_SERVING);
  set_schema_version(version);
  EXPECT_EQ(wait_for(grpc::health::v1::HealthCheckResponse::SERVING),
            grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST_F(ServiceTest, CaptureFromASpoolFolderAndNoCameraIsUnavailable) {
  v1::CalibrationRecord calibration;
  ASSERT_TRUE(Calibrate("RH-0001", true, &calibration).ok());
  v1::CaptureRequest request;
  *request.mutable_context() = Request({}, "R1").context();
  grpc::ClientContext no_camera_context;
  v1::MeasureResponse response;
  EXPECT_EQ(measurements_->Capture(&no_camera_context, request, &response).error_code(),
            grpc::StatusCode::UNAVAILABLE);

  const std::filesystem::path spool = dir_.path() / "spool";
  std::filesystem::create_directories(spool);
  ServerConfig config;
  config.camera.kind = "directory";
  config.camera.spool_dir = spool.string();
  Start(config);  // same database: the device stays calibrated
  grpc::ClientContext empty_context;
  const grpc::Status empty = measurements_->Capture(&empty_context, request, &response);
  EXPECT_EQ(empty.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_NE(empty.error_message().find("spool"), std::string::npos);

  std::ofstream(spool / "0001.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(SharedFrames().proud150_png.data()),
             static_cast<std::streamsize>(SharedFrames().proud150_png.size()));
  grpc::ClientContext capture_context;
  ASSERT_TRUE(measurements_->Capture(&capture_context, request, &response).ok());
  EXPECT_EQ(response.record().result().verdict(), v1::MeasurementResult::FAIL);
  EXPECT_FALSE(std::filesystem::exists(spool / "0001.png"));
  EXPECT_TRUE(std::filesystem::exists(spool / "taken" / "0001.png"));
}

TEST_F(ServiceTest, PartStatisticsCountRivetsByTheirLatestMeasurement) {
  v1::CalibrationRecord calibration;
  ASSERT_TRUE(Calibrate("RH-0001", true, &calibration).ok());
  v1::MeasureResponse response;
  ASSERT_TRUE(Measure(Request(SharedFrames().nominal_png, "R1"), &response).ok());
  ASSERT_TRUE(Measure(Request(SharedFrames().proud150_png, "R2"), &response).ok());
  ASSERT_TRUE(Measure(Request(SharedFrames().proud150_png, "R3"), &response).ok());
  // R3 reworked: measured again, now within tolerance.
  ASSERT_TRUE(Measure(Request(SharedFrames().nominal_png, "R3"), &response).ok());

  grpc::ClientContext context;
  v1::GetPartStatisticsRequest request;
  request.set_part_number("P-100");
  v1::PartStatistics statistics;
  ASSERT_TRUE(statistics_->GetPartStatistics(&context, request, &statistics).ok());
  EXPECT_EQ(statistics.rivets_measured(), 3);
  EXPECT_EQ(statistics.current().pass(), 2);
  EXPECT_EQ(statistics.current().fail(), 1);
  EXPECT_EQ(statistics.all_measurements().fail(), 2);
  EXPECT_DOUBLE_EQ(statistics.tolerance_um(), 100.0);
  ASSERT_GE(statistics.worst_rivets_size(), 1);
  EXPECT_EQ(statistics.worst_rivets(0).rivet_id(), "R2");
  // Capability of the three current rivets (one aircraft: moving range), n stated.
  EXPECT_EQ(statistics.capability().sample_size(), 3);
  EXPECT_EQ(statistics.capability().within_method(), v1::Capability::MOVING_RANGE);
  EXPECT_TRUE(statistics.capability().has_pp());
  EXPECT_FALSE(statistics.capability().meaningful());  // 3 values: normality not tested
  // A confidence level outside (0, 1) is refused at the boundary, with the reason.
  grpc::ClientContext bad_context;
  request.set_confidence_level(1.0);
  const grpc::Status bad = statistics_->GetPartStatistics(&bad_context, request, &statistics);
  EXPECT_EQ(bad.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(bad.error_message().find("confidence_level"), std::string::npos) << bad.error_message();
  request.clear_confidence_level();

  grpc::ClientContext unknown_context;
  request.set_part_number("P-999");
  EXPECT_EQ(statistics_->GetPartStatistics(&unknown_context, request, &statistics).error_code(),
            grpc::StatusCode::NOT_FOUND);
  grpc::ClientContext parts_context;
  v1::ListPartsResponse parts;
  ASSERT_TRUE(statistics_->ListParts(&parts_context, {}, &parts).ok());
  ASSERT_EQ(parts.parts_size(), 1);
  EXPECT_EQ(parts.parts(0).rivet_count(), 3);
  EXPECT_EQ(parts.parts(0).measurement_count(), 4);
}

// The nominal scene with the blue projector dark: blue cannot be used, red alone measures.
std::vector<std::uint8_t> BlueDarkPng() {
  sim::Scene scene = sim::PresetScene("nominal");
  scene.seed = 1;
  scene.device.blue.power = 0.0;
  return core::EncodePng(sim::Render(scene).colour);
}

// Over a real TCP connection on loopback, not the in-process channel: which grids a result used,
// the degraded flag and count, and the per-projector lattice fields, from the core (two frames)
// and from a stored record whose every projector field is set.
TEST_F(ServiceTest, GridUseAndProjectorFieldsArriveOverLoopback) {
  v1::CalibrationRecord calibration;
  ASSERT_TRUE(Calibrate("RH-0001", true, &calibration).ok());
  const auto channel =
      grpc::CreateChannel("127.0.0.1:" + std::to_string(server_->port()), grpc::InsecureChannelCredentials());
  const auto measurements = v1::MeasurementService::NewStub(channel);
  const auto statistics = v1::StatisticsService::NewStub(channel);

  v1::MeasureResponse both, red_only;
  grpc::ClientContext both_context, red_only_context;
  ASSERT_TRUE(measurements->Measure(&both_context, Request(SharedFrames().nominal_png, "R1"), &both).ok());
  ASSERT_TRUE(measurements->Measure(&red_only_context, Request(BlueDarkPng(), "R2"), &red_only).ok());
  EXPECT_EQ(both.record().result().grids(), v1::MeasurementResult::BOTH_GRIDS);
  EXPECT_FALSE(both.record().result().degraded());
  // The head's figures: the nominal head is flat, covered all over, its model inside the tolerance.
  EXPECT_EQ(both.record().result().head_model(), "plane");
  EXPECT_GT(both.record().result().head_coverage(), 0.9);
  EXPECT_GT(both.record().result().head_model_max_abs_um(), 0.0);
  const v1::MeasurementResult& degraded = red_only.record().result();
  EXPECT_EQ(degraded.grids(), v1::MeasurementResult::RED_ONLY) << degraded.reason();
  EXPECT_TRUE(degraded.degraded());
  ASSERT_EQ(degraded.projectors_size(), 2);
  EXPECT_FALSE(degraded.projectors(1).usable());
  EXPECT_FALSE(degraded.projectors(1).problem().empty());

  // A record with every projector field set, stored beside the server in its database file.
  std::mt19937_64 rng = rivet::testing::MakeRng();
  storage::MeasurementRecord record = storage::testing::MakeMeasurement(rng, "res-set", "RH-0001", 1, 3, 0);
  record.context.part_number = "P-200";
  storage::OpenSqliteRepository((dir_.path() / "rivet.db").string())->AddMeasurement(record, nullptr);
  grpc::ClientContext get_context;
  v1::GetMeasurementRequest get;
  get.set_result_id("res-set");
  v1::MeasurementRecord read;
  ASSERT_TRUE(measurements->GetMeasurement(&get_context, get, &read).ok());
  EXPECT_EQ(read.result().grids(), v1::MeasurementResult::RED_ONLY);
  EXPECT_TRUE(read.result().degraded());
  ASSERT_EQ(read.result().projectors_size(), 2);
  const v1::ProjectorResult& red = read.result().projectors(0);
  const v1::ProjectorResult& blue = read.result().projectors(1);
  EXPECT_TRUE(red.lattice_fitted());
  EXPECT_FALSE(blue.lattice_fitted());
  EXPECT_EQ(red.pattern_offset_across_px(), record.result.red.pattern_offset_across_px);
  EXPECT_EQ(blue.pattern_offset_across_px(), record.result.blue.pattern_offset_across_px);
  EXPECT_NE(red.pattern_offset_across_px(), 0.0);
  EXPECT_EQ(red.saturated_crossing_count(), 7);
  EXPECT_EQ(blue.saturated_crossing_count(), 3);
  EXPECT_EQ(red.mislocated_crossing_count(), 2);
  EXPECT_EQ(blue.mislocated_crossing_count(), 1);
  EXPECT_EQ(read.result().head_model(), "plane+dome");
  EXPECT_EQ(read.result().head_coverage(), record.result.head_coverage);
  EXPECT_EQ(read.result().head_model_max_abs_um(), record.result.head_model_max_abs_um);
  EXPECT_FALSE(red.has_pattern_offset_across_um());  // the server leaves um to whoever has the pitch

  // R1 on both grids, R2 on red alone; R2 re-measured on both is no longer a degraded rivet.
  const auto part_statistics = [&] {
    grpc::ClientContext context;
    v1::GetPartStatisticsRequest request;
    request.set_part_number("P-100");
    v1::PartStatistics answer;
    EXPECT_TRUE(statistics->GetPartStatistics(&context, request, &answer).ok());
    return answer;
  };
  v1::PartStatistics stats = part_statistics();
  EXPECT_EQ(stats.degraded_rivets(), 1);
  EXPECT_EQ(stats.degraded_measurements(), 1);
  ASSERT_EQ(stats.rivets_size(), 2);
  EXPECT_FALSE(stats.rivets(0).degraded());
  EXPECT_EQ(stats.rivets(1).grids(), v1::MeasurementResult::RED_ONLY);
  EXPECT_TRUE(stats.rivets(1).degraded());
  ASSERT_EQ(stats.by_device_size(), 1);
  EXPECT_EQ(stats.by_device(0).degraded_measurements(), 1);
  grpc::ClientContext again_context;
  ASSERT_TRUE(measurements->Measure(&again_context, Request(SharedFrames().nominal_png, "R2"), &both).ok());
  stats = part_statistics();
  EXPECT_EQ(stats.degraded_rivets(), 0);
  EXPECT_EQ(stats.degraded_measurements(), 1);
}

TEST_F(ServiceTest, ArchivedFramesCanBeReanalysed) {
  v1::CalibrationRecord calibration;
  ASSERT_TRUE(Calibrate("RH-0001", true, &calibration).ok());
  v1::MeasureResponse plain;
  ASSERT_TRUE(Measure(Request(SharedFrames().nominal_png, "R1"), &plain).ok());
  EXPECT_FALSE(plain.record().image_archived());
  grpc::ClientContext refused_context;
  v1::GetOverlayRequest overlay_request;
  overlay_request.set_result_id(plain.record().result_id());
  v1::GetOverlayResponse overlay;
  EXPECT_EQ(measurements_->GetOverlay(&refused_context, overlay_request, &overlay).error_code(),
            grpc::StatusCode::NOT_FOUND);

  ServerConfig config;
  config.archive_images = true;
  Start(config);
  v1::MeasureResponse archived;
  ASSERT_TRUE(Measure(Request(SharedFrames().nominal_png, "R2"), &archived).ok());
  EXPECT_TRUE(archived.record().image_archived());
  grpc::ClientContext context;
  overlay_request.set_result_id(archived.record().result_id());
  ASSERT_TRUE(measurements_->GetOverlay(&context, overlay_request, &overlay).ok());
  const core::ColourFrame image = core::DecodeFrame(std::span(
      reinterpret_cast<const std::uint8_t*>(overlay.overlay_png().data()), overlay.overlay_png().size()));
  EXPECT_EQ(image.red.rows, 1500);
}

TEST_F(ServiceTest, AFrameOverTheSizeLimitIsResourceExhausted) {
  ServerConfig config;
  config.max_message_mib = 1;
  Start(config);
  v1::MeasureResponse response;
  const grpc::Status status =
      Measure(Request(std::vector<std::uint8_t>(2 * 1024 * 1024, 7), "R1"), &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
}

}  // namespace
}  // namespace rivet::server
