#pragma once
// rivet.v1.CalibrationService: immutable, versioned device calibrations; one active per device.
#include "rivet/v1/calibration.grpc.pb.h"
#include "server/admission.h"
#include "server/auth/auth.h"
#include "server/metrics.h"
#include "storage/repository.h"

namespace rivet::server {

class CalibrationService final : public rivet::v1::CalibrationService::Service {
 public:
  CalibrationService(storage::Repository& repository, const AccessControl& access,
                     AdmissionController& admission, ServerMetrics& metrics)
      : repository_(repository), access_(access), admission_(admission), metrics_(metrics) {}

  grpc::Status Calibrate(grpc::ServerContext* context, const rivet::v1::CalibrateRequest* request,
                         rivet::v1::CalibrationRecord* response) override;
  grpc::Status GetCalibration(grpc::ServerContext* context, const rivet::v1::GetCalibrationRequest* request,
                              rivet::v1::CalibrationRecord* response) override;
  grpc::Status ListCalibrations(grpc::ServerContext* context,
                                const rivet::v1::ListCalibrationsRequest* request,
                                rivet::v1::ListCalibrationsResponse* response) override;
  grpc::Status ActivateCalibration(grpc::ServerContext* context,
                                   const rivet::v1::ActivateCalibrationRequest* request,
                                   rivet::v1::CalibrationRecord* response) override;

 private:
  storage::Repository& repository_;
  const AccessControl& access_;
  AdmissionController& admission_;  // Calibrate decodes two frames: admitted as a measurement is
  ServerMetrics& metrics_;          // database write times
};

}  // namespace rivet::server
