// Capture end to end (trigger -> buffer -> measured -> stored -> answered) from a GenICam camera:
// Aravis's in-process fake camera ("Fake_1", nothing broadcast) showing the nominal simulated
// rivet (RGB8 2048 x 1500), behind rivetd's MeasurementService on a real SQLite file and a
// loopback port, called by one gRPC client, one Capture at a time. Two paths in one run:
//   pixels     the camera's pixels go to the core (rivetd since issue 12);
//   png        the same frames encoded to PNG by the camera and decoded by the service, as every
//              captured frame was before (the simulated camera encoded, MeasurementService decoded).
// Printed per path: end-to-end latency p50 / p99 / max as the client sees it, and the server's own
// split (acquisition_ms: waiting for the camera and converting or decoding; processing_ms: the
// measurement core alone) from the stored records.
// Also the server's overhead per Capture: its end-to-end time minus its own core time (the p50 of
// the differences, not the difference of the p50s), beside the acquisition p50.
//   capture_bench [--captures 100] [--frame-rate-hz 200] [--paths pixels,png] [--markdown]
// The fake camera fills a frame every 1 / frame-rate seconds whether triggered or not (it ignores
// its trigger in process): the wait for the next frame, on average half that period, is part of
// every Capture, as a real camera's exposure and read-out would be.
#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "core/calibration/calibrate.h"
#include "core/image/frame.h"
#include "core/image/pixels.h"
#include "core/sim/renderer.h"
#include "core/sim/scene.h"
#include "core/util/memory_policy.h"
#include "rivet/v1/measurement_service.grpc.pb.h"
#include "server/admission.h"
#include "server/cameras/genicam_camera.h"
#include "server/measurement_service.h"
#include "server/metrics.h"
#include "storage/repository.h"
#include "tests/fake_camera_support.h"
#include "tests/sim_support.h"

namespace rivet {
namespace {

// Today's path before issue 12: the camera hands over a PNG file, which the service decodes.
class PngRoundTripCamera final : public server::Camera {
 public:
  explicit PngRoundTripCamera(server::Camera& camera) : camera_(camera) {}
  server::CapturedFrame Capture(const std::string& scene) override {
    server::CapturedFrame frame = camera_.Capture(scene);
    frame.png = core::EncodePng(core::PixelsToImage(*frame.pixels));
    frame.pixels.reset();
    frame.pixel_owner.reset();
    return frame;
  }
  server::CameraDescription Describe() override { return camera_.Describe(); }
  std::string Kind() const override { return camera_.Kind(); }

 private:
  server::Camera& camera_;
};

double Percentile(std::vector<double> values, double fraction) {
  std::sort(values.begin(), values.end());
  const auto index = static_cast<std::size_t>(fraction * static_cast<double>(values.size() - 1) + 0.5);
  return values[std::min(index, values.size() - 1)];
}

struct PathResult {
  std::string path;
  int captures = 0, errors = 0;
  std::vector<double> end_to_end_ms, acquisition_ms, processing_ms;
  std::vector<double> overhead_ms;  // end to end minus the core, per Capture
};

PathResult RunPath(const std::string& path, const core::Calibration& calibration,
                   testing::FakeCameraFrames& frames, double frame_rate_hz, int captures,
                   const std::filesystem::path& folder) {
  std::unique_ptr<storage::Repository> repository =
      storage::OpenSqliteRepository((folder / (path + ".db")).string());
  repository->AddCalibration(calibration, true, "cn:capture-bench");
  server::GenicamOptions options;
  options.camera_id = "Fake_1";
  options.pixel_format = "RGB8";
  options.width_px = 2048;
  options.height_px = 1500;
  options.on_connect = [&](ArvCamera* camera) { frames.ServeInProcess(camera, frame_rate_hz); };
  server::GenicamCamera genicam(options);
  PngRoundTripCamera png(genicam);
  server::Camera& camera = path == "png" ? static_cast<server::Camera&>(png) : genicam;
  server::AdmissionController admission({});
  const server::AccessControl access({});  // plaintext on loopback: full access
  server::ServerMetrics metrics;           // observed but not served: the benchmark times the calls itself
  server::StreamGate streams({});
  server::MeasurementService service(*repository, camera, access, admission, streams, {}, metrics);
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
  builder.RegisterService(&service);
  const std::unique_ptr<grpc::Server> grpc_server = builder.BuildAndStart();
  auto stub = v1::MeasurementService::NewStub(
      grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials()));

