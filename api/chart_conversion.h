#pragma once
// The I-MR control chart of core/stats in the API's message (rivet/v1/quality.proto), shared by
// rivetd and the report's sample: the message's points are the caller's (identity and value, in
// chart order); this adds what the chart says about them.
#include "core/stats/control_chart.h"
#include "rivet/v1/quality.pb.h"

namespace rivet::api {

// Sets the limits and, for message->points() (one per chart value, in order), their moving
// ranges, baseline flags and rules, and the violations by the points' result ids.
// std::invalid_argument when the message does not hold one point per moving range + 1.
void ToProto(const core::IndividualsChart& chart, rivet::v1::ControlChart* message);

}  // namespace rivet::api
