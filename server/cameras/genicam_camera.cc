#include "server/cameras/genicam_camera.h"

#include <arpa/inet.h>
#include <arv.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <span>
#include <sstream>
#include <thread>

#include "core/util/clock.h"
#include "core/util/error.h"

namespace rivet::server {
namespace {

// Owns a GError and gives its message.
struct Error {
  GError* error = nullptr;
  ~Error() { g_clear_error(&error); }
  GError** out() {
    g_clear_error(&error);
    return &error;
  }
  explicit operator bool() const { return error != nullptr; }
  std::string message() const { return error != nullptr ? error->message : "no error"; }
  // The camera did not answer or went away: worth a reconnection, not a settings problem.
  bool IsCommunication() const {
    if (error == nullptr || error->domain != ARV_DEVICE_ERROR) return false;
    switch (error->code) {
      case ARV_DEVICE_ERROR_NOT_CONNECTED:
      case ARV_DEVICE_ERROR_PROTOCOL_ERROR:
      case ARV_DEVICE_ERROR_TRANSFER_ERROR:
      case ARV_DEVICE_ERROR_TIMEOUT:
      case ARV_DEVICE_ERROR_NOT_FOUND:
      case ARV_DEVICE_ERROR_NOT_CONTROLLER: return true;
      default: return false;
    }
  }
};

const char* BufferStatusName(ArvBufferStatus status) {
  switch (status) {
    case ARV_BUFFER_STATUS_SUCCESS: return "SUCCESS";
    case ARV_BUFFER_STATUS_CLEARED: return "CLEARED";
    case ARV_BUFFER_STATUS_TIMEOUT: return "TIMEOUT (not all packets arrived in time)";
    case ARV_BUFFER_STATUS_MISSING_PACKETS: return "MISSING_PACKETS";
    case ARV_BUFFER_STATUS_WRONG_PACKET_ID: return "WRONG_PACKET_ID";
    case ARV_BUFFER_STATUS_SIZE_MISMATCH: return "SIZE_MISMATCH (the frame did not fit the buffer)";
    case ARV_BUFFER_STATUS_FILLING: return "FILLING";
    case ARV_BUFFER_STATUS_ABORTED: return "ABORTED";
    default: return "UNKNOWN";
  }
}

std::string Text(const char* text) { return text != nullptr ? text : ""; }

bool IsIpv4Address(const std::string& text) {
  in_addr address{};
  return inet_pton(AF_INET, text.c_str(), &address) == 1;
}

// Which Aravis interfaces may look for the camera. Discovery on GigE Vision broadcasts on every
// network interface; an IP address or the fake camera needs none, so those close the others.
void ChooseInterfaces(const std::string& camera_id) {
  static std::once_flag once;
  std::call_once(once, [&] {
    if (camera_id.rfind("Fake_", 0) == 0) {
      arv_enable_interface("Fake");
      arv_disable_interface("GigEVision");
      arv_disable_interface("USB3Vision");
    } else if (IsIpv4Address(camera_id)) {
      arv_disable_interface("USB3Vision");
    }
  });
}

}  // namespace

std::string GenicamOptions::Check() const {
  if (camera_id.empty()) return "--camera genicam needs --camera-id (a device id, a serial or an IP address)";
  if (!core::ParsePixelFormat(pixel_format)) {
    return "--camera-pixel-format " + core::Quoted(pixel_format) + " must be one of " +
           core::PixelFormatList();
  }
  if (width_px < 0 || height_px < 0)
    return "--camera-width and --camera-height must be >= 0 (0: the whole sensor)";
  if (exposure_us && !(std::isfinite(*exposure_us) && *exposure_us > 0.0)) {
    return "--camera-exposure-us must be a positive number of us";
  }
  if (gain && !std::isfinite(*gain)) return "--camera-gain must be a finite number";
  if (trigger != "software" && trigger != "free-run") {
    return "--camera-trigger " + core::Quoted(trigger) + " must be software or free-run";
  }
  if (frame_timeout_ms < 1 || frame_timeout_ms > 600'000)
    return "--camera-timeout-ms must be within 1..600000";
  if (packet_size_bytes < 0 || packet_size_bytes > 65'535)
    return "--camera-packet-size must be within 0..65535";
  if (buffer_count < 1 || buffer_count > 64) return "camera buffer count must be within 1..64";
  if (queued_buffers_kept < 1 || queued_buffers_kept > 64)
    return "camera buffers kept queued must be within 1..64";
  if (max_retries < 0 || max_retries > 100) return "--camera-retries must be within 0..100";
  if (!(read_back_tolerance >= 0.0 && read_back_tolerance < 1.0))
    return "read-back tolerance must be within [0, 1)";
  return {};
}

namespace {

// A connection's buffers that frames hold instead of a copy of their pixels. A lent buffer is
// ours (popped from the stream) until its frame is dropped, on whatever thread: then it goes back
// to the stream, or is freed when the connection was closed in between (the stream frees only the
// buffers queued in it).
struct LentBuffers {
  std::mutex mutex;
  ArvStream* stream = nullptr;  // null once the connection closes
  int lent = 0;

  // A frame's pixels in `buffer`, kept until the last copy of the frame is gone.
  static std::shared_ptr<const void> Lend(const std::shared_ptr<LentBuffers>& self, ArvBuffer* buffer) {
    {
      const std::lock_guard lock(self->mutex);
      ++self->lent;
    }
    return std::shared_ptr<const void>(buffer, [self](const void* lent_buffer) {
      auto* returned = static_cast<ArvBuffer*>(const_cast<void*>(lent_buffer));
      const std::lock_guard lock(self->mutex);
      --self->lent;
      if (self->stream != nullptr) {
        arv_stream_push_buffer(self->stream, returned);
      } else {
        g_object_unref(returned);
      }
    });
  }
  int Lent() {
    const std::lock_guard lock(mutex);
    return lent;
  }
  void Close() {
    const std::lock_guard lock(mutex);
    stream = nullptr;
  }
};

}  // namespace

struct GenicamCamera::Connection {
  ArvCamera* camera = nullptr;
  ArvStream* stream = nullptr;
  std::vector<ArvBuffer*> buffers;  // owned by the stream while queued in it
  std::shared_ptr<LentBuffers> lent_buffers = std::make_shared<LentBuffers>();
  gulong control_lost_handler = 0;
  std::atomic<bool> control_lost{false};
  core::PixelFormat pixel_format = core::PixelFormat::kRgb8;
  int width_px = 0, height_px = 0;
  std::uint64_t frame_bytes = 0;
  std::uint64_t payload_bytes = 0;
  // Read back from the camera once its settings held, for every frame's record.
  core::Acquisition identity;
  bool acquiring = false;

  ~Connection() {
    lent_buffers->Close();  // buffers still lent are freed by their frames from now on
    if (camera != nullptr && control_lost_handler != 0) {
      g_signal_handler_disconnect(arv_camera_get_device(camera), control_lost_handler);
    }
    if (acquiring) {
      Error ignored;  // a camera that is gone cannot be stopped; closing it is all that is left
      arv_camera_stop_acquisition(camera, ignored.out());
    }
    if (stream != nullptr) {
      // Unreffing the stream stops its thread and frees the buffers it holds.
      g_object_unref(stream);
    }
    if (camera != nullptr) g_object_unref(camera);
  }
};

namespace {

// The camera's identity and what it reports for the settings just applied; CameraSettingsError
// for the first one that differs from what was asked.
class SettingsApplier {
 public:
  SettingsApplier(const GenicamOptions& options, const std::string& name) : options_(options), name_(name) {}

  // Runs `set`; a refusal is the camera's answer to this setting, a lost link is not.
  template <typename Set>
  void Apply(const std::string& setting, Set set) {
    Error error;
    set(error.out());
    if (error) Throw(error, "refused " + setting);
  }

  template <typename Get>
  auto Read(const std::string& what, Get get) {
    Error error;
    auto value = get(error.out());
    if (error) Throw(error, "cannot report " + what);
    return value;
  }

  void ExpectNear(const char* feature, const char* flag, double asked, double reported, const char* unit) {
    if (std::abs(reported - asked) > options_.read_back_tolerance * std::abs(asked) + 1e-9) {
      std::ostringstream out;
      out << "camera " << name_ << " reports " << feature << " " << reported << unit << " after rivetd set "
          << asked << unit << " (" << flag << ", tolerance " << 100.0 * options_.read_back_tolerance
          << " %); set a value the camera can hold";
      throw CameraSettingsError(out.str());
    }
  }

  void ExpectEqual(const char* feature, const char* flag, const std::string& asked,
                   const std::string& reported) {
    if (reported != asked) {
      throw CameraSettingsError("camera " + name_ + " reports " + feature + " " + core::Quoted(reported) +
                                " after rivetd set " + core::Quoted(asked) + " (" + flag + ")");
    }
  }

  [[noreturn]] void Throw(const Error& error, const std::string& what) const {
    const std::string message = "camera " + name_ + " " + what + ": " + error.message();
    if (error.IsCommunication()) throw CameraUnavailableError(message);
    throw CameraSettingsError(message);
  }

 private:
  const GenicamOptions& options_;
  const std::string& name_;
};

// Takes the array Aravis returned (its strings are Aravis's own, the array is the caller's).
std::vector<std::string> Strings(const char** strings, guint count) {
  std::vector<std::string> out;
  for (guint i = 0; i < count; ++i) out.emplace_back(Text(strings[i]));
  g_free(static_cast<void*>(strings));
  return out;
}

std::string Join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

void OnControlLost(ArvDevice* /*device*/, gpointer flag) {
  static_cast<std::atomic<bool>*>(flag)->store(true);
}

// A stream that has read nothing yet. The camera sends nothing before AcquisitionStart, so a
// datagram a new GigE Vision stream read before it came from elsewhere, and Aravis may have taken
// its bytes for a frame's: its packet socket (Aravis 0.8.26 and its master since, where rivetd
// may open one: root or CAP_NET_RAW) reads every packet of the interface from its ring's mapping
// until the filter for the stream port is attached, tens of ms later. A TCP SYN caught there
// reads as an extended-id GVSP packet whose frame id (0x...ffd7 on loopback, from its MSS
// option) becomes the stream's last one, and every frame up to 99 below it is then discarded as
// late: Aravis's fake camera counts from 65401, so each Capture waited out its timeout
// (GenicamProcessTest under load, issue 23 item 6). Such a stream is closed and another opened;
// after kPacketSocketStreams of them the stream reads a UDP socket bound to its port instead
// (what rivetd without CAP_NET_RAW always does; it drops more of an unpaced burst on loopback).
ArvStream* OpenStream(ArvCamera* camera, bool gige, const std::string& name, SettingsApplier& settings) {
  constexpr int kPacketSocketStreams = 3;
  constexpr int kStreams = kPacketSocketStreams + 2;
  // The ring hands its first block over after 5 ms (tp_retire_blk_tov); the thread then reads it.
  constexpr auto kSettle = std::chrono::milliseconds(50);
  guint64 foreign = 0;
  for (int opened = 1; opened <= kStreams; ++opened) {
    if (gige && opened > kPacketSocketStreams) {
      arv_gv_device_set_stream_options(ARV_GV_DEVICE(arv_camera_get_device(camera)),
                                       ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
    }
    Error error;
    ArvStream* stream = arv_camera_create_stream(camera, nullptr, nullptr, error.out());
    if (stream == nullptr) settings.Throw(error, "cannot open a stream");
    if (!gige) return stream;
    std::this_thread::sleep_for(kSettle);
    foreign = arv_stream_get_info_uint64_by_name(stream, "n_received_packets");
    if (foreign == 0) return stream;
    spdlog::warn(
        "camera genicam id={}: stream {} read {} datagrams before the camera was asked to send (not the "
        "camera's: a packet socket reads its whole interface until its filter is attached); opening "
        "another{}",
        name, opened, foreign, opened >= kPacketSocketStreams ? " on a UDP socket" : "");
    g_object_unref(stream);
  }
  throw CameraUnavailableError("camera " + name + ": each of " + std::to_string(kStreams) +
                               " streams opened read datagrams before the camera was asked to send (" +
                               std::to_string(foreign) + " the last); is another program sending to it?");
}

}  // namespace

GenicamCamera::GenicamCamera(GenicamOptions options) : options_(std::move(options)) {
  if (const std::string problem = options_.Check(); !problem.empty()) throw std::invalid_argument(problem);
  ChooseInterfaces(options_.camera_id);
  const std::lock_guard lock(mutex_);
  try {
    const Connection& connection = Connected();
    spdlog::info("camera genicam id={} vendor={} model={} serial={} pixel_format={} width_px={} height_px={}",
                 options_.camera_id, connection.identity.camera_vendor, connection.identity.camera_model,
                 connection.identity.camera_serial, core::PixelFormatName(connection.pixel_format),
                 connection.width_px, connection.height_px);
  } catch (const std::exception& error) {
    // rivetd starts all the same: the camera may be plugged in later, and Capture says why not.
    spdlog::warn("camera genicam id={} not ready: {}", options_.camera_id, error.what());
  }
}

GenicamCamera::~GenicamCamera() {
  const std::lock_guard lock(mutex_);
  connection_.reset();
  if (closing_.joinable()) closing_.join();
}

void GenicamCamera::DropLostConnection() {
  if (!connection_) return;
  // The camera does not answer: asking it to stop would only wait for more timeouts, and closing
  // the link (Aravis leaves control of it, stops its heartbeat) takes seconds of them, which the
  // caller of this Capture need not wait for.
  connection_->acquiring = false;
  if (closing_.joinable()) closing_.join();
  closing_ = std::thread([lost = std::move(connection_)]() mutable { lost.reset(); });
}

namespace {

// The camera's identity, for every frame's record.
core::Acquisition ReadIdentity(ArvCamera* camera, SettingsApplier& settings) {
  core::Acquisition identity;
  identity.camera_vendor =
      Text(settings.Read("its vendor", [&](GError** e) { return arv_camera_get_vendor_name(camera, e); }));
  identity.camera_model =
      Text(settings.Read("its model", [&](GError** e) { return arv_camera_get_model_name(camera, e); }));
  identity.camera_serial = Text(settings.Read(
      "its serial", [&](GError** e) { return arv_camera_get_device_serial_number(camera, e); }));
  return identity;
}

void ApplyPixelFormat(ArvCamera* camera, const GenicamOptions& options, SettingsApplier& settings,
                      const std::string& name) {
  guint format_count = 0;
  const char** formats = settings.Read("its pixel formats", [&](GError** e) {
    return arv_camera_dup_available_pixel_formats_as_strings(camera, &format_count, e);
  });
  const std::vector<std::string> offered = Strings(formats, format_count);
  if (std::find(offered.begin(), offered.end(), options.pixel_format) == offered.end()) {
    throw CameraSettingsError("camera " + name + " offers the pixel formats " + Join(offered) +
                              "; --camera-pixel-format " + options.pixel_format + " is not one of them");
  }
  settings.Apply("PixelFormat " + options.pixel_format, [&](GError** e) {
    arv_camera_set_pixel_format_from_string(camera, options.pixel_format.c_str(), e);
  });
}

struct Region {
  int width_px = 0, height_px = 0;
};

// The region asked for (the whole sensor where a size is 0), within the camera's bounds.
Region ApplyRegion(ArvCamera* camera, const GenicamOptions& options, SettingsApplier& settings,
                   const std::string& name) {
  int min_width = 0, max_width = 0, min_height = 0, max_height = 0;
  settings.Apply("its width bounds",
                 [&](GError** e) { arv_camera_get_width_bounds(camera, &min_width, &max_width, e); });
  settings.Apply("its height bounds",
                 [&](GError** e) { arv_camera_get_height_bounds(camera, &min_height, &max_height, e); });
  const int width = options.width_px > 0 ? options.width_px : max_width;
  const int height = options.height_px > 0 ? options.height_px : max_height;
  if (width < min_width || width > max_width || height < min_height || height > max_height) {
    throw CameraSettingsError("camera " + name + " takes frames of " + std::to_string(min_width) + ".." +
                              std::to_string(max_width) + " x " + std::to_string(min_height) + ".." +
                              std::to_string(max_height) + " px; --camera-width / --camera-height ask for " +
                              std::to_string(width) + " x " + std::to_string(height));
  }
  settings.Apply("the region " + std::to_string(width) + " x " + std::to_string(height),
                 [&](GError** e) { arv_camera_set_region(camera, 0, 0, width, height, e); });
  return {width, height};
}

// Exposure, gain, trigger and packet size as asked; returns the gain's feature name.
std::string ApplyExposureGainTrigger(ArvCamera* camera, const GenicamOptions& options,
                                     SettingsApplier& settings) {
  if (options.exposure_us) {
    if (arv_camera_is_exposure_auto_available(camera, nullptr)) {
      settings.Apply("ExposureAuto Off",
                     [&](GError** e) { arv_camera_set_exposure_time_auto(camera, ARV_AUTO_OFF, e); });
    }
    settings.Apply("ExposureTime " + std::to_string(*options.exposure_us) + " us",
                   [&](GError** e) { arv_camera_set_exposure_time(camera, *options.exposure_us, e); });
  }
  std::string gain_feature = arv_camera_is_feature_available(camera, "Gain", nullptr) ? "Gain" : "GainRaw";
  if (options.gain) {
    if (arv_camera_is_gain_auto_available(camera, nullptr)) {
      settings.Apply("GainAuto Off", [&](GError** e) { arv_camera_set_gain_auto(camera, ARV_AUTO_OFF, e); });
    }
    settings.Apply(gain_feature + " " + std::to_string(*options.gain),
                   [&](GError** e) { arv_camera_set_gain(camera, *options.gain, e); });
  }
  if (options.trigger == "software") {
    settings.Apply("TriggerMode On / TriggerSource Software",
                   [&](GError** e) { arv_camera_set_trigger(camera, "Software", e); });
  } else {
    settings.Apply("TriggerMode Off", [&](GError** e) { arv_camera_clear_triggers(camera, e); });
  }
  if (arv_camera_is_gv_device(camera) && options.packet_size_bytes > 0) {
    settings.Apply("GevSCPSPacketSize " + std::to_string(options.packet_size_bytes),
                   [&](GError** e) { arv_camera_gv_set_packet_size(camera, options.packet_size_bytes, e); });
  }
  return gain_feature;
}

// The trigger and, on GigE Vision, the packet size read back.
void ReadBackTrigger(ArvCamera* camera, const GenicamOptions& options, SettingsApplier& settings) {
  const std::string trigger_mode = Text(settings.Read(
      "TriggerMode", [&](GError** e) { return arv_camera_get_string(camera, "TriggerMode", e); }));
  settings.ExpectEqual("TriggerMode", "--camera-trigger", options.trigger == "software" ? "On" : "Off",
                       trigger_mode);
  if (options.trigger == "software") {
    const std::string source = Text(
        settings.Read("TriggerSource", [&](GError** e) { return arv_camera_get_trigger_source(camera, e); }));
    settings.ExpectEqual("TriggerSource", "--camera-trigger", "Software", source);
  }
  if (arv_camera_is_gv_device(camera) && options.packet_size_bytes > 0) {
    const auto packet_size = static_cast<int>(settings.Read(
        "its packet size", [&](GError** e) { return arv_camera_gv_get_packet_size(camera, e); }));
    settings.ExpectEqual("GevSCPSPacketSize", "--camera-packet-size",
                         std::to_string(options.packet_size_bytes), std::to_string(packet_size));
  }
}

// The pixel format and region read back (checked against those asked for).
struct ReadBack {
  std::string format;
  Region region;
};

// Every setting read back: the camera's word, not what was sent, decides. The exposure and gain
// it reports go into `identity`.
ReadBack ReadBackSettings(ArvCamera* camera, const GenicamOptions& options, SettingsApplier& settings,
                          const Region& asked, core::Acquisition& identity) {
  ReadBack read;
  read.format = Text(settings.Read(
      "its pixel format", [&](GError** e) { return arv_camera_get_pixel_format_as_string(camera, e); }));
  settings.ExpectEqual("PixelFormat", "--camera-pixel-format", options.pixel_format, read.format);
  int x = 0, y = 0;
  Region& region = read.region;
  settings.Apply("its region", [&](GError** e) {
    arv_camera_get_region(camera, &x, &y, &region.width_px, &region.height_px, e);
  });
  settings.ExpectEqual("Width x Height", "--camera-width / --camera-height",
                       std::to_string(asked.width_px) + " x " + std::to_string(asked.height_px),
                       std::to_string(region.width_px) + " x " + std::to_string(region.height_px));
  identity.exposure_us =
      arv_camera_is_exposure_time_available(camera, nullptr)
          ? settings.Read("its exposure time",
                          [&](GError** e) { return arv_camera_get_exposure_time(camera, e); })
          : 0.0;
  if (options.exposure_us) {
    settings.ExpectNear("ExposureTime", "--camera-exposure-us", *options.exposure_us, identity.exposure_us,
                        " us");
  }
  identity.gain = arv_camera_is_gain_available(camera, nullptr)
                      ? settings.Read("its gain", [&](GError** e) { return arv_camera_get_gain(camera, e); })
                      : 0.0;
  if (options.gain)
    settings.ExpectNear(identity.gain_feature.c_str(), "--camera-gain", *options.gain, identity.gain, "");
  ReadBackTrigger(camera, options, settings);
  return read;
}

// What a buffer must hold to be measured: the format and size the connection set.
struct FrameShape {
  core::PixelFormat format = core::PixelFormat::kRgb8;
  int width_px = 0, height_px = 0;
  std::uint64_t bytes = 0;
};

// Why a popped buffer cannot be measured; empty when it can.
std::string BufferProblem(ArvBuffer* buffer, const FrameShape& shape) {
  const ArvBufferStatus status = arv_buffer_get_status(buffer);
  if (status != ARV_BUFFER_STATUS_SUCCESS) return std::string("status ") + BufferStatusName(status);
  if (arv_buffer_get_payload_type(buffer) != ARV_BUFFER_PAYLOAD_TYPE_IMAGE)
    return "a payload that is not an image";
  if (core::PixelFormatFromCode(arv_buffer_get_image_pixel_format(buffer)) != shape.format ||
      arv_buffer_get_image_width(buffer) != shape.width_px ||
      arv_buffer_get_image_height(buffer) != shape.height_px) {
    return "a frame of another format or size than set";
  }
  size_t reported_bytes = 0;
  arv_buffer_get_image_data(buffer, &reported_bytes);
  if (reported_bytes != 0 && reported_bytes != shape.bytes) {
    // 0: Aravis 0.8.26's fake camera with a fill callback never sets it (see the header).
    return std::to_string(reported_bytes) + " bytes instead of " + std::to_string(shape.bytes);
  }
  return {};
}

// A good buffer's frame: its pixels lent (back to `stream` when the last copy of the frame is
// dropped) when `lend`, else copied out and the buffer given back at once.
CapturedFrame FrameOf(ArvBuffer* buffer, const FrameShape& shape, const core::Acquisition& identity,
                      int discarded, ArvStream* stream, const std::shared_ptr<LentBuffers>& lent_buffers,
                      bool lend) {
  CapturedFrame frame;
  const auto* data = static_cast<const std::uint8_t*>(arv_buffer_get_image_data(buffer, nullptr));
  const core::PixelView pixels{shape.format, shape.width_px, shape.height_px,
                               std::span<const std::uint8_t>(data, shape.bytes)};
  core::Acquisition& acquisition = frame.acquisition.emplace(identity);
  acquisition.pixel_format = core::PixelFormatName(shape.format);
  acquisition.camera_timestamp_ns = arv_buffer_get_timestamp(buffer);
  const guint64 received_ns = arv_buffer_get_system_timestamp(buffer);
  acquisition.received_at_us =
      received_ns != 0 ? static_cast<std::int64_t>(received_ns / 1000) : core::NowUs();
  acquisition.frame_id = arv_buffer_get_frame_id(buffer);
  acquisition.discarded_buffers = discarded;
  if (lend) {
    frame.pixels = pixels;
    frame.pixel_owner = LentBuffers::Lend(lent_buffers, buffer);
  } else {
    frame.OwnPixels(core::PixelFrame{pixels.format, pixels.width_px, pixels.height_px,
                                     std::vector<std::uint8_t>(pixels.bytes.begin(), pixels.bytes.end())});
    arv_stream_push_buffer(stream, buffer);
  }
  return frame;
}

}  // namespace

GenicamCamera::Connection& GenicamCamera::Connected() {
  if (connection_ && !connection_->control_lost.load()) return *connection_;
  if (connection_) {
    spdlog::warn("camera genicam id={}: control lost; reconnecting", options_.camera_id);
    DropLostConnection();
  }
  const std::string name = core::Quoted(options_.camera_id);
  auto connection = std::make_unique<Connection>();
  Error error;
  connection->camera = arv_camera_new(options_.camera_id.c_str(), error.out());
  if (connection->camera == nullptr) {
    throw CameraUnavailableError("cannot open GenICam camera " + name + ": " + error.message() +
                                 " (is it connected and powered, and not held by another program?)");
  }
  ArvCamera* camera = connection->camera;
  SettingsApplier settings(options_, name);
  connection->identity = ReadIdentity(camera, settings);
  // Settings are applied with acquisition stopped: cameras lock the image format while streaming.
  settings.Apply("AcquisitionStop", [&](GError** e) { arv_camera_stop_acquisition(camera, e); });
  settings.Apply("AcquisitionMode Continuous", [&](GError** e) {
    arv_camera_set_acquisition_mode(camera, ARV_ACQUISITION_MODE_CONTINUOUS, e);
  });
  ApplyPixelFormat(camera, options_, settings, name);
  const Region region = ApplyRegion(camera, options_, settings, name);
  connection->identity.gain_feature = ApplyExposureGainTrigger(camera, options_, settings);
  const ReadBack read = ReadBackSettings(camera, options_, settings, region, connection->identity);
  const std::optional<core::PixelFormat> pixel_format = core::ParsePixelFormat(read.format);
  connection->pixel_format = *pixel_format;  // the read-back check made it the asked one
  connection->width_px = read.region.width_px;
  connection->height_px = read.region.height_px;
  connection->frame_bytes = core::PixelBytes(*pixel_format, read.region.width_px, read.region.height_px);
  connection->payload_bytes =
      settings.Read("its payload size", [&](GError** e) { return arv_camera_get_payload(camera, e); });
  if (connection->payload_bytes < connection->frame_bytes) {
    throw CameraSettingsError(
        "camera " + name + " reports a payload of " + std::to_string(connection->payload_bytes) +
        " bytes, less than a " + read.format + " frame of " + std::to_string(read.region.width_px) + " x " +
        std::to_string(read.region.height_px) + " needs (" + std::to_string(connection->frame_bytes) + ")");
  }
  if (options_.on_connect) options_.on_connect(camera);
  connection->control_lost_handler = g_signal_connect(arv_camera_get_device(camera), "control-lost",
                                                      G_CALLBACK(OnControlLost), &connection->control_lost);
  connection->stream = OpenStream(camera, arv_camera_is_gv_device(camera), name, settings);
  connection->lent_buffers->stream = connection->stream;
  for (int i = 0; i < options_.buffer_count; ++i) {
    ArvBuffer* buffer = arv_buffer_new_allocate(connection->payload_bytes);
    connection->buffers.push_back(buffer);
    arv_stream_push_buffer(connection->stream, buffer);
  }
  settings.Apply("AcquisitionStart", [&](GError** e) { arv_camera_start_acquisition(camera, e); });
  connection->acquiring = true;
  connection_ = std::move(connection);
  return *connection_;
}

CapturedFrame GenicamCamera::Capture(const std::string& simulated_scene) {
  if (!simulated_scene.empty()) {
    throw std::invalid_argument(
        "simulated_scene is for a simulated camera; this rivetd captures from GenICam camera " +
        core::Quoted(options_.camera_id));
  }
  const std::lock_guard lock(mutex_);
  Connection* connection = &Connected();  // a failed opening leaves no connection behind
  const std::string name = core::Quoted(options_.camera_id);
  // Frames that arrived since the last Capture (free-running cameras, or a fake one that ignores
  // its trigger) are older than this request: back to the stream with them.
  while (ArvBuffer* stale = arv_stream_try_pop_buffer(connection->stream)) {
    arv_stream_push_buffer(connection->stream, stale);
  }
  const FrameShape shape{connection->pixel_format, connection->width_px, connection->height_px,
                         connection->frame_bytes};
  int discarded = 0;
  std::string last_problem;
  for (int attempt = 0; attempt <= options_.max_retries; ++attempt) {
    if (options_.trigger == "software") {
      Error error;
      arv_camera_software_trigger(connection->camera, error.out());
      if (error) {
        DropLostConnection();
        throw CameraUnavailableError("camera " + name + " did not take the software trigger: " +
                                     error.message() + "; the next Capture reconnects");
      }
    }
    ArvBuffer* buffer = arv_stream_timeout_pop_buffer(connection->stream,
                                                      static_cast<guint64>(options_.frame_timeout_ms) * 1000);
    if (buffer == nullptr) {
      const bool lost = connection->control_lost.load();
      DropLostConnection();
      throw CameraUnavailableError("no frame from camera " + name + " within " +
                                   std::to_string(options_.frame_timeout_ms) + " ms" +
                                   (lost ? " (control of the camera lost: unplugged or powered off?)" : "") +
                                   "; the next Capture reconnects");
    }
    if (std::string problem = BufferProblem(buffer, shape); !problem.empty()) {
      ++discarded;
      spdlog::warn("camera genicam id={} discarded a buffer: {}", options_.camera_id, problem);
      last_problem = std::move(problem);
      arv_stream_push_buffer(connection->stream, buffer);
      continue;
    }
    // Lent while enough buffers stay queued for the frames after it (measurements in flight at
    // once each hold one); otherwise copied out and given back at once.
    const bool lend =
        options_.buffer_count - connection->lent_buffers->Lent() - 1 >= options_.queued_buffers_kept;
    CapturedFrame frame = FrameOf(buffer, shape, connection->identity, discarded, connection->stream,
                                  connection->lent_buffers, lend);
    frame.source = "camera " + options_.camera_id + " frame " + std::to_string(frame.acquisition->frame_id);
    return frame;
  }
  throw CameraUnavailableError("camera " + name + " sent " + std::to_string(discarded) +
                               " incomplete or corrupt frames in a row (last: " + last_problem +
                               "); none was measured. On GigE Vision check the link for packet loss and "
                               "--camera-packet-size against the network's MTU");
}

CameraDescription GenicamCamera::Describe() {
  const std::lock_guard lock(mutex_);
  Connection* connection = &Connected();  // a failed opening leaves no connection behind
  ArvCamera* camera = connection->camera;
  CameraDescription description{"genicam", options_.camera_id, GenicamDescription{}};
  GenicamDescription& d = *description.genicam;
  // Each reading gets a fresh error; the first that says the camera is gone ends the description.
  std::vector<std::unique_ptr<Error>> errors;
  const auto e = [&] { return errors.emplace_back(std::make_unique<Error>())->out(); };
  d.camera_id = options_.camera_id;
  d.vendor = connection->identity.camera_vendor;
  d.model = connection->identity.camera_model;
  d.serial = connection->identity.camera_serial;
  if (arv_camera_is_feature_available(camera, "DeviceVersion", nullptr)) {
    d.device_version = Text(arv_camera_get_string(camera, "DeviceVersion", e()));
  }
  d.protocol = arv_camera_is_gv_device(camera)   ? "GigEVision"
               : arv_camera_is_uv_device(camera) ? "USB3Vision"
                                                 : "Fake";
  if (arv_camera_is_gv_device(camera)) {
    GSocketAddress* address = arv_gv_device_get_device_address(ARV_GV_DEVICE(arv_camera_get_device(camera)));
    if (address != nullptr) {
      gchar* text =
          g_inet_address_to_string(g_inet_socket_address_get_address(G_INET_SOCKET_ADDRESS(address)));
      d.address = Text(text);
      g_free(text);
    }
    d.packet_size_bytes = static_cast<int>(arv_camera_gv_get_packet_size(camera, e()));
  }
  arv_camera_get_sensor_size(camera, &d.sensor_width_px, &d.sensor_height_px, e());
  guint count = 0;
  const char** formats = arv_camera_dup_available_pixel_formats_as_strings(camera, &count, e());
  d.pixel_formats = Strings(formats, count);
  d.pixel_format = Text(arv_camera_get_pixel_format_as_string(camera, e()));
  int x = 0, y = 0;
  arv_camera_get_region(camera, &x, &y, &d.width_px, &d.height_px, e());
  if (arv_camera_is_exposure_time_available(camera, nullptr))
    d.exposure_us = arv_camera_get_exposure_time(camera, e());
  if (arv_camera_is_gain_available(camera, nullptr)) d.gain = arv_camera_get_gain(camera, e());
  d.gain_feature = connection->identity.gain_feature;
  d.trigger_mode = Text(arv_camera_get_string(camera, "TriggerMode", e()));
  d.trigger_source = Text(arv_camera_get_trigger_source(camera, e()));
  d.payload_bytes = static_cast<std::int64_t>(connection->payload_bytes);
  for (const std::unique_ptr<Error>& error : errors) {
    if (error->IsCommunication()) {
      const std::string message = error->message();
      DropLostConnection();
      throw CameraUnavailableError("camera " + core::Quoted(options_.camera_id) +
                                   " stopped answering: " + message);
    }
  }
  return description;
}

}  // namespace rivet::server
