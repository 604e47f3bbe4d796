#pragma once
// A GenICam camera (GigE Vision or USB3 Vision) behind the Camera interface, on Aravis 0.8.
//
// Connection: opened at construction when the camera answers (otherwise on the first Capture),
// then kept. Opening applies every setting of GenicamOptions and reads each one back; a camera
// that reports another value or refuses one gets CameraSettingsError naming the setting, and
// no frame is taken until it holds them (each Capture tries again). Buffers (buffer_count of the
// camera's payload size) are allocated once per connection and reused; acquisition runs
// continuously, triggered per frame.
//
// No copy: a frame's pixels are its buffer, lent to the CapturedFrame and handed back to the
// stream when the frame is dropped (after its measurement), as long as queued_buffers_kept
// others stay queued for the frames after it; past that, with more measurements in flight than
// spare buffers, the frame is copied out and its buffer requeued at once. A buffer still lent when
// its connection closes is freed by its frame.
//
// One acquisition at a time: Capture holds the camera for its whole exchange (drain stale
// frames, trigger, wait, lend or copy), so concurrent Captures queue here and never see each
// other's frame.
//
// Failures: a camera that stops answering (unplugged, powered off, a GVCP timeout, the heartbeat's
// control lost) gives CameraUnavailableError saying what happened, and the connection is dropped;
// the next Capture opens it again, so the server needs no restart. A buffer that arrives
// incomplete or corrupt (status not SUCCESS, a size other than its format's) is discarded and
// the frame triggered again, up to max_retries times; then CameraUnavailableError with the last
// status. A discarded buffer is never measured; the count is recorded with the frame.
//
// Aravis 0.8.26 caveat: with a custom fill callback its in-process fake camera leaves the
// buffer's reported size at 0, so a reported size of 0 is taken as the size the width, height
// and pixel format imply (the buffer holds at least that many bytes: it was allocated so).
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server/cameras/camera.h"
#include "server/cameras/genicam_options.h"

namespace rivet::server {

class GenicamCamera final : public Camera {
 public:
  // Throws std::invalid_argument for options that do not Check(); a camera that cannot be
  // opened now is only logged (Capture opens it later).
  explicit GenicamCamera(GenicamOptions options);
  ~GenicamCamera() override;
  GenicamCamera(const GenicamCamera&) = delete;
  GenicamCamera& operator=(const GenicamCamera&) = delete;

  CapturedFrame Capture(const std::string& simulated_scene) override;
  // Reads the camera now (opening it when needed); CameraUnavailableError / CameraSettingsError as Capture.
  CameraDescription Describe() override;
  std::string Kind() const override { return "genicam"; }

 private:
  struct Connection;
  // Under mutex_: the open connection, opened (settings applied and read back) when missing.
  Connection& Connected();
  // After the camera stopped answering: closes the connection without asking it anything more.
  void DropLostConnection();

  const GenicamOptions options_;
  std::mutex mutex_;
  std::unique_ptr<Connection> connection_;
  std::thread closing_;  // closes the last lost connection
};

}  // namespace rivet::server
