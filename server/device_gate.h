#pragma once
// The interim-check gate (docs/service.md, "Interim checks"): whether a device may measure now.
// The one place the rule is written; Measure, Capture and GetDeviceCheckStatus all ask it.
//
//   - The gate applies to a device that has check settings, and to every device when rivetd
//     runs --require-device-checks. A device without settings is otherwise not gated: checks
//     are a process a plant adopts per head, and a head never set up must not stop the line the
//     day the software is upgraded.
//   - Where it applies, the device is verified when its latest check passed, was made with the
//     calibration version it is to measure with, and is younger than the interval in force (a
//     setting changed after the check judges it by the new interval, not by the old MPE: the
//     check's verdict is what it was). A check verifies the head together with one calibration:
//     activating another version (a recalibration, or going back to an older one) calls for a
//     new check before the device measures with it, as does asking for another version
//     explicitly (MeasureOptions.calibration_version).
//   - A device that is not verified is refused with FAILED_PRECONDITION naming the check, its
//     result and since when, unless the request asks to measure unverified: then the result is
//     stored marked unverified (storage::kCountsInStatisticsSql leaves it out of statistics).
#include <cstdint>
#include <optional>
#include <string>

#include "storage/repository.h"

namespace rivet::server {

struct DeviceGateState {
  bool checks_required = false;
  std::optional<storage::DeviceCheckSetting> setting;
  std::optional<storage::DeviceCheckRecord> latest;
  std::optional<std::int64_t> due_at_us;   // latest check + interval
  std::optional<int> calibration_version;  // the version judged: asked for, else the active one
  bool verified = true;
  std::string problem;  // why not verified: the refusal's message
};

// `calibration_version`: the version the device is to measure with; nullopt: its active one.
DeviceGateState EvaluateDeviceGate(storage::Repository& repository, const std::string& device_id,
                                   std::optional<int> calibration_version, bool require_device_checks,
                                   std::int64_t now_us);

// For Measure and Capture, measuring with `calibration_version`: returns whether the result is
// to be stored unverified (false: the device is verified or not gated); FAILED_PRECONDITION when
// it is not verified and `measure_unverified` is false.
bool AdmitDevice(storage::Repository& repository, const std::string& device_id, int calibration_version,
                 bool require_device_checks, bool measure_unverified);

}  // namespace rivet::server
