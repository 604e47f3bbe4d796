// rivetd capturing from a GigE Vision camera over the network: the built rivetd with --camera
// genicam, opening by IP address (127.0.0.1: nothing is broadcast) Aravis's GigE fake camera
// (tests/integration/fake_gige_camera.cc), which serves a rivet the simulator rendered over real
// GVCP and GVSP on loopback; driven by the built rivetctl. The camera process is killed and
// started again under the running rivetd.
//
// GVCP's port is fixed (UDP 3956 on 127.0.0.1), so these tests hold a file lock while their
// camera runs: two runs at once on one machine take turns instead of answering each other.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "core/sim/calibration_set.h"
#include "core/sim/scene.h"
#include "core/sim/truth.h"
#include "tests/integration/server_process.h"
#include "tests/sim_support.h"

namespace rivet::testing {
namespace {

void WriteBytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

struct Files {
  TempDir dir;
  std::string pillars, flat, target, nominal;
  double truth_mean_height_um = 0.0;
  Files() {
    const CalibrationFrames calibration = RenderCalibrationFrames({});
    pillars = (dir.path() / "pillars.png").string();
    flat = (dir.path() / "flat.png").string();
    target = (dir.path() / "target.json").string();
    nominal = (dir.path() / "nominal.png").string();
    WriteBytes(pillars, calibration.pillars_png);
    WriteBytes(flat, calibration.flat_png);
    std::ofstream(target) << sim::TargetSpecJson(sim::CalibrationSetSpec{}.target).dump();
    WriteBytes(nominal, RenderPresetPng("nominal", 1));
    sim::Scene scene = sim::PresetScene("nominal");
    scene.seed = 1;
    truth_mean_height_um = sim::ComputeRivetTruth(scene).mean_height_um;
  }
};

const Files& SharedFiles() {
  static const Files files;
  return files;
}

// The one GVCP port of the loopback interface, held for a test's whole run.
class GvcpPortLock {
 public:
  GvcpPortLock()
      : fd_(::open("/tmp/rivet-test-gvcp-127.0.0.1-3956.lock", O_CREAT | O_RDWR | O_CLOEXEC, 0666)) {
    if (fd_ >= 0) ::flock(fd_, LOCK_EX);
  }
  ~GvcpPortLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  GvcpPortLock(const GvcpPortLock&) = delete;
  GvcpPortLock& operator=(const GvcpPortLock&) = delete;

 private:
  int fd_;
};

// fake_gige_camera as a child process, started when it printed "ready".
class FakeCamera {
 public:
  explicit FakeCamera(const std::string& frame) {
    int out[2];
    if (::pipe(out) != 0) throw std::runtime_error("pipe failed");
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(out[1], STDOUT_FILENO);
      ::close(out[0]);
      ::close(out[1]);
      const std::string binary = (BinaryDir().parent_path() / "tests" / "fake_gige_camera").string();
      ::execl(binary.c_str(), binary.c_str(), "--frame", frame.c_str(), "--serial", "RIVET-GV1", nullptr);
      std::_Exit(127);
    }
    ::close(out[1]);
    FILE* output = ::fdopen(out[0], "r");
    char line[64] = {};
    ready_ = output != nullptr && std::fgets(line, sizeof(line), output) != nullptr &&
             std::string(line) == "ready\n";
    if (output != nullptr) std::fclose(output);
  }
  ~FakeCamera() { Kill(SIGTERM); }
  FakeCamera(const FakeCamera&) = delete;
  FakeCamera& operator=(const FakeCamera&) = delete;

  bool ready() const { return ready_; }
  // SIGKILL: the camera is gone mid-acquisition, without a word to its client.
  void Kill(int signal_number) {
    if (pid_ <= 0) return;
    ::kill(pid_, signal_number);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
  }

 private:
  int pid_ = -1;
  bool ready_ = false;
};

class GenicamProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const char* external = std::getenv("RIVET_TEST_ADDRESS"); external != nullptr && *external != '\0') {
      GTEST_SKIP() << "needs a rivetd of its own started with --camera genicam";
    }
  }

  CommandResult Ctl(const std::string& address, std::vector<std::string> args) {
    args.insert(args.begin(), {(BinaryDir() / "rivetctl").string(), "--address", address});
    return RunCommand(args);
  }

  static std::vector<std::string> CameraArgs() {
    return {"--camera", "genicam", "--camera-id", "127.0.0.1", "--camera-pixel-format", "RGB8",
            "--camera-width", "2048", "--camera-height", "1500", "--camera-timeout-ms", "2000",
            // Loopback takes datagrams up to 64 KiB: 8 KiB packets cut a frame into 1,125, not 6,600.
            "--camera-packet-size", "8192"};
  }

  CommandResult Capture(const std::string& address, const std::string& rivet) {
    return Ctl(address, {"capture", "--device", "RH-0001", "--serial", "MSN0001", "--part", "P-100",
                         "--rivet", rivet, "--json"});
  }
};

