#pragma once
// What the quality statistics of core/stats are computed on, from stored measurements (pure C++;
// the repository supplies the rows, core/stats does the arithmetic): which results count, how a
// gauge study's readings are named and numbered, and which results make a control chart's series.
//
// Which results count (one rule for studies and charts, CountedInQualityStatistics): a result
// measured on both grids, with a height. A degraded result (one grid only, without the red/blue
// cross-check) or one without a head (no height) is left out and listed with its reason, so that
// the engineer sees it and can measure again; it is never silently part of a study or chart.
//
// A gauge study is the set of results tagged with one MeasurementContext.study_id:
//   part       the rivet: its rivet id, or "SERIAL/PART/RIVET" when the study's results span
//              several aircraft serials or part numbers (the rivet id alone would then merge two)
//   appraiser  MeasurementContext.appraiser (a re-positioning of a head, a fixture), or the
//              device id when none was given (a study across heads)
//   trial      MeasurementContext.trial when given; otherwise the order of measurement: the
//              k-th counted result of (part, appraiser) is trial k, so a result left out is
//              replaced simply by measuring again. With explicit trials a later counted result
//              of the same (part, appraiser, trial) supersedes the earlier one (records are
//              never changed; the latest stands, as for a rivet's current status). A cell
//              must not mix the two ways: that is refused, naming the cell.
// The design must still be complete and balanced; core::AnalyseGaugeStudy names a missing cell.
//
// A control chart's series, in time order:
//   rivet position  (part number, rivet id) across aircraft: one point per aircraft serial,
//                   the latest counted result of that rivet (the earlier ones are superseded)
//   device          every counted result of the head, over time
#include <optional>
#include <string>
#include <vector>

#include "core/stats/gauge_rr.h"
#include "core/stats/measurement_summary.h"

namespace rivet::core {

enum class ExclusionReason { kDegraded, kNoHeight, kSuperseded, kUnverified };
const char* ExclusionReasonName(
    ExclusionReason reason);  // "degraded", "no height", "superseded", "unverified"

// Empty when the result counts in a study or chart; otherwise why not (unverified, no height,
// or degraded, in that order).
std::optional<ExclusionReason> QualityExclusion(const MeasurementSummary& measurement);

struct ExcludedMeasurement {
  MeasurementSummary measurement;
  ExclusionReason reason = ExclusionReason::kDegraded;
};

struct StudyReading {
  MeasurementSummary measurement;
  std::string part;  // as above
  std::string appraiser;
  int trial = 0;
};

struct StudyReadings {
  std::vector<StudyReading> readings;  // counted, by part, appraiser (first appearance), trial
  std::vector<ExcludedMeasurement> excluded;
  // The counted results' tolerance_um when they all share one, um.
  std::optional<double> common_tolerance_um;
  std::vector<core::GaugeMeasurement> GaugeMeasurements() const;  // value: mean height, um
};

// `measurements`: a study's rows, oldest first. Throws core::InvalidInputError when a (part,
// appraiser) cell mixes explicit and implicit trial numbers.
StudyReadings AssembleStudyReadings(const std::vector<MeasurementSummary>& measurements);

enum class ChartSeriesKind { kRivetPosition, kDevice };

struct ChartSeries {
  std::vector<MeasurementSummary> points;  // in the order they were measured
  std::vector<ExcludedMeasurement> excluded;
};

// `measurements`: the series' rows (one rivet position, or one device), oldest first.
ChartSeries AssembleChartSeries(const std::vector<MeasurementSummary>& measurements, ChartSeriesKind kind);

}  // namespace rivet::core
