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

// A request's choice of Nelson's tests over `options`: its set fields replace those of `options`
// (an empty `enabled` keeps options' rules). std::invalid_argument naming the field, e.g.
// "rules.rule2_run 1 must be >= 2 (...)", "rules.enabled names rule 5 twice".
void FromProto(const rivet::v1::NelsonRules& message, core::ControlChartOptions* options);
// The tests and run lengths `options` applies, every field set.
void ToProto(const core::ControlChartOptions& options, rivet::v1::NelsonRules* message);

}  // namespace rivet::api
