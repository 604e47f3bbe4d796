#include "server/measurement_service.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>
#include <random>

#include "api/conversion.h"
#include "api/quality_conversion.h"
#include "api/record_conversion.h"
#include "core/image/frame.h"
#include "core/image/pixels.h"
#include "core/overlay/overlay.h"
#include "core/pipeline.h"
#include "core/util/clock.h"
#include "core/util/error.h"
#include "core/util/sha256.h"
#include "server/device_gate.h"
#include "server/logging.h"
#include "server/metrics.h"
#include "server/request_id.h"
#include "server/status.h"
#include "server/version.h"

namespace rivet::server {
namespace {

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// INVALID_ARGUMENT unless the gauge-study tags of a measurement's context are consistent:
// study_id and appraiser printable and at most 256 bytes, appraiser and trial only with a
// study_id, trial >= 1. (The schema backs this; this says what to fix.)
void CheckStudyTags(const storage::MeasurementContext& c) {
  LimitText(c.study_id, "context.study_id");
  LimitText(c.appraiser, "context.appraiser");
  if (c.study_id.empty() && (!c.appraiser.empty() || c.trial)) {
    throw StatusError(grpc::StatusCode::INVALID_ARGUMENT,
                      std::string("context.") + (c.appraiser.empty() ? "trial" : "appraiser") +
                          " belongs to a gauge study: set context.study_id too, or leave it unset");
  }
  if (c.trial && *c.trial < 1) {
    throw StatusError(
        grpc::StatusCode::INVALID_ARGUMENT,
        "context.trial " + std::to_string(*c.trial) +
            " must be >= 1 (trials count from 1), or unset to number them in measurement order");
  }
}

void CheckContext(const storage::MeasurementContext& c) {
  RequireText(c.aircraft_serial, "context.aircraft_serial");
  RequireText(c.part_number, "context.part_number");
  RequireText(c.rivet_id, "context.rivet_id");
  RequireText(c.device_id, "context.device_id", kMaxDeviceIdBytes);
  LimitText(c.aircraft_program, "context.aircraft_program");
  LimitText(c.station, "context.station");
  LimitText(c.operator_id, "context.operator_id");
  LimitText(c.request_id, "context.request_id", 128);
  CheckStudyTags(c);
  for (const auto& [value, name] :
       {std::pair{c.part_x_mm, "context.part_x_mm"}, {c.part_y_mm, "context.part_y_mm"}}) {
    if (value && !std::isfinite(*value)) {
      throw StatusError(grpc::StatusCode::INVALID_ARGUMENT,
                        std::string(name) + " must be a finite number of mm");
    }
  }
}

core::MeasureOptions CoreOptions(const rivet::v1::MeasureOptions& m, double default_tolerance_um) {
  core::MeasureOptions options;
  options.tolerance_um = m.has_tolerance_um() ? m.tolerance_um() : default_tolerance_um;
  if (!m.method().empty()) options.method = core::ParseMethod(m.method());
  if (!m.decision_rule().empty()) options.decision_rule = core::ParseDecisionRule(m.decision_rule());
  if (const std::string problem = options.Check(); !problem.empty()) {
    throw StatusError(grpc::StatusCode::INVALID_ARGUMENT, "options: " + problem);
  }
  return options;
}

// The earlier result under the request id when `retry` repeats it (storage::ReplayMismatch, the
// one replay rule); ALREADY_EXISTS when the id was used for another measurement.
std::optional<storage::MeasurementRecord> FindReplay(storage::Repository& repository,
                                                     const storage::MeasurementRecord& retry) {
  if (retry.context.request_id.empty()) return std::nullopt;
  std::optional<storage::MeasurementRecord> stored = repository.FindByRequestId(retry.context.request_id);
  if (!stored) return std::nullopt;
  if (const std::string mismatch = storage::ReplayMismatch(*stored, retry); !mismatch.empty()) {
    throw StatusError(grpc::StatusCode::ALREADY_EXISTS,
                      "request_id " + core::Quoted(retry.context.request_id) +
                          " was already used for result " + stored->result_id + " of another measurement (" +
                          mismatch + "); use a new request_id for a new measurement");
  }
  return stored;
}

storage::CalibrationRecord ResolveCalibration(storage::Repository& repository, const std::string& device_id,
                                              const rivet::v1::MeasureOptions& options) {
  if (options.has_calibration_version()) {
    return repository.GetCalibration(device_id, options.calibration_version());
  }
  std::optional<storage::CalibrationRecord> active = repository.GetActiveCalibration(device_id);
  if (!active) {
    throw StatusError(grpc::StatusCode::FAILED_PRECONDITION,
                      "device '" + device_id +
                          "' has no active calibration; calibrate it first (Calibrate) or "
                          "activate a version (ActivateCalibration)");
  }
  return *std::move(active);
}

// What the camera says of itself or of a frame, in the API's codes: UNAVAILABLE for a camera that
// cannot give one now (the next call tries again), FAILED_PRECONDITION for one that does not hold
// its settings.
template <typename Call>
auto AskCamera(Call call) -> decltype(call()) {
  try {
    return call();
  } catch (const CameraUnavailableError& error) {
    throw StatusError(grpc::StatusCode::UNAVAILABLE, error.what());
  } catch (const CameraSettingsError& error) {
    throw StatusError(grpc::StatusCode::FAILED_PRECONDITION, error.what());
  }
}

void ToProto(const CameraDescription& d, rivet::v1::CameraInfo* m) {
  m->set_kind(d.kind);
  m->set_source(d.source);
  if (!d.genicam) return;
  const GenicamDescription& g = *d.genicam;
  rivet::v1::GenicamCameraInfo* out = m->mutable_genicam();
  out->set_camera_id(g.camera_id);
  out->set_vendor(g.vendor);
  out->set_model(g.model);
  out->set_serial(g.serial);
  out->set_device_version(g.device_version);
  out->set_protocol(g.protocol);
  out->set_address(g.address);
  out->set_sensor_width_px(g.sensor_width_px);
  out->set_sensor_height_px(g.sensor_height_px);
  for (const std::string& format : g.pixel_formats) out->add_pixel_formats(format);
  out->set_pixel_format(g.pixel_format);
  out->set_width_px(g.width_px);
  out->set_height_px(g.height_px);
  out->set_exposure_us(g.exposure_us);
  out->set_gain(g.gain);
  out->set_gain_feature(g.gain_feature);
  out->set_trigger_mode(g.trigger_mode);
  out->set_trigger_source(g.trigger_source);
  out->set_packet_size_bytes(g.packet_size_bytes);
  out->set_payload_bytes(g.payload_bytes);
}

// A stream refused before its first record: finishes with the refusal.
class RefusedStream final : public grpc::ServerWriteReactor<rivet::v1::MeasurementRecord> {
 public:
  explicit RefusedStream(const grpc::Status& status) { Finish(status); }
  void OnDone() override { delete this; }
};

// ExportMeasurements on the callback API: one page of records read from the database at a time
// (keyset pages, newest first, as ListMeasurements), one record written at a time, the next one
// only once gRPC has taken the last. A client that does not read leaves its stream waiting in
// gRPC's buffers, holding no thread, until the StreamGate's bounds cancel it.
class ExportReactor final : public grpc::ServerWriteReactor<rivet::v1::MeasurementRecord> {
 public:
  ExportReactor(storage::Repository& repository, storage::MeasurementFilter filter, bool with_points,
                int page_records, std::shared_ptr<StreamGate::Stream> stream, std::string request_id)
      : repository_(repository),
        filter_(std::move(filter)),
        with_points_(with_points),
        page_records_(page_records),
        stream_(std::move(stream)),
        request_id_(std::move(request_id)) {}

