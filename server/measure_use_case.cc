#include "server/measure_use_case.h"
#include <spdlog/spdlog.h>

#include <cmath>
#include <future>
#include <utility>

#include "core/image/pixel_archive.h"
#include "core/util/clock.h"
#include "core/util/error.h"
#include "core/util/sha256.h"
#include "server/device_gate.h"
#include "server/logging.h"
#include "server/request_id.h"
#include "server/status.h"
#include "server/version.h"

namespace rivet::server {
namespace {

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

core::MeasureOptions CoreOptions(const RequestedOptions& requested, double default_tolerance_um) {
  core::MeasureOptions options;
  options.tolerance_um = requested.tolerance_um.value_or(default_tolerance_um);
  if (!requested.method.empty()) options.method = core::ParseMethod(requested.method);
  if (!requested.decision_rule.empty())
    options.decision_rule = core::ParseDecisionRule(requested.decision_rule);
  if (const std::string problem = options.Check(); !problem.empty()) {
    throw StatusError(grpc::StatusCode::INVALID_ARGUMENT, "options: " + problem);
  }
  return options;
}

storage::CalibrationRecord ResolveCalibration(storage::Repository& repository, const std::string& device_id,
                                              std::optional<int> version) {
  if (version) return repository.GetCalibration(device_id, *version);
  std::optional<storage::CalibrationRecord> active = repository.GetActiveCalibration(device_id);
  if (!active) {
    throw StatusError(grpc::StatusCode::FAILED_PRECONDITION,
                      "device '" + device_id +
                          "' has no active calibration; calibrate it first (Calibrate) or "
                          "activate a version (ActivateCalibration)");
  }
  return *std::move(active);
}

// What the replay rule compares of a call: its context, the frame's source and, when the call
// sent its frame, the frame's identity (a camera's frame is not taken yet).
storage::MeasurementRecord Retry(const storage::MeasurementContext& context, storage::FrameSource source,
                                 const Frame* frame) {
  storage::MeasurementRecord retry;
  retry.context = context;
  retry.frame_source = source;
  if (frame != nullptr) retry.image_sha256 = frame->Sha256();
  return retry;
}

// The earlier result under the call's request id when the call repeats it (storage::ReplayMismatch,
// the one replay rule); ALREADY_EXISTS when the id was used for another measurement. The frame is
// hashed only when a result under the id exists: an MES sends a new id with every rivet, and the
// hash of a 9 MB frame (6 ms) would otherwise run twice, once here before the slot and once
// beside the core.
std::optional<storage::MeasurementRecord> FindReplay(storage::Repository& repository,
                                                     const storage::MeasurementContext& context,
                                                     storage::FrameSource source, const Frame* frame) {
  if (context.request_id.empty()) return std::nullopt;
  std::optional<storage::MeasurementRecord> stored = repository.FindByRequestId(context.request_id);
  if (!stored) return std::nullopt;
  if (const std::string mismatch = storage::ReplayMismatch(*stored, Retry(context, source, frame));
      !mismatch.empty()) {
    throw StatusError(grpc::StatusCode::ALREADY_EXISTS,
                      "request_id " + core::Quoted(context.request_id) + " was already used for result " +
                          stored->result_id + " of another measurement (" + mismatch +
                          "); use a new request_id for a new measurement");
  }
  return stored;
}

// The frame's identity and, when archiving, its compressed pixels: made on another thread while
// the core measures (SHA-256 of a 9 MB frame alone is 5 ms).
struct StoredFrame {
  std::string sha256;
  std::vector<std::uint8_t> archived_pixels;  // pixels archived compressed (core/image/pixel_archive.h)
};

std::future<StoredFrame> StoreFrameAsync(const Frame& frame, bool archive_images) {
  return std::async(std::launch::async, [&frame, archive_images] {
    StoredFrame stored{frame.Sha256(), {}};
    if (archive_images && frame.pixels) stored.archived_pixels = core::EncodePixelArchive(*frame.pixels);
    return stored;
  });
}

core::ColourFrame Decode(const Frame& frame, const core::Calibration& calibration, ServerMetrics& metrics) {
  core::FrameFormat format;
  format.colour_width_px = calibration.width_px;
  format.colour_height_px = calibration.height_px;
  // Pixels go straight to the core; only a PNG file is decoded.
  const Clock::time_point decode_start = Clock::now();
  core::ColourFrame colour =
      frame.pixels ? core::FrameFromPixels(*frame.pixels, format) : core::DecodeFrame(frame.png, format);
  metrics.ObserveDecode(MillisecondsSince(decode_start) / 1000.0);
  return colour;
}

storage::MeasurementRecord Record(const storage::MeasurementContext& context, const Prepared& prepared,
                                  const Frame& frame, const core::ColourFrame& colour,
                                  const core::MeasurementResult& result, const std::string& sha256,
                                  bool archived, double acquisition_ms) {
  storage::MeasurementRecord record;
  record.result_id = NewUuid();  // unique across processes sharing a database
  record.created_at_us = core::NowUs();
  record.context = context;
  record.calibration_version = prepared.calibration.version;
  record.software_version = kSoftwareVersion;
  record.image_sha256 = sha256;
  record.image_width_px = colour.red.cols;
  record.image_height_px = colour.red.rows;
  record.simulated = frame.simulated;
  record.image_archived = archived;
  record.frame_source = frame.source;
  record.acquisition_ms = acquisition_ms;
  record.processing_ms = result.times.total_ms;
  record.result = result;
  record.acquisition = frame.acquisition;
  record.unverified = prepared.unverified;
  return record;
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

}  // namespace

std::string Frame::Sha256() const { return pixels ? core::PixelSha256Hex(*pixels) : core::Sha256Hex(png); }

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

std::variant<storage::MeasurementRecord, Prepared> Prepare(const MeasureDeps& deps,
                                                           const storage::MeasurementContext& context,
                                                           const RequestedOptions& requested,
                                                           storage::FrameSource source, const Frame* frame,
                                                           const Admit& admit) {
  if (auto stored = FindReplay(deps.repository, context, source, frame)) return *std::move(stored);
  // The caller's mistakes first (INVALID_ARGUMENT), then the device's state; all of it before a
  // camera spends time on a frame.
  if (frame != nullptr && frame->png.empty() && !frame->pixels) {
    throw StatusError(grpc::StatusCode::INVALID_ARGUMENT,
                      "image is empty; send the frame's PNG bytes, or its pixels as raw_frame");
  }
  Prepared prepared;
  prepared.options = CoreOptions(requested, deps.options.default_tolerance_um);
  prepared.calibration =
      ResolveCalibration(deps.repository, context.device_id, requested.calibration_version);
  prepared.unverified = AdmitDevice(deps.repository, context.device_id, prepared.calibration.version,
                                    deps.options.require_device_checks, requested.measure_unverified);
  prepared.admission = admit();
  return prepared;
}

Measured MeasureFrame(const MeasureDeps& deps, const storage::MeasurementContext& context,
                      const Prepared& prepared, const Frame& frame) {
  const bool archive = deps.options.archive_images;
  Measured measured;
  measured.colour = Decode(frame, prepared.calibration.calibration, deps.metrics);
  measured.acquisition_ms = MillisecondsSince(frame.acquisition_start);
  // Should Measure throw, the future's destructor waits for the hashing thread.
  std::future<StoredFrame> stored_frame = StoreFrameAsync(frame, archive);
  const core::MeasurementResult result =
      core::Measure(measured.colour, prepared.calibration.calibration, prepared.options);
  const StoredFrame stored = stored_frame.get();
  deps.metrics.ObserveMeasurement(context.device_id, result);
  // From here on the result is stored whether or not the caller still waits (the store rule).
  const storage::MeasurementRecord record = Record(context, prepared, frame, measured.colour, result,
                                                   stored.sha256, archive, measured.acquisition_ms);
  // A PNG file is archived as it came (copied only then: the frame is a view of the request).
  const std::vector<std::uint8_t> archived_png =
      archive && !frame.pixels ? std::vector<std::uint8_t>(frame.png.begin(), frame.png.end())
                               : std::vector<std::uint8_t>();
  const std::vector<std::uint8_t>* archived = !archive       ? nullptr
                                              : frame.pixels ? &stored.archived_pixels
                                                             : &archived_png;
  measured.outcome = deps.metrics.TimedWrite(
      "add_measurement", [&] { return deps.repository.AddMeasurement(record, archived); });
  const storage::MeasurementRecord& stored_record = measured.outcome.record;
  spdlog::info(
      "measured result_id={} part={} serial={} rivet={} device={} calibration_version={} verdict={} "
      "mean_height_um={:.2f} acquisition_ms={:.1f} processing_ms={:.1f} replayed={} unverified={}",
      stored_record.result_id, LogQuoted(context.part_number), LogQuoted(context.aircraft_serial),
      LogQuoted(context.rivet_id), LogQuoted(context.device_id), prepared.calibration.version,
      core::VerdictName(stored_record.result.verdict), stored_record.result.statistics.mean_height_um,
      measured.acquisition_ms, result.times.total_ms, measured.outcome.replayed, stored_record.unverified);
  return measured;
}

}  // namespace rivet::server
