#pragma once
// rivet.v1.MeasurementService: one frame in (sent or captured), one stored result out.
//
// Follow one frame: validate the context -> Prepare (server/measure_use_case.h: an earlier
// result under the request id, the options, the calibration, the device gate, admission) ->
// Capture only: take the camera's frame -> MeasureFrame (decode or convert, core::Measure while
// another thread hashes the frame, store in one transaction, with the frame when archiving and
// how a GenICam camera took it) -> answer.
//
// The store rule, one for every outcome: a result is stored if and only if the core finished
// measuring it. A call refused, failed, or given up by its caller before the core finished
// stores nothing; one whose caller's deadline passes after that is stored all the same (it is a
// true measurement of a real frame), so DEADLINE_EXCEEDED does not say whether it was: retry
// with the same request_id, which returns the stored result with replayed = true.
#include <memory>

#include "core/pipeline.h"
#include "rivet/v1/measurement_service.grpc.pb.h"
#include "server/admission.h"
#include "server/auth/auth.h"
#include "server/cameras/camera.h"
#include "server/measure_use_case.h"
#include "server/metrics.h"
#include "server/stream_gate.h"
#include "storage/repository.h"

namespace rivet::server {

// ExportMeasurements runs on gRPC's callback API (server/stream_gate.h): a client that does not
// read holds no thread; every other method is synchronous.
class MeasurementService final : public rivet::v1::MeasurementService::WithCallbackMethod_ExportMeasurements<
                                     rivet::v1::MeasurementService::Service> {
 public:
  MeasurementService(storage::Repository& repository, Camera& camera, const AccessControl& access,
                     AdmissionController& admission, StreamGate& streams,
                     const MeasurementServiceOptions& options, ServerMetrics& metrics);

  grpc::Status Measure(grpc::ServerContext* context, const rivet::v1::MeasureRequest* request,
                       rivet::v1::MeasureResponse* response) override;
  grpc::Status Capture(grpc::ServerContext* context, const rivet::v1::CaptureRequest* request,
                       rivet::v1::MeasureResponse* response) override;
  grpc::Status GetMeasurement(grpc::ServerContext* context, const rivet::v1::GetMeasurementRequest* request,
                              rivet::v1::MeasurementRecord* response) override;
  grpc::Status ListMeasurements(grpc::ServerContext* context,
                                const rivet::v1::ListMeasurementsRequest* request,
                                rivet::v1::ListMeasurementsResponse* response) override;
  grpc::ServerWriteReactor<rivet::v1::MeasurementRecord>* ExportMeasurements(
      grpc::CallbackServerContext* context, const rivet::v1::ExportMeasurementsRequest* request) override;
  grpc::Status GetOverlay(grpc::ServerContext* context, const rivet::v1::GetOverlayRequest* request,
                          rivet::v1::GetOverlayResponse* response) override;
  grpc::Status GetCamera(grpc::ServerContext* context, const rivet::v1::GetCameraRequest* request,
                         rivet::v1::CameraInfo* response) override;
  grpc::Status GrabFrame(grpc::ServerContext* context, const rivet::v1::GrabFrameRequest* request,
                         rivet::v1::GrabFrameResponse* response) override;

 private:
  storage::Repository& repository_;
  Camera& camera_;
  const AccessControl& access_;
  AdmissionController& admission_;
  StreamGate& streams_;
  MeasurementServiceOptions options_;
  ServerMetrics& metrics_;  // decode, analysis and write times, verdicts, pattern offsets
  const MeasureDeps deps_;  // Measure's and Capture's use case (measure_use_case.h)
};

}  // namespace rivet::server
