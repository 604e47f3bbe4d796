#pragma once
// How a camera took a frame: what a traceable measurement records beside the pixels (which camera,
// with which settings, when, which frame of its stream). Filled by a GenICam camera
// (server/cameras/genicam_camera.h), stored with the result, returned with every record.
#include <cstdint>
#include <string>

namespace rivet::core {

struct Acquisition {
  std::string camera_vendor;  // GenICam DeviceVendorName, e.g. "Aravis"
  std::string camera_model;   // DeviceModelName
  std::string camera_serial;  // DeviceSerialNumber
  std::string pixel_format;   // PFNC name of the delivered frame, e.g. "BayerRG12"
  double exposure_us = 0.0;   // exposure time the camera reports, us
  // Gain the camera reports, in the unit of `gain_feature`: "Gain" (dB, the SFNC feature) or
  // "GainRaw" (the camera's own steps, where it has no Gain).
  double gain = 0.0;
  std::string gain_feature;
  std::uint64_t camera_timestamp_ns = 0;  // the frame's timestamp on the camera's clock, ns
  std::int64_t received_at_us = 0;        // when the host had the whole frame, us since the Unix epoch, UTC
  std::uint64_t frame_id = 0;             // the camera's frame (GigE Vision: block) id
  int discarded_buffers = 0;              // incomplete or corrupt buffers retried before this frame
};

}  // namespace rivet::core
