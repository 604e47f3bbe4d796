#pragma once
// Where Capture gets its frame. One interface, several cameras: the simulator (a scene from
// the configuration or the request, a new noise draw each time), a spool folder that another
// program fills with frame files, and later a GenICam camera behind the same interface.
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace rivet::server {

// The camera could not give a frame now (none configured, an empty spool folder); the caller
// may retry later. Maps to UNAVAILABLE.
class CameraUnavailableError : public std::runtime_error {
 public:
  explicit CameraUnavailableError(const std::string& message) : std::runtime_error(message) {}
};

struct CapturedFrame {
  std::vector<std::uint8_t> png;  // encoded as for Measure
  bool simulated = false;
  std::string source;  // for the log: the scene, or the spool file taken
};

class Camera {
 public:
  virtual ~Camera() = default;
  // `simulated_scene`: a preset name or scene JSON, honoured by the simulated camera only
  // (std::invalid_argument from others when not empty).
  virtual CapturedFrame Capture(const std::string& simulated_scene) = 0;
};

struct CameraConfig {
  std::string kind = "none";  // "none", "simulated" or "directory"
  // simulated: a preset name or the path of a scene JSON file.
  std::string scene = "nominal";
  // directory: the spool folder; frames taken are moved into its "taken/" subfolder.
  std::string spool_dir;
  std::string Check() const;
};

// Throws std::invalid_argument for an unusable configuration.
std::unique_ptr<Camera> MakeCamera(const CameraConfig& config);

}  // namespace rivet::server
