#pragma once
// Translation between the measurement core's types and the API's messages: the only place
// that knows both, shared by rivetd and rivetctl.
#include "core/pipeline.h"
#include "rivet/v1/calibration.pb.h"
#include "rivet/v1/measurement.pb.h"

namespace rivet::server {

rivet::v1::MeasurementResult::Verdict ToProtoVerdict(core::Verdict verdict);

void ToProto(const core::MeasurementResult& result, rivet::v1::MeasurementResult* message);

// The pillar target's spec, both ways (Calibrate requests).
void ToProto(const core::TargetSpec& spec, rivet::v1::TargetSpec* message);
core::TargetSpec FromProto(const rivet::v1::TargetSpec& message);

// The protobuf JSON mapping of a message, on one line or indented.
std::string ToJson(const google::protobuf::Message& message, bool pretty);

}  // namespace rivet::server
