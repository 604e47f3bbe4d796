#pragma once
// Translation between the quality statistics (core/stats: quality_statistics.h and the studies) and the
// API's messages (rivet/v1/quality.proto).
#include "core/stats/control_chart.h"
#include "core/stats/gauge_rr.h"
#include "core/stats/gauge_rr_range.h"
#include "core/stats/quality_statistics.h"
#include "core/stats/type1.h"
#include "rivet/v1/quality.pb.h"
#include "storage/repository.h"

namespace rivet::api {

void ToProto(const core::StudyReading& reading, rivet::v1::StudyReading* message);
void ToProto(const core::ExcludedMeasurement& excluded, rivet::v1::ExcludedResult* message);
void ToProto(const core::GaugeStudyResult& result, rivet::v1::GaugeStudy* message);
void ToProto(const core::GaugeRangeMethodResult& result, rivet::v1::GaugeRangeMethod* message);
void ToProto(const core::Type1StudyResult& result, rivet::v1::Type1Study* message);
// The chart of `points` (the series' measurements, in chart order).
void ToProto(const storage::AssignableCauseRecord& record, rivet::v1::AssignableCause* message);
// `points` in chart order; `causes` the records in force of any of them (a flagged one within the
// baseline was left out of the limits, as chart says).
void ToProto(const core::IndividualsChart& chart, const std::vector<storage::MeasurementSummary>& points,
             const std::vector<storage::AssignableCauseRecord>& causes, rivet::v1::ControlChart* message);
void ToProto(const core::IndividualsChart& chart, const std::vector<storage::MeasurementSummary>& points,
             rivet::v1::ControlChart* message);

}  // namespace rivet::api
