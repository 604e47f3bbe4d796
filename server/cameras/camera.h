#pragma once
// Where Capture gets its frame. One interface, several cameras: the simulator (a scene from
// the configuration or the request, a new noise draw each time), a spool folder that another
// program fills with frame files, and a GenICam camera (server/cameras/genicam_camera.h). Cameras hand
// over decoded pixels where they have them (the simulator, GenICam), so that the frame the
// server's own camera took is never encoded to PNG and decoded again; a spool folder holds files.
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/image/acquisition.h"
#include "core/image/pixels.h"
#include "server/cameras/genicam_options.h"

namespace rivet::server {

// The camera could not give a frame now (none configured, an empty spool folder); the caller
// may retry later. Maps to UNAVAILABLE.
class CameraUnavailableError : public std::runtime_error {
 public:
  explicit CameraUnavailableError(const std::string& message) : std::runtime_error(message) {}
};

// The camera does not hold the settings it was given (it reports other values, or refuses one):
// no frame of it is measured until that is fixed. Maps to FAILED_PRECONDITION.
class CameraSettingsError : public std::runtime_error {
 public:
  explicit CameraSettingsError(const std::string& message) : std::runtime_error(message) {}
};

// Exactly one of `png` and `pixels` is set.
struct CapturedFrame {
  std::vector<std::uint8_t> png;  // an encoded file, as for Measure (a spool folder's)
  // Decoded pixels (the simulator, a GenICam camera): a view of memory that `pixel_owner` keeps
  // alive as long as any copy of this frame lives. That is a PixelFrame the camera made, or a
  // GenICam camera's own acquisition buffer, lent to the frame instead of copied out of it (9 MB,
  // 1.5 ms) and handed back to the camera's stream when the last copy of the frame is gone.
  std::optional<core::PixelView> pixels;
  std::shared_ptr<const void> pixel_owner;
  std::optional<core::Acquisition> acquisition;  // how a GenICam camera took it
  bool simulated = false;
  std::string source;  // for the log: the scene, the spool file taken, the camera

  // Sets `pixels` to a frame this one then owns.
  void OwnPixels(core::PixelFrame frame);
};

// What the camera is (rivetctl camera info / settings).
struct CameraDescription {
  std::string kind;                           // "none", "simulated", "directory" or "genicam"
  std::string source;                         // the configured scene, the spool folder, the camera id
  std::optional<GenicamDescription> genicam;  // read from a GenICam camera now
};

class Camera {
 public:
  virtual ~Camera() = default;
  // `simulated_scene`: a preset name or scene JSON, honoured by the simulated camera only
  // (std::invalid_argument from others when not empty).
  virtual CapturedFrame Capture(const std::string& simulated_scene) = 0;
  // CameraUnavailableError / CameraSettingsError as Capture, for a camera that must be asked.
  virtual CameraDescription Describe() = 0;
  // CameraConfig::kind: "none", "simulated", "directory" or "genicam"; asks the camera nothing.
  virtual std::string Kind() const = 0;
};

struct CameraConfig {
  std::string kind = "none";  // "none", "simulated", "directory" or "genicam"
  // simulated: a preset name or the path of a scene JSON file.
  std::string scene = "nominal";
  // directory: the spool folder; frames taken are moved into its "taken/" subfolder.
  std::string spool_dir;
  // genicam: which camera and its settings.
  GenicamOptions genicam;
  std::string Check() const;
};

// Throws std::invalid_argument for an unusable configuration.
std::unique_ptr<Camera> MakeCamera(const CameraConfig& config);

}  // namespace rivet::server