  void Start() { WriteNext(); }

  void OnWriteDone(bool ok) override {
    stream_->WriteDone();
    if (!ok) {
      const ScopedRequestId scope(request_id_);
      const std::string message = "the client stopped reading after " + std::to_string(written_) + " records";
      spdlog::info("rpc=ExportMeasurements code={} rejected={}",
                   static_cast<int>(grpc::StatusCode::CANCELLED), message);
      Finish({grpc::StatusCode::CANCELLED, message});
      return;
    }
    ++written_;
    WriteNext();
  }

  void OnDone() override {
    stream_->Close();
    delete this;
  }

 private:
  // Writes the next record, reading the next page first when this one is done; finishes at the end.
  void WriteNext() {
    const ScopedRequestId scope(request_id_);
    bool more = false;
    const grpc::Status status = Mapped("ExportMeasurements", [&] { more = NextRecord(); });
    if (!status.ok() || !more) {
      Finish(status);
      return;
    }
    stream_->WriteStarted();
    StartWrite(&message_);
  }

  // Fills message_ with the next record; false when there is none.
  bool NextRecord() {
    if (next_ == page_.records.size()) {
      if (last_page_) return false;
      page_ = repository_.ListMeasurements(filter_, page_records_, page_.next_page_token, with_points_);
      next_ = 0;
      last_page_ = page_.next_page_token.empty();
      if (page_.records.empty()) return false;
    }
    message_.Clear();
    api::ToProto(page_.records[next_++], &message_);
    return true;
  }

