#pragma once
// The settings of a GenICam camera (rivetd --camera genicam), apart from the camera itself
// (server/cameras/genicam_camera.h) so that the configuration needs no Aravis header.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

// Aravis's camera object (arvcamera.h), declared under Aravis's own (reserved) name to keep arv.h out.
typedef struct _ArvCamera ArvCamera;  // NOLINT(bugprone-reserved-identifier)

namespace rivet::server {

struct GenicamOptions {
  // Which camera: an Aravis device id ("Vendor-Model-Serial", e.g. "Basler-21234567"), a serial
  // number, or an IP address (GigE Vision, opened directly: nothing is broadcast). "Fake_1"
  // is Aravis's in-process fake camera; it disables the GigE Vision and USB3 Vision interfaces.
  std::string camera_id;
  // GenICam PFNC name: BayerRG8, BayerRG12, BayerRG12p, BayerRG16, RGB8 or RGB16 (what the core
  // takes, core/image/pixels.h); the camera must offer it.
  std::string pixel_format = "BayerRG12";
  // The frame's size, px (photosites for Bayer formats); 0: the sensor's whole width / height.
  // The region starts at the sensor's top-left corner.
  int width_px = 0;
  int height_px = 0;
  // Exposure time, us, and gain in the camera's unit (dB for "Gain", steps for "GainRaw"); unset:
  // as the camera has them. Setting one turns the camera's automatic control of it off.
  std::optional<double> exposure_us;
  std::optional<double> gain;
  // "software": one software trigger per Capture (TriggerMode On, TriggerSource Software), so a
  // frame is exposed when it is asked for; "free-run": the camera streams (TriggerMode Off) and
  // Capture takes the next complete frame.
  std::string trigger = "software";
  // How long Capture waits for a frame after its trigger, ms.
  int frame_timeout_ms = 2000;
  // GigE Vision stream packet size, bytes (GevSCPSPacketSize); 0: as the camera has it. Jumbo
  // frames (e.g. 8192) need a network whose MTU takes them.
  int packet_size_bytes = 0;
  // Buffers allocated at connection and reused for every frame of it.
  int buffer_count = 3;
  // A frame's buffer is lent to its measurement rather than copied out (9 MB, about 1.5 ms) while
  // at least this many others stay queued in the stream for the next frames; past that (more
  // measurements in flight than buffers to spare) the frame is copied and its buffer requeued.
  int queued_buffers_kept = 2;
  // Incomplete or corrupt buffers retried (with a new trigger) within one Capture before it is
  // refused; none of them is ever measured.
  int max_retries = 3;
  // A float setting read back may differ by this fraction of its value (cameras quantise the
  // exposure time to their line period) before the camera is said not to hold it.
  double read_back_tolerance = 0.01;
  // Called with each new connection's camera once its settings are applied, before acquisition
  // starts (the tests give Aravis's fake camera its frames here). Empty: nothing.
  std::function<void(ArvCamera*)> on_connect;

  // Empty when usable, otherwise what to fix, naming the rivetd flag.
  std::string Check() const;
};

// What an engineer setting up a head asks of the camera (rivetctl camera info / settings).
struct GenicamDescription {
  std::string camera_id;                                        // as configured
  std::string vendor, model, serial, device_version, protocol;  // protocol: "GigEVision", "USB3Vision", ...
  std::string address;                                          // GigE: the camera's IP address
  int sensor_width_px = 0, sensor_height_px = 0;
  std::vector<std::string> pixel_formats;  // offered by the camera
  // Current values, read from the camera.
  std::string pixel_format;
  int width_px = 0, height_px = 0;
  double exposure_us = 0.0;
  double gain = 0.0;
  std::string gain_feature;  // "Gain" (dB) or "GainRaw" (camera steps)
  std::string trigger_mode, trigger_source;
  int packet_size_bytes = 0;  // GigE only
  std::int64_t payload_bytes = 0;
};

}  // namespace rivet::server
