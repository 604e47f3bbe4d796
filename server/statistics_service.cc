#include "server/statistics_service.h"

#include "api/record_conversion.h"
#include "server/status.h"

namespace rivet::server {

grpc::Status StatisticsService::GetPartStatistics(grpc::ServerContext* context,
                                                  const rivet::v1::GetPartStatisticsRequest* request,
                                                  rivet::v1::PartStatistics* response) {
  return GuardedCall("GetPartStatistics", context, access_, [&](const Caller&) {
    RequireText(request->part_number(), "part_number");
    rivet::v1::MeasurementFilter filter_message;
    filter_message.set_part_number(request->part_number());
    filter_message.set_aircraft_serial(request->aircraft_serial());
    filter_message.set_device_id(request->device_id());
    if (request->has_calibration_version())
      filter_message.set_calibration_version(request->calibration_version());
    if (request->has_created_from()) *filter_message.mutable_created_from() = request->created_from();
    if (request->has_created_to()) *filter_message.mutable_created_to() = request->created_to();
    const storage::MeasurementFilter filter = api::FromProto(filter_message);

    core::PartStatisticsOptions options;
    if (request->has_tolerance_um()) options.tolerance_um = request->tolerance_um();
    if (request->histogram_bins() != 0) options.histogram_bins = request->histogram_bins();
    if (request->has_worst_count()) options.worst_count = request->worst_count();
    if (request->has_confidence_level()) options.capability.confidence_level = request->confidence_level();
    if (request->has_tolerance_um() && !(request->tolerance_um() > 0.0)) {
      throw StatusError(grpc::StatusCode::INVALID_ARGUMENT, "tolerance_um must be > 0 um when given");
    }
    if (const std::string problem = options.Check(); !problem.empty()) {
      throw StatusError(grpc::StatusCode::INVALID_ARGUMENT, problem);
    }
    const std::vector<storage::MeasurementSummary> rows = repository_.PartMeasurements(filter);
    if (rows.empty()) {
      throw StatusError(grpc::StatusCode::NOT_FOUND,
                        "no measurement of part '" + request->part_number() + "' matches the filter");
    }
    api::ToProto(core::ComputePartStatistics(request->part_number(), rows, options), response);
  });
}

grpc::Status StatisticsService::ListParts(grpc::ServerContext* context,
                                          const rivet::v1::ListPartsRequest* /*request*/,
                                          rivet::v1::ListPartsResponse* response) {
  return GuardedCall("ListParts", context, access_, [&](const Caller&) {
    for (const storage::PartListing& listing : repository_.ListParts()) {
      api::ToProto(listing, response->add_parts());
    }
  });
}

}  // namespace rivet::server
