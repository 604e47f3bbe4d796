#pragma once
// Translation between the quality statistics (core/stats: quality_statistics.h and the studies) and the
// API's messages (rivet/v1/quality.proto), and the check of a measurement's study tags.
#include "core/stats/control_chart.h"
#include "core/stats/gauge_rr.h"
#include "core/stats/quality_statistics.h"
#include "core/stats/type1.h"
#include "rivet/v1/quality.pb.h"
#include "storage/repository.h"

namespace rivet::server {

// INVALID_ARGUMENT unless the gauge-study tags of a measurement's context are consistent:
// study_id and appraiser printable and at most 256 bytes, appraiser and trial only with a
// study_id, trial >= 1. (The schema backs this; this says what to fix.)
void CheckStudyTags(const storage::MeasurementContext& context);

void ToProto(const core::StudyReading& reading, rivet::v1::StudyReading* message);
void ToProto(const core::ExcludedMeasurement& excluded, rivet::v1::ExcludedResult* message);
void ToProto(const core::GaugeStudyResult& result, rivet::v1::GaugeStudy* message);
void ToProto(const core::Type1StudyResult& result, rivet::v1::Type1Study* message);
// The chart of `points` (the series' measurements, in chart order).
void ToProto(const core::IndividualsChart& chart, const std::vector<storage::MeasurementSummary>& points,
             rivet::v1::ControlChart* message);

}  // namespace rivet::server
