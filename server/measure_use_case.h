#pragma once
// The measure use case of Measure and Capture (server/measurement_service.cc), without gRPC: the
// two calls differ only in where the frame comes from, so what they check and do is written once
// here, in the order both follow, and tested without a server (measure_use_case_test.cc).
//
//   Prepare:      the replay rule (an earlier result under the request id answers as it is) ->
//                 the options -> the calibration (the named version, else the device's active
//                 one) -> the device gate (device_gate.h) -> admission (a slot, admission.h).
//   MeasureFrame: decode (a PNG) or convert (pixels) -> core::Measure, while another thread
//                 hashes the frame (and compresses it when archiving) -> the record -> store it
//                 in one transaction.
//
// Errors are StatusError (server/status.h) with the code the call answers.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "core/image/frame.h"
#include "core/image/pixels.h"
#include "core/pipeline.h"
#include "server/metrics.h"
#include "storage/repository.h"

namespace rivet::server {

struct MeasurementServiceOptions {
  double default_tolerance_um = 100.0;  // when the request gives none
  bool archive_images = false;          // keep every frame, content-addressed, for re-analysis
  bool require_device_checks = false;   // the interim-check gate for every device (device_gate.h)
};

// What the use case works with: the database, the metrics it feeds and the service's settings.
struct MeasureDeps {
  storage::Repository& repository;
  ServerMetrics& metrics;
  const MeasurementServiceOptions& options;
};

// The request's MeasureOptions as asked (rivet.v1.MeasureOptions), judged by Prepare.
struct RequestedOptions {
  std::optional<double> tolerance_um;  // none: MeasurementServiceOptions::default_tolerance_um
  std::string method, decision_rule;   // empty: the core's default
  std::optional<int> calibration_version;
  bool measure_unverified = false;
};

// One frame to measure: an encoded file or pixels (a request's raw frame, a camera's frame),
// never both. The pixels are a view: of the request, or of the camera's frame.
struct Frame {
  // The PNG file, owned by the caller for the call (the request's bytes, or the camera's file):
  // a view, since copying a 7 MB file per Measure cost CPU and memory for nothing.
  std::span<const std::uint8_t> png;
  std::optional<core::PixelView> pixels;
  std::optional<core::Acquisition> acquisition;
  bool simulated = false;
  storage::FrameSource source = storage::FrameSource::kRequest;
  std::chrono::steady_clock::time_point acquisition_start;

  std::string Sha256() const;
};

// INVALID_ARGUMENT naming the field when the context lacks what a measurement needs.
void CheckContext(const storage::MeasurementContext& context);

// Admission, called last by Prepare: what it returns is held until the frame is measured (the
// admission ticket); throws when the call is refused.
using Admit = std::function<std::shared_ptr<void>()>;

// What MeasureFrame needs, checked and resolved.
struct Prepared {
  core::MeasureOptions options;
  storage::CalibrationRecord calibration;
  bool unverified = false;                // stored marked unverified (device_gate.h)
  std::shared_ptr<const void> admission;  // the slot, held while measuring
};

// The stored result when the call repeats an earlier one under its request id (nothing else is
// done), else what MeasureFrame needs. `frame`: the frame sent with the call, when it came with
// one (Measure; Capture's comes from the camera after Prepare, so it has none yet).
std::variant<storage::MeasurementRecord, Prepared> Prepare(const MeasureDeps& deps,
                                                           const storage::MeasurementContext& context,
                                                           const RequestedOptions& requested,
                                                           storage::FrameSource source, const Frame* frame,
                                                           const Admit& admit);

struct Measured {
  storage::InsertOutcome outcome;  // the stored record (an earlier one when replayed)
  core::ColourFrame colour;        // the decoded frame, for an overlay
  double acquisition_ms = 0.0;
};

// The store rule (measurement_service.h): from the moment the core has measured, the result is
// stored whatever the caller does.
Measured MeasureFrame(const MeasureDeps& deps, const storage::MeasurementContext& context,
                      const Prepared& prepared, const Frame& frame);

}  // namespace rivet::server