nlohmann::json LastJsonObject(const std::string& output) {
  const std::size_t start = output.find('{');
  if (start == std::string::npos) return {};
  return nlohmann::json::parse(output.substr(start), nullptr, false);
}

TEST_F(GenicamProcessTest, CapturesARivetOverGigEVisionAndReconnectsAfterTheCameraWasGone) {
  const Files& files = SharedFiles();
  const GvcpPortLock lock;
  auto camera = std::make_unique<FakeCamera>(files.nominal);
  ASSERT_TRUE(camera->ready()) << "fake_gige_camera did not start";
  ServerProcess server(CameraArgs());
  const CommandResult calibrated =
      Ctl(server.address(), {"calibrate", "--pillars", files.pillars, "--flat", files.flat, "--target",
                             files.target, "--device-id", "RH-0001"});
  ASSERT_EQ(calibrated.exit_code, 0) << calibrated.output;

  const CommandResult first = Capture(server.address(), "R1");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const nlohmann::json record = LastJsonObject(first.output)["record"];
  ASSERT_TRUE(record.is_object()) << first.output;
  const double height_um = record["result"]["meanHeightUm"].get<double>();
  std::printf("captured over GigE Vision: mean height %.3f um, scene truth %.3f um\n", height_um,
              files.truth_mean_height_um);
  EXPECT_NEAR(height_um, files.truth_mean_height_um, 1.0);
  EXPECT_EQ(record["acquisition"]["cameraSerial"], "RIVET-GV1") << record.dump();
  EXPECT_EQ(record["acquisition"]["cameraModel"], "Fake");
  EXPECT_EQ(record["acquisition"]["pixelFormat"], "RGB8");

  // What an engineer setting up the head sees.
  const CommandResult info = Ctl(server.address(), {"camera", "info"});
  ASSERT_EQ(info.exit_code, 0) << info.output;
  for (const char* expected : {"genicam", "RIVET-GV1", "GigEVision", "127.0.0.1", "RGB8"}) {
    EXPECT_NE(info.output.find(expected), std::string::npos) << expected << " in\n" << info.output;
  }
  const CommandResult settings = Ctl(server.address(), {"camera", "settings"});
  ASSERT_EQ(settings.exit_code, 0) << settings.output;
  EXPECT_NE(settings.output.find("2048 x 1500"), std::string::npos) << settings.output;
  EXPECT_NE(settings.output.find("8192"), std::string::npos) << settings.output;  // the packet size
  const std::string grabbed = (files.dir.path() / "grabbed.png").string();
  const CommandResult grab = Ctl(server.address(), {"camera", "grab", "-o", grabbed});
  ASSERT_EQ(grab.exit_code, 0) << grab.output;
  EXPECT_EQ(cv::norm(cv::imread(grabbed, cv::IMREAD_UNCHANGED),
                     cv::imread(files.nominal, cv::IMREAD_UNCHANGED), cv::NORM_INF),
            0.0)
      << "the grabbed frame is the one the camera sent";

  // Stored with the result.
  const CommandResult history = Ctl(server.address(), {"history", "--part", "P-100", "--format", "json"});
  ASSERT_EQ(history.exit_code, 0) << history.output;
  EXPECT_NE(history.output.find("RIVET-GV1"), std::string::npos) << history.output;

  camera->Kill(SIGKILL);
  const CommandResult gone = Capture(server.address(), "R2");
  EXPECT_EQ(gone.exit_code, 3) << gone.output;  // UNAVAILABLE: retry later
  EXPECT_NE(gone.output.find("127.0.0.1"), std::string::npos) << gone.output;

  camera = std::make_unique<FakeCamera>(files.nominal);
  ASSERT_TRUE(camera->ready());
  const CommandResult again = Capture(server.address(), "R2");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NEAR(LastJsonObject(again.output)["record"]["result"]["meanHeightUm"].get<double>(),
              files.truth_mean_height_um, 1.0);
  const CommandResult listed = Ctl(server.address(), {"history", "--part", "P-100", "--format", "csv"});
  EXPECT_EQ(std::count(listed.output.begin(), listed.output.end(), '\n'), 3)
      << listed.output;  // header + R1 + R2
}

}  // namespace
}  // namespace rivet::testing
