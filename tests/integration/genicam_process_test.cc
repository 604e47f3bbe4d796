// rivetd capturing from a GigE Vision camera over the network: the built rivetd with --camera
// genicam, opening by IP address (127.0.0.1: nothing is broadcast) Aravis's GigE fake camera
// (tests/integration/fake_gige_camera.cc), which serves a rivet the simulator rendered over real
// GVCP and GVSP on loopback; driven by the built rivetctl. The camera process is killed and
// started again under the running rivetd.
//
// GVCP's port is fixed (UDP 3956 on 127.0.0.1), so these tests hold a file lock while their
// camera runs: two runs at once on one machine take turns instead of answering each other.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "core/image/frame.h"
#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"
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

// The frame the camera serves and the device's calibration frames, rendered once per test
// process, lazily: a test that only grabs frames needs no calibration.
struct Files {
  TempDir dir;
  std::string nominal;      // the colour frame, 2048 x 1500 RGB, 8-bit
  std::string nominal_raw;  // the same acquisition's raw frame, 4096 x 3000 Bayer RGGB, 12-bit counts
  double truth_mean_height_um = 0.0;
  Files() {
    sim::Scene scene = sim::PresetScene("nominal");
    scene.seed = 1;
    sim::RenderOptions options;
    options.keep_raw = true;
    const sim::RenderedFrame rendered = sim::Render(scene, options);
    nominal = (dir.path() / "nominal.png").string();
    nominal_raw = (dir.path() / "nominal_raw.png").string();
    WriteBytes(nominal, core::EncodePng(rendered.colour));
    WriteBytes(nominal_raw, core::EncodePng(rendered.raw));
    truth_mean_height_um = sim::ComputeRivetTruth(scene).mean_height_um;
  }
  struct Calibration {
    std::string pillars, flat, target;
  };
  const Calibration& calibration() const {
    static const Calibration files = [this] {
      const CalibrationFrames frames = RenderCalibrationFrames({});
      Calibration c{(dir.path() / "pillars.png").string(), (dir.path() / "flat.png").string(),
                    (dir.path() / "target.json").string()};
      WriteBytes(c.pillars, frames.pillars_png);
      WriteBytes(c.flat, frames.flat_png);
      std::ofstream(c.target) << sim::TargetSpecJson(sim::CalibrationSetSpec{}.target).dump();
      return c;
    }();
    return files;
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

// A GigE fake camera as a child process: fake_gige_camera (started once it printed "ready"), or
// Aravis's own arv-fake-gv-camera-0.8 (its test pattern; it says nothing when it is up).
class FakeCamera {
 public:
  static std::unique_ptr<FakeCamera> Serving(const std::string& frame, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {(BinaryDir().parent_path() / "tests" / "fake_gige_camera").string(),
                                     "--frame", frame, "--serial", "RIVET-GV1"};
    args.insert(args.end(), extra.begin(), extra.end());
    return std::make_unique<FakeCamera>(args, true);
  }
  static std::unique_ptr<FakeCamera> Stock(int lost_packets_per_thousand) {
    return std::make_unique<FakeCamera>(
        std::vector<std::string>{"/usr/bin/arv-fake-gv-camera-0.8", "-i", "127.0.0.1", "-s", "LOSSY", "-r",
                                 std::to_string(lost_packets_per_thousand)},
        false);
  }

  FakeCamera(std::vector<std::string> args, bool says_ready) {
    int out[2];
    if (::pipe(out) != 0) throw std::runtime_error("pipe failed");
    pid_ = ::fork();
    if (pid_ == 0) {
      if (says_ready) ::dup2(out[1], STDOUT_FILENO);
      ::close(out[0]);
      ::close(out[1]);
      std::vector<char*> argv;
      for (std::string& arg : args) argv.push_back(arg.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      std::_Exit(127);
    }
    ::close(out[1]);
    if (!says_ready) {
      ::close(out[0]);
      ready_ = pid_ > 0;
      return;
    }
    output_ = ::fdopen(out[0], "r");
    ready_ = NextLine(std::chrono::seconds(60)) == "ready";
  }
  ~FakeCamera() {
    Kill(SIGTERM);
    if (output_ != nullptr) std::fclose(output_);
  }
  FakeCamera(const FakeCamera&) = delete;
  FakeCamera& operator=(const FakeCamera&) = delete;

  bool ready() const { return ready_; }
  // The camera's next line on stdout ("triggered" with --report-triggers), without its newline;
  // empty when none comes within `wait`.
  std::string NextLine(std::chrono::milliseconds wait) {
    if (output_ == nullptr) return {};
    pollfd readable{::fileno(output_), POLLIN, 0};
    if (::poll(&readable, 1, static_cast<int>(wait.count())) != 1) return {};
    char line[64] = {};
    if (std::fgets(line, sizeof(line), output_) == nullptr) return {};
    std::string text(line);
    if (!text.empty() && text.back() == '\n') text.pop_back();
    return text;
  }
  // SIGKILL: the camera is gone without a word to its client.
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
  FILE* output_ = nullptr;
};

// TCP SYNs on loopback, a few thousand a second, as a host where other programs connect to each
// other sends: non-blocking connects to a listener whose accept queue is full (so the kernel drops
// each SYN and nothing else is sent), each socket closed at once. A GigE Vision stream of Aravis's
// packet socket reads such SYNs until its filter is attached, and a SYN read first made Aravis
// discard the fake camera's frames as late (issue 23 item 6).
class LoopbackSyns {
 public:
  LoopbackSyns() {
    listener_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof(address);
    if (listener_ < 0 || ::bind(listener_, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0 ||
        ::listen(listener_, 0) != 0 ||
        ::getsockname(listener_, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
      throw std::runtime_error("cannot listen on loopback");
    }
    // The one connection the queue holds; the SYNs after it are dropped.
    filler_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    ::connect(filler_, reinterpret_cast<sockaddr*>(&address), sizeof(address));
    thread_ = std::thread([this, address] {
      while (!stop_.load()) {
        const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
        if (s >= 0) {
          if (::connect(s, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0)
            sent_.fetch_add(1);
          ::close(s);
        }
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    });
  }
  ~LoopbackSyns() {
    stop_.store(true);
    thread_.join();
    ::close(filler_);
    ::close(listener_);
  }
  LoopbackSyns(const LoopbackSyns&) = delete;
  LoopbackSyns& operator=(const LoopbackSyns&) = delete;
  int sent() const { return sent_.load(); }

 private:
  int listener_ = -1, filler_ = -1;
  std::atomic<bool> stop_{false};
  std::atomic<int> sent_{0};
  std::thread thread_;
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

  static std::vector<std::string> CameraArgs(int timeout_ms = 2000) {
    return {"--camera",
            "genicam",
            "--camera-id",
            "127.0.0.1",
            "--camera-pixel-format",
            "RGB8",
            "--camera-width",
            "2048",
            "--camera-height",
            "1500",
            "--camera-timeout-ms",
            std::to_string(timeout_ms),
            "--camera-packet-size",
            "8192"};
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

// The head's own format with rivetd's defaults: the camera's whole 4096 x 3000 sensor as 12-bit
// Bayer, 24.6 MB a frame through GVSP, binned by the server. Then the camera dies and comes back.
TEST_F(GenicamProcessTest, CapturesTheHeadsFrameOverGigEVisionAndReconnectsAfterTheCameraWasGone) {
  const Files& files = SharedFiles();
  const GvcpPortLock lock;
  auto camera = FakeCamera::Serving(files.nominal_raw);
  ASSERT_TRUE(camera->ready()) << "fake_gige_camera did not start";
  // Loopback takes datagrams up to 64 KiB: 8 KiB packets cut a frame into 3,000, not 17,600.
  ServerProcess server({"--camera", "genicam", "--camera-id", "127.0.0.1", "--camera-packet-size", "8192"});
  const Files::Calibration& calibration = files.calibration();
  const CommandResult calibrated =
      Ctl(server.address(), {"--timeout", "600", "calibrate", "--pillars", calibration.pillars, "--flat",
                             calibration.flat, "--target", calibration.target, "--device-id", "RH-0001"});
  ASSERT_EQ(calibrated.exit_code, 0) << calibrated.output;

  const CommandResult first = Capture(server.address(), "R1");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const nlohmann::json record = LastJsonObject(first.output)["record"];
  ASSERT_TRUE(record.is_object()) << first.output;
  const double height_um = record["result"]["meanHeightUm"].get<double>();
  std::printf("captured BayerRG12 4096 x 3000 over GigE Vision: mean height %.3f um, scene truth %.3f um\n",
              height_um, files.truth_mean_height_um);
  EXPECT_NEAR(height_um, files.truth_mean_height_um, 1.0);
  EXPECT_EQ(record["imageWidthPx"], 2048);
  EXPECT_EQ(record["acquisition"]["cameraSerial"], "RIVET-GV1") << record.dump();
  EXPECT_EQ(record["acquisition"]["cameraModel"], "Fake");
  EXPECT_EQ(record["acquisition"]["pixelFormat"], "BayerRG12");

  // What an engineer setting up the head sees.
  const CommandResult info = Ctl(server.address(), {"camera", "info"});
  ASSERT_EQ(info.exit_code, 0) << info.output;
  for (const char* expected :
       {"genicam", "RIVET-GV1", "GigEVision", "127.0.0.1", "4096 x 3000", "BayerRG12"}) {
    EXPECT_NE(info.output.find(expected), std::string::npos) << expected << " in\n" << info.output;
  }
  const CommandResult settings = Ctl(server.address(), {"camera", "settings"});
  ASSERT_EQ(settings.exit_code, 0) << settings.output;
  EXPECT_NE(settings.output.find("4096 x 3000"), std::string::npos) << settings.output;
  EXPECT_NE(settings.output.find("8192"), std::string::npos) << settings.output;  // the packet size
  const std::string grabbed = (files.dir.path() / "grabbed.png").string();
  const CommandResult grab = Ctl(server.address(), {"camera", "grab", "-o", grabbed});
  ASSERT_EQ(grab.exit_code, 0) << grab.output;
  EXPECT_EQ(cv::norm(cv::imread(grabbed, cv::IMREAD_UNCHANGED),
                     cv::imread(files.nominal_raw, cv::IMREAD_UNCHANGED), cv::NORM_INF),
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

  camera = FakeCamera::Serving(files.nominal_raw);
  ASSERT_TRUE(camera->ready());
  const CommandResult again = Capture(server.address(), "R2");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NEAR(LastJsonObject(again.output)["record"]["result"]["meanHeightUm"].get<double>(),
              files.truth_mean_height_um, 1.0);
  const CommandResult listed = Ctl(server.address(), {"history", "--part", "P-100", "--format", "csv"});
  EXPECT_EQ(std::count(listed.output.begin(), listed.output.end(), '\n'), 3)
      << listed.output;  // header + R1 + R2
}

// Killed while a Capture waits for its frame: the camera (at one frame every 2 s) has taken the
// trigger but not yet sent the frame. Alive, it would have sent it within the 3 s rivetd waits.
// The camera is killed once it says it took the trigger (--report-triggers), not at a fixed time:
// under load (two CPU hogs, other builds, load 8) rivetctl and rivetd took over the 1 s this test
// waited before, and the camera died before the trigger's GVCP write was answered (3 of 4 runs
// failed with "did not take the software trigger").
TEST_F(GenicamProcessTest, ACameraKilledMidAcquisitionIsUnavailableThenServesAgain) {
  const Files& files = SharedFiles();
  const GvcpPortLock lock;
  auto camera = FakeCamera::Serving(files.nominal, {"--frequency-hz", "0.5", "--report-triggers"});
  ASSERT_TRUE(camera->ready());
  ServerProcess server(CameraArgs(3000));
  // A first frame comes at once (until it has sent one, the fake camera looks for a trigger every
  // 0.1 s); from then on it sends at whole multiples of its period (2 s) of the wall clock.
  const std::string grabbed = (files.dir.path() / "mid.png").string();
  ASSERT_EQ(Ctl(server.address(), {"camera", "grab", "-o", grabbed}).exit_code, 0);
  std::filesystem::remove(grabbed);
  while (!camera->NextLine(std::chrono::milliseconds(100)).empty()) {
  }
  // Start just after a period's start, and kill the camera as soon as it took the trigger, at
  // least 0.2 s before its frame is due; a trigger later than that is a period lost, tried again.
  const auto period = std::chrono::seconds(2);
  CommandResult gone;
  bool killed = false;
  for (int attempt = 0; attempt < 5 && !killed; ++attempt) {
    const auto now = std::chrono::system_clock::now().time_since_epoch();
    std::this_thread::sleep_for(period - now % period + std::chrono::milliseconds(100));
    auto grab = std::async(std::launch::async, [&] {
      return Ctl(server.address(), {"camera", "grab", "-o", grabbed});
    });
    if (camera->NextLine(std::chrono::milliseconds(1700)) == "triggered") {
      camera->Kill(SIGKILL);
      killed = true;
    }
    gone = grab.get();
    if (!killed) {
      std::printf("attempt %d: the trigger came too late; the frame was sent\n", attempt + 1);
      std::filesystem::remove(grabbed);
      while (!camera->NextLine(std::chrono::milliseconds(100)).empty()) {
      }
    }
  }
  ASSERT_TRUE(killed) << "the camera never took a trigger 0.2 s before its frame was due";
  EXPECT_EQ(gone.exit_code, 3) << gone.output;
  EXPECT_NE(gone.output.find("no frame from camera '127.0.0.1' within 3000 ms"), std::string::npos)
      << gone.output;
  EXPECT_FALSE(std::filesystem::exists(grabbed));

  camera = FakeCamera::Serving(files.nominal);
  ASSERT_TRUE(camera->ready());
  const CommandResult again = Ctl(server.address(), {"camera", "grab", "-o", grabbed});
  EXPECT_EQ(again.exit_code, 0) << again.output;
}

// Aravis's own fake camera losing 10 % of its GVSP packets: every frame of its 512 x 512 test
// pattern (about 560 packets) arrives incomplete, so each is retried and none is handed over.
// Loopback carries TCP SYNs all along (LoopbackSyns): as root (Aravis's packet socket) each of
// rivetd's first streams reads some of them before its filter is attached; rivetd closes such a
// stream and opens another (GenicamCamera's OpenStream), the last one on a UDP socket. Before,
// a SYN read first made the grab wait out --camera-timeout-ms ("no frame from camera within"):
// 8 of 8 runs with the SYNs, 1 of 12 under two CPU hogs with other loopback traffic.
TEST_F(GenicamProcessTest, FramesLosingPacketsAreRetriedThenRefused) {
  const GvcpPortLock lock;
  const LoopbackSyns syns;
  auto camera = FakeCamera::Stock(100);
  ASSERT_TRUE(camera->ready());
  const TempDir logs;
  const std::string log = (logs.path() / "rivetd.log").string();
  ServerProcess server(
      {"--camera", "genicam", "--camera-id", "127.0.0.1", "--camera-pixel-format", "RGB8", "--camera-width",
       "512", "--camera-height", "512", "--camera-timeout-ms", "5000", "--camera-retries", "2"},
      "", {}, log);
  CommandResult info;
  for (int attempt = 0; attempt < 20; ++attempt) {  // the stock camera says nothing once it is up
    info = Ctl(server.address(), {"camera", "info"});
    if (info.exit_code == 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find("LOSSY"), std::string::npos) << info.output;
  const CommandResult grab = Ctl(server.address(), {"camera", "grab", "-o", "/dev/null"});
  EXPECT_EQ(grab.exit_code, 3) << grab.output;
  EXPECT_NE(grab.output.find("sent 3 incomplete or corrupt frames in a row"), std::string::npos)
      << grab.output;
  std::ifstream in(log);
  const std::string logged((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::size_t replaced = 0;
  for (std::size_t at = logged.find("datagrams before"); at != std::string::npos;
       at = logged.find("datagrams before", at + 1)) {
    ++replaced;
  }
  std::printf("%d SYNs sent on loopback during the test; rivetd replaced %zu streams that had read some\n",
              syns.sent(), replaced);
  EXPECT_GT(syns.sent(), 100);
}

}  // namespace
}  // namespace rivet::testing
