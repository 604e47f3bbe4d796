#include "server/measurement_service.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <variant>

#include "api/conversion.h"
#include "api/record_conversion.h"
#include "core/image/frame.h"
#include "core/image/pixel_archive.h"
#include "core/image/pixels.h"
#include "core/overlay/overlay.h"
#include "core/pipeline.h"
#include "core/util/error.h"
#include "server/logging.h"
#include "server/metrics.h"
#include "server/request_id.h"
#include "server/status.h"

namespace rivet::server {
namespace {

// The request's options as the use case takes them (measure_use_case.h).
RequestedOptions Requested(const rivet::v1::MeasureOptions& m) {
  RequestedOptions requested;
  if (m.has_tolerance_um()) requested.tolerance_um = m.tolerance_um();
  requested.method = m.method();
  requested.decision_rule = m.decision_rule();
  if (m.has_calibration_version()) requested.calibration_version = m.calibration_version();
  requested.measure_unverified = m.measure_unverified();
  return requested;
}

// Prepare's last step: a slot of `admission`, held by what it returns.
Admit AdmitWith(AdmissionController& admission, grpc::ServerContext* context, const char* rpc) {
  return [&admission, context, rpc] {
    return std::make_shared<AdmissionController::Ticket>(admission.Admit(context, rpc));
  };
}

// Answers a replay (true); false when there is a frame to measure.
bool AnsweredReplay(const std::variant<storage::MeasurementRecord, Prepared>& prepared,
                    rivet::v1::MeasureResponse* response) {
  const auto* stored = std::get_if<storage::MeasurementRecord>(&prepared);
  if (stored == nullptr) return false;
  api::ToProto(*stored, response->mutable_record());
  response->set_replayed(true);
  return true;
}

// MeasureFrame, and the answer: the stored record, and the overlay when asked for one.
void MeasureAndAnswer(const MeasureDeps& deps, grpc::ServerContext* context,
                      const storage::MeasurementContext& mc, const Prepared& prepared, const Frame& frame,
                      bool return_overlay, rivet::v1::MeasureResponse* response) {
  ThrowIfCallEnded(context, "before its frame was decoded");
  const Measured measured = MeasureFrame(deps, mc, prepared, frame);
  api::ToProto(measured.outcome.record, response->mutable_record());
  response->set_replayed(measured.outcome.replayed);
  if (return_overlay && !measured.outcome.replayed) {
    const std::vector<std::uint8_t> overlay =
        core::EncodePng(core::DrawOverlay(measured.colour, measured.outcome.record.result));
    response->set_overlay_png(overlay.data(), overlay.size());
  }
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
                   static_cast<int>(grpc::StatusCode::CANCELLED), LogQuoted(message));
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
      metrics_(metrics),
      deps_{repository_, metrics_, options_} {}

grpc::Status MeasurementService::Measure(grpc::ServerContext* context,
                                         const rivet::v1::MeasureRequest* request,
                                         rivet::v1::MeasureResponse* response) {
  return GuardedCall("Measure", context, access_, [&](const Caller&) {
    // Under overload, refused before the frame is copied and hashed for the replay lookup.
    admission_.RefuseIfFull(context, "Measure");
    Frame frame;
    frame.acquisition_start = std::chrono::steady_clock::now();
    const storage::MeasurementContext mc = api::FromProto(request->context());
    CheckContext(mc);
    if (request->has_raw_frame()) {
      if (!request->image().empty()) {
        throw StatusError(grpc::StatusCode::INVALID_ARGUMENT,
                          "send the frame either as image (a PNG file) or as raw_frame (pixels), not both");
      }
      frame.pixels = api::FromProto(request->raw_frame());
    } else {
      frame.png =
          std::span(reinterpret_cast<const std::uint8_t*>(request->image().data()), request->image().size());
    }
    frame.simulated = request->simulated();
    frame.source = storage::FrameSource::kRequest;
    const auto prepared = Prepare(deps_, mc, Requested(request->options()), frame.source, &frame,
                                  AdmitWith(admission_, context, "Measure"));
    if (AnsweredReplay(prepared, response)) return;
    MeasureAndAnswer(deps_, context, mc, std::get<Prepared>(prepared), frame,
                     request->options().return_overlay(), response);
  });
}

grpc::Status MeasurementService::Capture(grpc::ServerContext* context,
                                         const rivet::v1::CaptureRequest* request,
                                         rivet::v1::MeasureResponse* response) {
  return GuardedCall("Capture", context, access_, [&](const Caller&) {
    Frame frame;
    frame.acquisition_start = std::chrono::steady_clock::now();
    const storage::MeasurementContext mc = api::FromProto(request->context());
    CheckContext(mc);
    // Everything is checked, and a slot admitted, before the camera spends time on a frame.
    const auto prepared = Prepare(deps_, mc, Requested(request->options()), storage::FrameSource::kCamera,
                                  nullptr, AdmitWith(admission_, context, "Capture"));
    if (AnsweredReplay(prepared, response)) return;
    CapturedFrame captured = AskCamera([&] { return camera_.Capture(request->simulated_scene()); });
    spdlog::debug("captured source={} bytes={}", captured.source,
                  captured.pixels ? captured.pixels->bytes.size() : captured.png.size());
    frame.png = captured.png;        // `captured` keeps the file, as its pixels, till the end
    frame.pixels = captured.pixels;  // `captured` keeps them alive (a lent camera buffer) till the end
    frame.acquisition = std::move(captured.acquisition);
    frame.simulated = captured.simulated;
    frame.source = storage::FrameSource::kCamera;
    MeasureAndAnswer(deps_, context, mc, std::get<Prepared>(prepared), frame,
                     request->options().return_overlay(), response);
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
