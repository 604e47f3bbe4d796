// A GigE Vision camera on loopback for the integration tests and the capture benchmark: Aravis's
// own GigE fake camera (GVCP on UDP port 3956 of the interface, GVSP to the client's port), with
// its buffers filled from a frame file (tests/fake_camera_support.h) instead of its test pattern.
//   fake_gige_camera --frame FRAME.png [--serial S] [--interface 127.0.0.1] [--genicam XML]
//                    [--frequency-hz 50]
// The frame: an 8/16-bit colour PNG (served as RGB8 / RGB16) or a 16-bit raw Bayer PNG
// (BayerRG12 or BayerRG16). Prints "ready" on stdout once it answers, then serves until SIGTERM
// or SIGINT. Exit 1 when it cannot start (a port already taken, an unknown interface).
#include <arv.h>
#include <signal.h>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <iostream>

#include "core/image/pixels.h"
#include "tests/fake_camera_support.h"

int main(int argc, char** argv) {
  CLI::App app("Aravis's GigE Vision fake camera serving one frame file");
  std::string frame_path, serial = "RIVET-GV1", interface = "127.0.0.1", genicam;
  double frequency_hz = 50.0;
  app.add_option("--frame", frame_path, "the frame to serve (PNG)")->required();
  app.add_option("--serial", serial, "the camera's serial number");
  app.add_option("--interface", interface, "network interface, by name or address");
  app.add_option("--genicam", genicam, "a GenICam XML of its own instead of Aravis's");
  app.add_option("--frequency-hz", frequency_hz, "how often it checks for a trigger and sends a frame");
  CLI11_PARSE(app, argc, argv);

  const cv::Mat image = cv::imread(frame_path, cv::IMREAD_UNCHANGED);
  if (image.empty()) {
    std::cerr << "fake_gige_camera: cannot read " << frame_path << "\n";
    return 1;
  }
  rivet::testing::FakeCameraFrames frames(rivet::core::PixelsFromImage(image));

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
  frames.Serve(fake);
  std::printf("ready\n");
  std::fflush(stdout);

  int signal_number = 0;
  sigwait(&stop, &signal_number);
  g_object_unref(camera);
  std::fprintf(stderr, "fake_gige_camera: served %d frames\n", frames.filled());
  return 0;
}