  storage::Repository& repository_;
  const storage::MeasurementFilter filter_;
  const bool with_points_;
  const int page_records_;
  const std::shared_ptr<StreamGate::Stream> stream_;
  const std::string request_id_;
  storage::MeasurementPage page_;
  std::size_t next_ = 0;
  bool last_page_ = false;
  int written_ = 0;
  rivet::v1::MeasurementRecord message_;
};

}  // namespace

// One frame to measure: an encoded file or pixels (a request's raw frame, a camera's frame),
// never both. The pixels are a view: of the request, or of `captured`.
struct MeasurementService::Frame {
  std::vector<std::uint8_t> png;
  std::optional<core::PixelView> pixels;
  std::optional<core::Acquisition> acquisition;
  bool simulated = false;
  storage::FrameSource source = storage::FrameSource::kRequest;
  Clock::time_point acquisition_start;

  std::string Sha256() const { return pixels ? core::PixelSha256Hex(*pixels) : core::Sha256Hex(png); }
};

MeasurementService::MeasurementService(storage::Repository& repository, Camera& camera,
                                       const AccessControl& access, AdmissionController& admission,
                                       StreamGate& streams, const MeasurementServiceOptions& options,
                                       ServerMetrics& metrics)
    : repository_(repository),
      camera_(camera),
      access_(access),
      admission_(admission),
      streams_(streams),
      options_(options),
      metrics_(metrics) {}

void MeasurementService::MeasureFrame(grpc::ServerContext* context, const storage::MeasurementContext& mc,
                                      const core::MeasureOptions& options, bool return_overlay,
                                      const storage::CalibrationRecord& calibration, bool unverified,
                                      const Frame& frame, rivet::v1::MeasureResponse* response) {
  ThrowIfCallEnded(context, "before its frame was decoded");
  core::FrameFormat format;
  format.colour_width_px = calibration.calibration.width_px;
  format.colour_height_px = calibration.calibration.height_px;
  // Pixels go straight to the core; only a PNG file is decoded.
  const Clock::time_point decode_start = Clock::now();
  const core::ColourFrame colour =
      frame.pixels ? core::FrameFromPixels(*frame.pixels, format) : core::DecodeFrame(frame.png, format);
  metrics_.ObserveDecode(MillisecondsSince(decode_start) / 1000.0);
  const double acquisition_ms = MillisecondsSince(frame.acquisition_start);
  // The frame's identity and, when archiving, its compressed pixels are only needed to store the
  // result: another thread makes them while the core measures (SHA-256 of a 9 MB frame alone is
  // 5 ms). Should Measure throw, the future's destructor waits for that thread.
  struct StoredFrame {
    std::string sha256;
    std::vector<std::uint8_t> archived_pixels;  // pixels archived compressed (core/image/pixels.h)
  };
  std::future<StoredFrame> stored_frame = std::async(std::launch::async, [&] {
    StoredFrame stored{frame.Sha256(), {}};
    if (options_.archive_images && frame.pixels)
      stored.archived_pixels = core::EncodePixelArchive(*frame.pixels);
    return stored;
  });
  const core::MeasurementResult result = core::Measure(colour, calibration.calibration, options);
  const StoredFrame stored = stored_frame.get();
  metrics_.ObserveMeasurement(mc.device_id, result);
  // From here on the result is stored whether or not the caller still waits (the store rule).

  storage::MeasurementRecord record;
  record.result_id = NewUuid();  // unique across processes sharing a database
  record.created_at_us = core::NowUs();
  record.context = mc;
  record.calibration_version = calibration.version;
  record.software_version = kSoftwareVersion;
  record.image_sha256 = stored.sha256;
  record.image_width_px = colour.red.cols;
  record.image_height_px = colour.red.rows;
  record.simulated = frame.simulated;
  record.image_archived = options_.archive_images;
  record.frame_source = frame.source;
  record.acquisition_ms = acquisition_ms;
  record.processing_ms = result.times.total_ms;
  record.result = result;
  record.acquisition = frame.acquisition;
  record.unverified = unverified;
  // A PNG file is archived as it came.
  const std::vector<std::uint8_t>* archived = !options_.archive_images ? nullptr
                                              : frame.pixels           ? &stored.archived_pixels
                                                                       : &frame.png;
  const storage::InsertOutcome outcome =
      metrics_.TimedWrite("add_measurement", [&] { return repository_.AddMeasurement(record, archived); });

  api::ToProto(outcome.record, response->mutable_record());
  response->set_replayed(outcome.replayed);
  if (return_overlay && !outcome.replayed) {
    const std::vector<std::uint8_t> overlay = core::EncodePng(core::DrawOverlay(colour, result));
    response->set_overlay_png(overlay.data(), overlay.size());
  }
  spdlog::info(
      "measured result_id={} part={} serial={} rivet={} device={} calibration_version={} verdict={} "
      "mean_height_um={:.2f} acquisition_ms={:.1f} processing_ms={:.1f} replayed={} unverified={}",
      outcome.record.result_id, core::Quoted(mc.part_number), core::Quoted(mc.aircraft_serial),
      core::Quoted(mc.rivet_id), core::Quoted(mc.device_id), calibration.version,
      core::VerdictName(outcome.record.result.verdict), outcome.record.result.statistics.mean_height_um,
      acquisition_ms, result.times.total_ms, outcome.replayed, outcome.record.unverified);
}

grpc::Status MeasurementService::Measure(grpc::ServerContext* context,
                                         const rivet::v1::MeasureRequest* request,
                                         rivet::v1::MeasureResponse* response) {
  return GuardedCall("Measure", context, access_, [&](const Caller&) {
    // Under overload, refused before the frame is copied and hashed for the replay lookup.
    admission_.RefuseIfFull(context, "Measure");
    Frame frame;
    frame.acquisition_start = Clock::now();
    const storage::MeasurementContext mc = api::FromProto(request->context());
    CheckContext(mc);
    if (request->has_raw_frame()) {
      if (!request->image().empty()) {
        throw StatusError(grpc::StatusCode::INVALID_ARGUMENT,
                          "send the frame either as image (a PNG file) or as raw_frame (pixels), not both");
      }
      frame.pixels = api::FromProto(request->raw_frame());
    } else {
      frame.png.assign(request->image().begin(), request->image().end());
    }
    frame.simulated = request->simulated();
    frame.source = storage::FrameSource::kRequest;
    storage::MeasurementRecord retry;
    retry.context = mc;
    retry.frame_source = frame.source;
    if (!mc.request_id.empty()) retry.image_sha256 = frame.Sha256();
    if (const auto stored = FindReplay(repository_, retry)) {
      api::ToProto(*stored, response->mutable_record());
      response->set_replayed(true);
      return;
    }
    // The caller's mistakes first (INVALID_ARGUMENT), then the device's state.
    if (frame.png.empty() && !frame.pixels) {
      throw StatusError(grpc::StatusCode::INVALID_ARGUMENT,
                        "image is empty; send the frame's PNG bytes, or its pixels as raw_frame");
    }
    const core::MeasureOptions options = CoreOptions(request->options(), options_.default_tolerance_um);
    const storage::CalibrationRecord calibration =
        ResolveCalibration(repository_, mc.device_id, request->options());
    const bool unverified =
        AdmitDevice(repository_, mc.device_id, calibration.version, options_.require_device_checks,
                    request->options().measure_unverified());
    const AdmissionController::Ticket ticket = admission_.Admit(context, "Measure");
    MeasureFrame(context, mc, options, request->options().return_overlay(), calibration, unverified, frame,
                 response);
  });
}

grpc::Status MeasurementService::Capture(grpc::ServerContext* context,
                                         const rivet::v1::CaptureRequest* request,
                                         rivet::v1::MeasureResponse* response) {
  return GuardedCall("Capture", context, access_, [&](const Caller&) {
    Frame frame;
    frame.acquisition_start = Clock::now();
    const storage::MeasurementContext mc = api::FromProto(request->context());
    CheckContext(mc);
    storage::MeasurementRecord retry;
    retry.context = mc;
    retry.frame_source = storage::FrameSource::kCamera;  // no frame yet: the rule needs none
    if (const auto stored = FindReplay(repository_, retry)) {
      api::ToProto(*stored, response->mutable_record());
      response->set_replayed(true);
      return;
    }
    // Refuse bad options and an uncalibrated device before the camera spends time on a frame.
    const core::MeasureOptions options = CoreOptions(request->options(), options_.default_tolerance_um);
    const storage::CalibrationRecord calibration =
        ResolveCalibration(repository_, mc.device_id, request->options());
    // An unverified device is refused before the camera is triggered.
    const bool unverified =
        AdmitDevice(repository_, mc.device_id, calibration.version, options_.require_device_checks,
                    request->options().measure_unverified());
    const AdmissionController::Ticket ticket = admission_.Admit(context, "Capture");
    CapturedFrame captured = AskCamera([&] { return camera_.Capture(request->simulated_scene()); });
    spdlog::debug("captured source={} bytes={}", captured.source,
                  captured.pixels ? captured.pixels->bytes.size() : captured.png.size());
    frame.png = std::move(captured.png);
    frame.pixels = captured.pixels;  // `captured` keeps them alive (a lent camera buffer) till the end
    frame.acquisition = std::move(captured.acquisition);
    frame.simulated = captured.simulated;
    frame.source = storage::FrameSource::kCamera;
    MeasureFrame(context, mc, options, request->options().return_overlay(), calibration, unverified, frame,
                 response);
  });
}

grpc::Status MeasurementService::GetMeasurement(grpc::ServerContext* context,
                                                const rivet::v1::GetMeasurementRequest* request,
                                                rivet::v1::MeasurementRecord* response) {
  return GuardedCall("GetMeasurement", context, access_, [&](const Caller&) {
    RequireText(request->result_id(), "result_id");
    api::ToProto(repository_.GetMeasurement(request->result_id(), request->include_points()), response);
  });
}

grpc::Status MeasurementService::ListMeasurements(grpc::ServerContext* context,
                                                  const rivet::v1::ListMeasurementsRequest* request,
                                                  rivet::v1::ListMeasurementsResponse* response) {
  return GuardedCall("ListMeasurements", context, access_, [&](const Caller&) {
    const int page_size = request->page_size() == 0 ? 100 : request->page_size();
    if (page_size < 1 || page_size > 1000) {
      throw StatusError(grpc::StatusCode::INVALID_ARGUMENT,
                        "page_size " + std::to_string(request->page_size()) + " must be between 1 and 1000");
    }
    const storage::MeasurementPage page = repository_.ListMeasurements(
        api::FromProto(request->filter()), page_size, request->page_token(), request->include_points());
    for (const storage::MeasurementRecord& record : page.records) {
      api::ToProto(record, response->add_records());
    }
    response->set_next_page_token(page.next_page_token);
  });
}

grpc::ServerWriteReactor<rivet::v1::MeasurementRecord>* MeasurementService::ExportMeasurements(
    grpc::CallbackServerContext* context, const rivet::v1::ExportMeasurementsRequest* request) {
  std::unique_ptr<ExportReactor> reactor;
  const grpc::Status status = GuardedCall("ExportMeasurements", context, access_, [&](const Caller& caller) {
    storage::MeasurementFilter filter = api::FromProto(request->filter());
    std::shared_ptr<StreamGate::Stream> stream =
        streams_.Open(context, caller.identity, "ExportMeasurements");
    reactor = std::make_unique<ExportReactor>(repository_, std::move(filter), request->include_points(),
                                              streams_.options().page_records, std::move(stream),
                                              RequestIdOf(*context));
  });
  if (!status.ok()) return new RefusedStream(status);
  reactor->Start();
  return reactor.release();
}

grpc::Status MeasurementService::GetOverlay(grpc::ServerContext* context,
                                            const rivet::v1::GetOverlayRequest* request,
                                            rivet::v1::GetOverlayResponse* response) {
  return GuardedCall("GetOverlay", context, access_, [&](const Caller&) {
    RequireText(request->result_id(), "result_id");
    // Drawn from the stored result and its points, never from a new analysis: after an upgrade
    // of the core, a re-analysis could contradict what was stored and reported.
    const storage::MeasurementRecord record = repository_.GetMeasurement(request->result_id(), true);
    std::optional<std::vector<std::uint8_t>> png;
    if (record.image_archived) png = repository_.GetArchivedImage(record.image_sha256);
    if (!png) {
      throw StatusError(grpc::StatusCode::NOT_FOUND,
                        "the frame of result " + record.result_id +
                            " was not archived (start rivetd with --archive-images "
                            "to keep frames for re-analysis)");
    }
    const AdmissionController::Ticket ticket = admission_.Admit(context, "GetOverlay");
    core::FrameFormat format;
    format.colour_width_px = record.image_width_px;
    format.colour_height_px = record.image_height_px;
    const core::ColourFrame colour = storage::ReadStored(
        "frame " + record.image_sha256, [&] { return core::DecodeArchivedFrame(*png, format); });
    const std::vector<std::uint8_t> overlay = core::EncodePng(core::DrawOverlay(colour, record.result));
    response->set_overlay_png(overlay.data(), overlay.size());
  });
}

grpc::Status MeasurementService::GetCamera(grpc::ServerContext* context,
                                           const rivet::v1::GetCameraRequest* /*request*/,
                                           rivet::v1::CameraInfo* response) {
  return GuardedCall("GetCamera", context, access_, [&](const Caller&) {
    ToProto(AskCamera([&] { return camera_.Describe(); }), response);
  });
}

grpc::Status MeasurementService::GrabFrame(grpc::ServerContext* context,
                                           const rivet::v1::GrabFrameRequest* request,
                                           rivet::v1::GrabFrameResponse* response) {
  return GuardedCall("GrabFrame", context, access_, [&](const Caller&) {
    if (camera_.Kind() == "directory") {
      throw StatusError(
          grpc::StatusCode::FAILED_PRECONDITION,
          "this rivetd takes frames from a spool folder: they are Capture's to take; look at the "
          "files there instead");
    }
    const AdmissionController::Ticket ticket = admission_.Admit(context, "GrabFrame");
    CapturedFrame captured = AskCamera([&] { return camera_.Capture(request->simulated_scene()); });
    if (!captured.pixels) {
      throw StatusError(grpc::StatusCode::INTERNAL, "the camera gave a file, not pixels");
    }
    const core::PixelView& pixels = *captured.pixels;
    rivet::v1::RawFrame* raw = response->mutable_raw_frame();
    raw->set_pixel_format(api::ToProto(pixels.format));
    raw->set_width_px(static_cast<std::uint32_t>(pixels.width_px));
    raw->set_height_px(static_cast<std::uint32_t>(pixels.height_px));
    raw->set_pixels(pixels.bytes.data(), pixels.bytes.size());
    if (captured.acquisition) api::ToProto(*captured.acquisition, response->mutable_acquisition());
    spdlog::info("grabbed source={} pixel_format={} width_px={} height_px={}", captured.source,
                 core::PixelFormatName(pixels.format), pixels.width_px, pixels.height_px);
  });
}

}  // namespace rivet::server
