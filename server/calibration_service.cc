#include "server/calibration_service.h"
#include "server/logging.h"

#include <spdlog/spdlog.h>

#include "api/conversion.h"
#include "api/record_conversion.h"
#include "core/calibration/calibrate.h"
#include "server/auth/auth.h"
#include "server/status.h"
#include "server/version.h"

namespace rivet::server {
namespace {

std::span<const std::uint8_t> Bytes(const std::string& text) {
  return {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()};
}

}  // namespace

grpc::Status CalibrationService::Calibrate(grpc::ServerContext* context,
                                           const rivet::v1::CalibrateRequest* request,
                                           rivet::v1::CalibrationRecord* response) {
  return GuardedCall("Calibrate", context, access_, [&](const Caller& caller) {
    RequireText(request->device_id(), "device_id", kMaxDeviceIdBytes);
    if (request->pillars_image().empty() || request->flat_image().empty()) {
      throw StatusError(grpc::StatusCode::INVALID_ARGUMENT,
                        "pillars_image and flat_image are both required (PNG bytes of the two frames)");
    }
    const core::TargetSpec target = api::FromProto(request->target());
    if (const std::string problem = target.Check(); !problem.empty()) {
      throw StatusError(grpc::StatusCode::INVALID_ARGUMENT, "target: " + problem);
    }
    const AdmissionController::Ticket ticket = admission_.Admit(context, "Calibrate");
    ThrowIfCallEnded(context, "before its frames were decoded");
    core::CalibrationOptions options;
    options.device_id = request->device_id();
    options.software_version = kSoftwareVersion;
    const core::Calibration calibration =
        core::Calibrate(Bytes(request->pillars_image()), Bytes(request->flat_image()), target, options);
    // Stored whether or not the caller still waits: the store rule of measurement_service.h.
    const storage::CalibrationRecord record = metrics_.TimedWrite("add_calibration", [&] {
      return repository_.AddCalibration(calibration, request->activate(), caller.identity);
    });
    api::ToProto(record, response);
    spdlog::info("calibrated device={} version={} active={} pixel_pitch_um={:.5f} by={}",
                 LogQuoted(record.device_id), record.version, record.active, calibration.pixel_pitch_um.value,
                 LogQuoted(caller.identity));
  });
}

grpc::Status CalibrationService::GetCalibration(grpc::ServerContext* context,
                                                const rivet::v1::GetCalibrationRequest* request,
                                                rivet::v1::CalibrationRecord* response) {
  return GuardedCall("GetCalibration", context, access_, [&](const Caller&) {
    RequireText(request->device_id(), "device_id", kMaxDeviceIdBytes);
    if (request->version() < 0) {
      throw StatusError(grpc::StatusCode::INVALID_ARGUMENT, "version must be >= 1, or 0 for the active one");
    }
    if (request->version() > 0) {
      api::ToProto(repository_.GetCalibration(request->device_id(), request->version()), response);
      return;
    }
    const auto active = repository_.GetActiveCalibration(request->device_id());
    if (!active) {
      throw StatusError(grpc::StatusCode::NOT_FOUND,
                        "device '" + request->device_id() + "' has no active calibration");
    }
    api::ToProto(*active, response);
  });
}

grpc::Status CalibrationService::ListCalibrations(grpc::ServerContext* context,
                                                  const rivet::v1::ListCalibrationsRequest* request,
                                                  rivet::v1::ListCalibrationsResponse* response) {
  return GuardedCall("ListCalibrations", context, access_, [&](const Caller&) {
    LimitText(request->device_id(), "device_id", kMaxDeviceIdBytes);
    for (const storage::CalibrationRecord& record : repository_.ListCalibrations(request->device_id())) {
      api::ToProto(record, response->add_calibrations());
    }
  });
}

grpc::Status CalibrationService::ActivateCalibration(grpc::ServerContext* context,
                                                     const rivet::v1::ActivateCalibrationRequest* request,
                                                     rivet::v1::CalibrationRecord* response) {
  return GuardedCall("ActivateCalibration", context, access_, [&](const Caller& caller) {
    RequireText(request->device_id(), "device_id", kMaxDeviceIdBytes);
    if (request->version() < 1) {
      throw StatusError(grpc::StatusCode::INVALID_ARGUMENT, "version must be >= 1");
    }
    api::ToProto(metrics_.TimedWrite("activate_calibration",
                                     [&] {
                                       return repository_.ActivateCalibration(
                                           request->device_id(), request->version(), caller.identity);
                                     }),
                 response);
    spdlog::info("activated device={} version={} by={}", LogQuoted(request->device_id()), request->version(),
                 LogQuoted(caller.identity));
  });
}

}  // namespace rivet::server
