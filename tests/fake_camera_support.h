#pragma once
// Aravis's fake GenICam camera showing a chosen frame instead of its test pattern: the tests and
// the capture benchmark give it a frame the simulator rendered, so that a real rivet is measured
// through the whole Capture path (Aravis's fake stream in process, or GVCP/GVSP on loopback).
//
// Every buffer the fake camera fills becomes a copy of the frame when the camera's pixel format
// and region are the frame's; otherwise it is left as the camera found it, which GenicamCamera
// then refuses as a frame of another format or size. Aravis 0.8.26 leaves the size of a buffer
// filled this way at 0 (its fill callback cannot set it): GenicamCamera knows.
#include <atomic>

#include "core/image/pixels.h"

typedef struct _ArvCamera ArvCamera;
typedef struct _ArvFakeCamera ArvFakeCamera;

namespace rivet::testing {

class FakeCameraFrames {
 public:
  explicit FakeCameraFrames(core::PixelFrame frame) : frame_(std::move(frame)) {}

  // Installs the fill callback on `camera` (a GigE fake camera's, arv_gv_fake_camera_get_fake_camera).
  void Serve(ArvFakeCamera* camera);
  // The same for an in-process fake camera opened through Aravis ("Fake_1"); `frequency_hz`: how
  // often it fills a frame (its trigger frequency; Aravis's default is 25).
  void ServeInProcess(ArvCamera* camera, double frequency_hz = 25.0);

  const core::PixelFrame& frame() const { return frame_; }
  int filled() const { return filled_.load(); }
  // The fill callback's work: `buffer` is an ArvBuffer*.
  void Fill(void* buffer, unsigned pixel_format);

 private:
  const core::PixelFrame frame_;
  std::atomic<int> filled_{0};
};

}  // namespace rivet::testing
