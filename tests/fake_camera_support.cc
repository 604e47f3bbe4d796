#include "tests/fake_camera_support.h"

#include <arv.h>

#include <cstring>

namespace rivet::testing {
namespace {

void FillPattern(ArvBuffer* buffer, void* frames, guint32 /*exposure_us*/, guint32 /*gain*/,
                 ArvPixelFormat pixel_format) {
  static_cast<FakeCameraFrames*>(frames)->Fill(buffer, pixel_format);
}

}  // namespace

void FakeCameraFrames::Fill(void* buffer_pointer, unsigned pixel_format) {
  auto* buffer = static_cast<ArvBuffer*>(buffer_pointer);
  const core::PixelFrame& frame = frame_;
  if (pixel_format != static_cast<unsigned>(frame.format) ||
      arv_buffer_get_image_width(buffer) != frame.width_px ||
      arv_buffer_get_image_height(buffer) != frame.height_px) {
    return;
  }
  // The fake camera allocated the buffer for this format and region, so the frame fits.
  std::memcpy(const_cast<void*>(arv_buffer_get_data(buffer, nullptr)), frame.bytes.data(),
              frame.bytes.size());
  filled_.fetch_add(1);
}

void FakeCameraFrames::Serve(ArvFakeCamera* camera) {
  arv_fake_camera_set_fill_pattern(camera, &FillPattern, this);
}

void FakeCameraFrames::ServeInProcess(ArvCamera* camera, double frequency_hz) {
  ArvFakeCamera* fake = arv_fake_device_get_fake_camera(ARV_FAKE_DEVICE(arv_camera_get_device(camera)));
  arv_fake_camera_set_trigger_frequency(fake, frequency_hz);
  Serve(fake);
}

}  // namespace rivet::testing
