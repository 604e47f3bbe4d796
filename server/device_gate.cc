#include "server/device_gate.h"

#include "api/record_conversion.h"
#include "core/util/clock.h"
#include "core/util/error.h"
#include "server/status.h"

namespace rivet::server {
namespace {

std::string Summary(const storage::DeviceCheckRecord& check) {
  return "interim check " + std::to_string(check.check_id) + " (artefact " + core::Quoted(check.artefact_id) +
         ", calibration version " + std::to_string(check.calibration_version) + ") " +
         (check.passed ? "passed" : "FAILED") + " at " + api::Rfc3339Utc(check.checked_at_us) + ": " +
         check.reason;
}

}  // namespace

DeviceGateState EvaluateDeviceGate(storage::Repository& repository, const std::string& device_id,
                                   std::optional<int> calibration_version, bool require_device_checks,
                                   std::int64_t now_us) {
  DeviceGateState state;
  state.calibration_version = calibration_version;
  if (!state.calibration_version) {
    if (const std::optional<storage::CalibrationRecord> active = repository.GetActiveCalibration(device_id))
      state.calibration_version = active->version;
  }
  state.setting = repository.GetDeviceCheckSetting(device_id);
  state.latest = repository.GetLatestDeviceCheck(device_id);
  if (state.setting && state.latest)
    state.due_at_us = state.latest->checked_at_us + state.setting->interval_s * 1'000'000;
  state.checks_required = require_device_checks || state.setting.has_value();
  if (!state.checks_required) return state;

  const std::string device = "device " + core::Quoted(device_id);
  if (!state.setting) {
    state.problem =
        device +
        " has no interim-check settings and this rivetd requires checks of every device "
        "(--require-device-checks): an admin sets them (SetDeviceCheckSettings), then an operator "
        "verifies the device (rivetctl verify)";
  } else if (!state.latest) {
    state.problem = device + " has had no interim check since its check settings were set at " +
                    api::Rfc3339Utc(state.setting->set_at_us) + ": verify it first (rivetctl verify)";
  } else if (!state.latest->passed) {
    state.problem = device + " is not verified: its last " + Summary(*state.latest) + "; failed since " +
                    api::Rfc3339Utc(state.latest->checked_at_us) +
                    "; recalibrate or fix the head, then verify it again";
  } else if (state.calibration_version != state.latest->calibration_version) {
    state.problem =
        device + " is not verified with calibration version " +
        (state.calibration_version ? std::to_string(*state.calibration_version) : "(none active)") +
        ": its last " + Summary(*state.latest) +
        "; a check verifies one calibration: activate the version and verify it again";
  } else if (now_us >= *state.due_at_us) {
    state.problem = device + " is not verified: its last " + Summary(*state.latest) + "; overdue since " +
                    api::Rfc3339Utc(*state.due_at_us) + " (interval " +
                    std::to_string(state.setting->interval_s) + " s); verify it again";
  }
  state.verified = state.problem.empty();
  return state;
}

bool AdmitDevice(storage::Repository& repository, const std::string& device_id, int calibration_version,
                 bool require_device_checks, bool measure_unverified) {
  const DeviceGateState state =
      EvaluateDeviceGate(repository, device_id, calibration_version, require_device_checks, core::NowUs());
  if (state.verified) return false;
  if (measure_unverified) return true;
  throw StatusError(grpc::StatusCode::FAILED_PRECONDITION,
                    state.problem +
                        "; or set options.measure_unverified to measure anyway (stored marked unverified, "
                        "never counted in statistics)");
}

}  // namespace rivet::server
