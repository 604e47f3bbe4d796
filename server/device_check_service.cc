#include "server/device_check_service.h"
#include "core/util/clock.h"
#include "server/logging.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "api/record_conversion.h"
#include "core/image/frame.h"
#include "core/pipeline.h"
#include "core/verify/device_check.h"
#include "server/device_gate.h"
#include "server/status.h"

namespace rivet::server {
namespace {

constexpr int kMaxCheckFrames = 10;
constexpr double kMaxCertifiedHeightUm = 250.0;  // within the blue grid's unambiguous range

void Require(bool ok, const std::string& message) {
  if (!ok) throw StatusError(grpc::StatusCode::INVALID_ARGUMENT, message);
}

// The core's options from a setting: the one place the setting's values are judged
// (core::DeviceCheckOptions::Check), for SetDeviceCheckSettings and VerifyDevice alike.
core::DeviceCheckOptions CheckOptions(const storage::DeviceCheckSetting& setting) {
  core::DeviceCheckOptions options;
  options.certified_height_um = setting.certified_height_um;
  options.certified_uncertainty_um = setting.certified_uncertainty_um;
  options.mpe_um = setting.mpe_um;
  options.max_repeatability_um = setting.max_repeatability_um;
  return options;
}

// The artefact is no rivet: the rivet tolerance means nothing for it. Set above the step, so
// that no plateau point is treated (and re-checked) as out of tolerance.
core::MeasureOptions ArtefactMeasureOptions(const storage::DeviceCheckSetting& setting) {
  core::MeasureOptions options;
  options.tolerance_um = 2.0 * setting.certified_height_um;
  return options;
}

}  // namespace

grpc::Status DeviceCheckService::VerifyDevice(grpc::ServerContext* context,
                                              const rivet::v1::VerifyDeviceRequest* request,
                                              rivet::v1::DeviceCheck* response) {
  return GuardedCall("VerifyDevice", context, access_, [&](const Caller& caller) {
    RequireText(request->device_id(), "device_id", kMaxDeviceIdBytes);
    Require(request->images_size() >= 1 && request->images_size() <= kMaxCheckFrames,
            "images: send 1 to " + std::to_string(kMaxCheckFrames) + " frames of the artefact (PNG), not " +
                std::to_string(request->images_size()));
    for (int i = 0; i < request->images_size(); ++i)
      Require(!request->images(i).empty(), "images[" + std::to_string(i) + "] is empty");
    const std::optional<storage::DeviceCheckSetting> setting =
        repository_.GetDeviceCheckSetting(request->device_id());
    if (!setting) {
      throw StatusError(
          grpc::StatusCode::FAILED_PRECONDITION,
          "device '" + request->device_id() +
              "' has no interim-check settings (artefact, MPE, interval): an admin sets them first "
              "(SetDeviceCheckSettings, rivetctl verify-settings)");
    }
    const std::optional<storage::CalibrationRecord> calibration =
        repository_.GetActiveCalibration(request->device_id());
    if (!calibration) {
      throw StatusError(grpc::StatusCode::FAILED_PRECONDITION,
                        "device '" + request->device_id() + "' has no active calibration to check");
    }
    const AdmissionController::Ticket ticket = admission_.Admit(context, "VerifyDevice");
    core::FrameFormat format;
    format.colour_width_px = calibration->calibration.width_px;
    format.colour_height_px = calibration->calibration.height_px;
    std::vector<core::MeasurementResult> results;
    for (const std::string& image : request->images()) {
      ThrowIfCallEnded(context, "before all frames were measured");
      const std::span<const std::uint8_t> png(reinterpret_cast<const std::uint8_t*>(image.data()),
                                              image.size());
      results.push_back(core::Measure(core::DecodeFrame(png, format), calibration->calibration,
                                      ArtefactMeasureOptions(*setting)));
    }
    const core::DeviceCheckResult result = core::EvaluateDeviceCheck(results, CheckOptions(*setting));
    storage::DeviceCheckRecord check;
    check.device_id = request->device_id();
    check.calibration_version = calibration->version;
    check.artefact_id = setting->artefact_id;
    check.certified_height_um = setting->certified_height_um;
    check.certified_uncertainty_um = setting->certified_uncertainty_um;
    check.frame_count = result.frame_count;
    check.measured_height_um = result.measured_height_um;
    check.bias_um = result.bias_um;
    check.repeatability_um = result.repeatability_um;
    check.max_abs_error_um = result.max_abs_error_um;
    check.mpe_um = setting->mpe_um;
    check.passed = result.passed;
    check.reason = result.reason;
    check.checked_by = caller.identity;
    const storage::DeviceCheckRecord stored = repository_.AddDeviceCheck(check);
    api::ToProto(stored, response);
    spdlog::info(
        "verified device={} check_id={} calibration_version={} passed={} bias_um={:.2f} "
        "repeatability_um={:.2f} frames={} by={}",
        stored.device_id, stored.check_id, stored.calibration_version, stored.passed, stored.bias_um,
        stored.repeatability_um, stored.frame_count, caller.identity);
  });
}

grpc::Status DeviceCheckService::SetDeviceCheckSettings(
    grpc::ServerContext* context, const rivet::v1::SetDeviceCheckSettingsRequest* request,
    rivet::v1::DeviceCheckSettings* response) {
  return GuardedCall("SetDeviceCheckSettings", context, access_, [&](const Caller& caller) {
    storage::DeviceCheckSetting setting = api::FromProto(request->settings());
    RequireText(setting.device_id, "settings.device_id", kMaxDeviceIdBytes);
    RequireText(setting.artefact_id, "settings.artefact_id");
    Require(setting.interval_s >= 1, "settings.interval_s must be at least 1 s");
    Require(setting.certified_height_um < kMaxCertifiedHeightUm,
            "settings.certified_height_um must be below 250 um (the blue grid's unambiguous range)");
    if (const std::string problem = CheckOptions(setting).Check(); !problem.empty())
      throw StatusError(grpc::StatusCode::INVALID_ARGUMENT, "settings: " + problem);
    setting.set_by = caller.identity;
    api::ToProto(repository_.AddDeviceCheckSetting(setting), response);
    spdlog::info("check settings device={} interval_s={} mpe_um={:.2f} artefact={} by={}",
                 LogQuoted(setting.device_id), setting.interval_s, setting.mpe_um,
                 LogQuoted(setting.artefact_id), LogQuoted(caller.identity));
  });
}

grpc::Status DeviceCheckService::GetDeviceCheckStatus(grpc::ServerContext* context,
                                                      const rivet::v1::GetDeviceCheckStatusRequest* request,
                                                      rivet::v1::DeviceCheckStatus* response) {
  return GuardedCall("GetDeviceCheckStatus", context, access_, [&](const Caller&) {
    RequireText(request->device_id(), "device_id", kMaxDeviceIdBytes);
    const DeviceGateState state = EvaluateDeviceGate(repository_, request->device_id(), std::nullopt,
                                                     require_device_checks_, core::NowUs());
    response->set_device_id(request->device_id());
    response->set_checks_required(state.checks_required);
    if (state.setting) api::ToProto(*state.setting, response->mutable_settings());
    if (state.latest) api::ToProto(*state.latest, response->mutable_latest_check());
    if (state.due_at_us) *response->mutable_due_at() = api::ToTimestamp(*state.due_at_us);
    response->set_verified(state.verified);
    response->set_problem(state.problem);
  });
}

}  // namespace rivet::server
