#pragma once
// rivet.v1.DeviceCheckService: interim checks of a head on its reference artefact
// (core/verify/device_check.h), their settings, and the gate's view of a device (device_gate.h).
#include "rivet/v1/device_check.grpc.pb.h"
#include "server/admission.h"
#include "server/auth/auth.h"
#include "storage/repository.h"

namespace rivet::server {

class DeviceCheckService final : public rivet::v1::DeviceCheckService::Service {
 public:
  DeviceCheckService(storage::Repository& repository, const AccessControl& access,
                     AdmissionController& admission, bool require_device_checks)
      : repository_(repository),
        access_(access),
        admission_(admission),
        require_device_checks_(require_device_checks) {}

  grpc::Status VerifyDevice(grpc::ServerContext* context, const rivet::v1::VerifyDeviceRequest* request,
                            rivet::v1::DeviceCheck* response) override;
  grpc::Status SetDeviceCheckSettings(grpc::ServerContext* context,
                                      const rivet::v1::SetDeviceCheckSettingsRequest* request,
                                      rivet::v1::DeviceCheckSettings* response) override;
  grpc::Status GetDeviceCheckStatus(grpc::ServerContext* context,
                                    const rivet::v1::GetDeviceCheckStatusRequest* request,
                                    rivet::v1::DeviceCheckStatus* response) override;

 private:
  storage::Repository& repository_;
  const AccessControl& access_;
  AdmissionController& admission_;  // VerifyDevice measures frames: admitted as Measure is
  bool require_device_checks_;
};

}  // namespace rivet::server
