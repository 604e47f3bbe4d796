#pragma once
// Translation between the stored records (storage/) and the API's messages. With
// api/conversion.h (core <-> API) it is the only code that knows both sides.
#include <cstdint>
#include <string>

#include <google/protobuf/timestamp.pb.h>

#include "core/stats/part_statistics.h"
#include "rivet/v1/calibration.pb.h"
#include "rivet/v1/device_check.pb.h"
#include "rivet/v1/measurement_service.pb.h"
#include "rivet/v1/statistics.pb.h"
#include "storage/repository.h"

namespace rivet::api {

google::protobuf::Timestamp ToTimestamp(std::int64_t time_us);
// Microseconds since the epoch; std::invalid_argument naming `field` when the Timestamp is out of
// its range (years 1 to 9999) or its nanos are not within a second.
std::int64_t FromTimestamp(const google::protobuf::Timestamp& timestamp, const char* field);
// "2026-12-17T14:02:58Z": a time for messages and logs, to the second.
std::string Rfc3339Utc(std::int64_t time_us);

storage::MeasurementContext FromProto(const rivet::v1::MeasurementContext& message);
void ToProto(const storage::MeasurementContext& context, rivet::v1::MeasurementContext* message);
void ToProto(const storage::MeasurementRecord& record, rivet::v1::MeasurementRecord* message);
void ToProto(const core::Acquisition& acquisition, rivet::v1::Acquisition* message);

// Throws std::invalid_argument for an out-of-range verdict or an inverted time range.
storage::MeasurementFilter FromProto(const rivet::v1::MeasurementFilter& message);

void ToProto(const storage::CalibrationRecord& record, rivet::v1::CalibrationRecord* message);

void ToProto(const core::PartStatistics& statistics, rivet::v1::PartStatistics* message);
void ToProto(const storage::PartListing& listing, rivet::v1::PartListing* message);

// A device's interim-check settings and checks (rivet/v1/device_check.proto).
storage::DeviceCheckSetting FromProto(const rivet::v1::DeviceCheckSettings& message);
void ToProto(const storage::DeviceCheckSetting& setting, rivet::v1::DeviceCheckSettings* message);
void ToProto(const storage::DeviceCheckRecord& check, rivet::v1::DeviceCheck* message);

}  // namespace rivet::api