  PathResult result;
  result.path = path;
  for (int i = -2; i < captures; ++i) {  // two warm-up captures first, not counted
    v1::CaptureRequest request;
    v1::MeasurementContext* c = request.mutable_context();
    c->set_aircraft_serial("MSN0001");
    c->set_part_number("P-BENCH");
    c->set_rivet_id("R" + std::to_string(i));
    c->set_device_id(calibration.device_id);
    v1::MeasureResponse response;
    grpc::ClientContext context;
    const auto start = std::chrono::steady_clock::now();
    const grpc::Status status = stub->Capture(&context, request, &response);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (i < 0) continue;
    ++result.captures;
    if (!status.ok()) {
      ++result.errors;
      std::fprintf(stderr, "capture %d: %s\n", i, status.error_message().c_str());
      continue;
    }
    result.end_to_end_ms.push_back(ms);
    result.acquisition_ms.push_back(response.record().acquisition_ms());
    result.processing_ms.push_back(response.record().processing_ms());
    result.overhead_ms.push_back(ms - response.record().processing_ms());
  }
  grpc_server->Shutdown();
  return result;
}

}  // namespace
}  // namespace rivet

int main(int argc, char** argv) {
  using namespace rivet;
  core::KeepFreedMemoryForReuse();  // as rivetd runs: freed frame buffers are reused
  CLI::App app("Capture end to end from Aravis's in-process fake camera, with and without a PNG round trip");
  int captures = 100;
  double frame_rate_hz = 200.0;
  bool markdown = false;
  std::vector<std::string> paths = {"pixels", "png"};
  app.add_option("--captures", captures, "Captures per path (after two warm-up ones)")
      ->check(CLI::Range(1, 100000));
  app.add_option("--frame-rate-hz", frame_rate_hz, "how often the fake camera fills a frame")
      ->check(CLI::Range(1.0, 1000.0));
  app.add_flag("--markdown", markdown, "print the table as Markdown");
  app.add_option("--paths", paths, "which paths to run, in order")
      ->delimiter(',')
      ->check(CLI::IsMember({"pixels", "png"}));
  app.allow_extras();  // make bench passes Google Benchmark's flags to every program
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::warn);

  std::printf("rendering the nominal rivet and the calibration frames...\n");
  sim::Scene scene = sim::PresetScene("nominal");
  scene.seed = 1;
  testing::FakeCameraFrames frames(core::PixelsFromImage(sim::Render(scene).colour));
  const testing::CalibrationFrames calibration_frames = testing::RenderCalibrationFrames({});
  const core::Calibration calibration = core::Calibrate(
      calibration_frames.pillars_png, calibration_frames.flat_png, calibration_frames.target, {});

  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / ("rivet-capture-bench-" + std::to_string(::getpid()));
  std::filesystem::create_directories(folder);
  std::vector<PathResult> results;
  for (const std::string& path : paths) {
    results.push_back(RunPath(path, calibration, frames, frame_rate_hz, captures, folder));
  }
  std::filesystem::remove_all(folder);

  const char* header =
      markdown ? "| path | captures | errors | p50 ms | p99 ms | max ms | acquisition p50 ms | core p50 ms | "
                 "overhead p50 ms |\n"
                 "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n"
               : "path     captures errors  p50_ms  p99_ms  max_ms  acquisition_p50_ms  core_p50_ms  "
                 "overhead_p50_ms\n";
  std::printf("\nfake camera at %.0f Hz, RGB8 2048 x 1500, one client, %d Captures per path\n%s",
              frame_rate_hz, captures, header);
  for (const PathResult& r : results) {
    if (r.end_to_end_ms.empty()) {
      std::printf("%s: every Capture failed\n", r.path.c_str());
      continue;
    }
    const double p50 = Percentile(r.end_to_end_ms, 0.5), p99 = Percentile(r.end_to_end_ms, 0.99);
    const double max = *std::max_element(r.end_to_end_ms.begin(), r.end_to_end_ms.end());
    const double acquisition = Percentile(r.acquisition_ms, 0.5), core = Percentile(r.processing_ms, 0.5);
    std::printf(markdown ? "| %s | %d | %d | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f |\n"
                         : "%-8s %8d %6d %7.1f %7.1f %7.1f %19.1f %12.1f %16.1f\n",
                r.path.c_str(), r.captures, r.errors, p50, p99, max, acquisition, core,
                Percentile(r.overhead_ms, 0.5));
  }
  if (results.size() == 2 && results[0].path == "pixels" && !results[0].end_to_end_ms.empty() &&
      !results[1].end_to_end_ms.empty()) {
    const double pixels = Percentile(results[0].end_to_end_ms, 0.5);
    const double png = Percentile(results[1].end_to_end_ms, 0.5);
    std::printf("p50 png / pixels: %.2f; pixels p50 minus its core p50: %.1f ms\n", png / pixels,
                pixels - Percentile(results[0].processing_ms, 0.5));
  }
  return 0;
}
