#pragma once
// Translation between the measurement core's types and the API's messages: the only place
// that knows both, shared by rivetd and rivetctl.
#include <optional>

#include "core/image/pixels.h"
#include "core/pipeline.h"
#include "rivet/v1/calibration.pb.h"
#include "rivet/v1/measurement.pb.h"
#include "rivet/v1/measurement_service.pb.h"

namespace rivet::api {

rivet::v1::MeasurementResult::Verdict ToProtoVerdict(core::Verdict verdict);

rivet::v1::MeasurementResult::GridUse ToProtoGridUse(core::GridUse grids);

// `pixel_pitch_um`, the calibration's, when the caller has it: each projector's pattern offset is
// then also given in um.
void ToProto(const core::MeasurementResult& result, rivet::v1::MeasurementResult* message,
             std::optional<double> pixel_pitch_um = std::nullopt);

// The pillar target's spec, both ways (Calibrate requests).
void ToProto(const core::TargetSpec& spec, rivet::v1::TargetSpec* message);
core::TargetSpec FromProto(const rivet::v1::TargetSpec& message);

// A raw frame of a request as a view of its bytes (valid while `message` lives), and the
// format both ways. std::invalid_argument, listing the formats, for one the core does not take;
// the rest (size, byte count) is the core's to check (core::FrameFromPixels).
core::PixelView FromProto(const rivet::v1::RawFrame& message);
rivet::v1::RawFrame::PixelFormat ToProto(core::PixelFormat format);

// The protobuf JSON mapping of a message, on one line or indented.
std::string ToJson(const google::protobuf::Message& message, bool pretty);

}  // namespace rivet::api
