// A GigE Vision camera on loopback for the integration tests and the capture benchmark: Aravis's
// own GigE fake camera (GVCP on UDP port 3956 of the interface, GVSP to the client's port), with
// its buffers filled from a frame file (tests/fake_camera_support.h) instead of its test pattern.
//   fake_gige_camera --frame FRAME.png [--serial S] [--interface 127.0.0.1] [--genicam XML]
//                    [--frequency-hz 50] [--report-triggers]
// The frame: an 8/16-bit colour PNG (served as RGB8 / RGB16) or a 16-bit raw Bayer PNG
// (BayerRG12 or BayerRG16). The camera's sensor is the frame's size, and a pixel format Aravis's
// fake camera does not list (BayerRG12, BayerRG16, RGB16) is added to its GenICam XML (a copy of
// Aravis's own, written next to the frame), so that rivetd can ask for it by name.
// Prints "ready" on stdout once it answers, then serves until SIGTERM or SIGINT; with
// --report-triggers also "triggered" each time its TriggerSoftware register is set (the client's
// trigger taken; the camera clears it when it sends the frame). Exit 1 when it
// cannot start (a port already taken, an unknown interface).
#include <arv.h>
#include <signal.h>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>

#include "core/image/pixels.h"
#include "tests/fake_camera_support.h"

namespace {

// Aravis's fake camera XML with `format` among its PixelFormat entries; empty when it already is.
std::string XmlOffering(rivet::core::PixelFormat format) {
  ArvFakeCamera* reference = arv_fake_camera_new("XML");
  size_t size = 0;
  const char* text = arv_fake_camera_get_genicam_xml(reference, &size);
  std::string xml(text, size);
  g_object_unref(reference);
  const std::string name = rivet::core::PixelFormatName(format);
  if (xml.find("<EnumEntry Name=\"" + name + "\"") != std::string::npos) return {};
  const std::string anchor = "<Enumeration Name=\"PixelFormat\" NameSpace=\"Standard\">";
  const std::size_t at = xml.find(anchor);
  if (at == std::string::npos) return {};
  xml.insert(at + anchor.size(), "\n<EnumEntry Name=\"" + name + "\" NameSpace=\"Standard\"><Value>" +
                                     std::to_string(static_cast<std::uint32_t>(format)) +
                                     "</Value></EnumEntry>");
  return xml;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("Aravis's GigE Vision fake camera serving one frame file");
  std::string frame_path, serial = "RIVET-GV1", interface = "127.0.0.1", genicam;
  double frequency_hz = 50.0;
  bool report_triggers = false;
  app.add_option("--frame", frame_path, "the frame to serve (PNG)")->required();
  app.add_option("--serial", serial, "the camera's serial number");
  app.add_option("--interface", interface, "network interface, by name or address");
  app.add_option("--genicam", genicam, "a GenICam XML of its own instead of Aravis's");
  app.add_option("--frequency-hz", frequency_hz, "how often it checks for a trigger and sends a frame");
  app.add_flag("--report-triggers", report_triggers, "print \"triggered\" when a software trigger is taken");
  CLI11_PARSE(app, argc, argv);

  const cv::Mat image = cv::imread(frame_path, cv::IMREAD_UNCHANGED);
  if (image.empty()) {
    std::cerr << "fake_gige_camera: cannot read " << frame_path << "\n";
    return 1;
  }
  rivet::testing::FakeCameraFrames frames(rivet::core::PixelsFromImage(image));
  if (genicam.empty()) {
    if (const std::string xml = XmlOffering(frames.frame().format); !xml.empty()) {
      genicam = frame_path + ".genicam.xml";
      std::ofstream(genicam) << xml;
    }
  }

  // Blocked before Aravis starts its threads, so that only sigwait below sees them.
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGTERM);
  sigaddset(&stop, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);

  ArvGvFakeCamera* camera = arv_gv_fake_camera_new_full(interface.c_str(), serial.c_str(),
                                                        genicam.empty() ? nullptr : genicam.c_str());
  if (camera == nullptr || !arv_gv_fake_camera_is_running(camera)) {
    std::cerr << "fake_gige_camera: cannot serve on " << interface << " (UDP port 3956 taken?)\n";
    return 1;
  }
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(camera);
  arv_fake_camera_set_trigger_frequency(fake, frequency_hz);
  // The sensor is the frame: rivetd's default region (the whole sensor) is then the frame's.
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_WIDTH,
                                 static_cast<guint32>(frames.frame().width_px));
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_HEIGHT,
                                 static_cast<guint32>(frames.frame().height_px));
  frames.Serve(fake);
  std::printf("ready\n");
  std::fflush(stdout);
  std::atomic<bool> stopping{false};
  std::thread reporter;
  if (report_triggers) {
    reporter = std::thread([&] {
      guint32 last = 0;
      while (!stopping.load()) {
        guint32 value = 0;
        arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOFTWARE, &value);
        if (value != 0 && last == 0) {
          std::printf("triggered\n");
          std::fflush(stdout);
        }
        last = value;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    });
  }

  int signal_number = 0;
  sigwait(&stop, &signal_number);
  stopping.store(true);
  if (reporter.joinable()) reporter.join();
  g_object_unref(camera);
  std::fprintf(stderr, "fake_gige_camera: served %d frames\n", frames.filled());
  return 0;
}
