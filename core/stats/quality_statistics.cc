#include "core/stats/quality_statistics.h"

#include <algorithm>
#include <map>
#include <set>
#include <tuple>

#include "core/stats/part_statistics.h"
#include "core/util/error.h"

namespace rivet::core {
namespace {

// The study's part names: the rivet id, unless the rivet ids alone could merge two rivets.
std::vector<std::string> PartNames(const std::vector<MeasurementSummary>& measurements) {
  std::set<std::pair<std::string, std::string>> aircraft_and_part;
  for (const MeasurementSummary& m : measurements)
    aircraft_and_part.insert({m.aircraft_serial, m.part_number});
  std::vector<std::string> names;
  names.reserve(measurements.size());
  for (const MeasurementSummary& m : measurements) {
    names.push_back(aircraft_and_part.size() <= 1
                        ? m.rivet_id
                        : m.aircraft_serial + "/" + m.part_number + "/" + m.rivet_id);
  }
  return names;
}

// Index of `name` in `order`, appending it when new: the order of first appearance.
int Rank(std::vector<std::string>& order, const std::string& name) {
  const auto found = std::find(order.begin(), order.end(), name);
  if (found != order.end()) return static_cast<int>(found - order.begin());
  order.push_back(name);
  return static_cast<int>(order.size()) - 1;
}

}  // namespace

const char* ExclusionReasonName(ExclusionReason reason) {
  switch (reason) {
    case ExclusionReason::kDegraded: return "degraded";
    case ExclusionReason::kNoHeight: return "no height";
    case ExclusionReason::kSuperseded: return "superseded";
    case ExclusionReason::kUnverified: return "unverified";
  }
  return "?";
}

std::optional<ExclusionReason> QualityExclusion(const MeasurementSummary& measurement) {
  if (measurement.unverified) return ExclusionReason::kUnverified;
  if (!HasHeight(measurement)) return ExclusionReason::kNoHeight;
  if (core::IsDegraded(measurement.grids)) return ExclusionReason::kDegraded;
  return std::nullopt;
}

std::vector<core::GaugeMeasurement> StudyReadings::GaugeMeasurements() const {
  std::vector<core::GaugeMeasurement> values;
  values.reserve(readings.size());
  for (const StudyReading& r : readings) {
    values.push_back({r.part, r.appraiser, r.trial, r.measurement.mean_height_um});
  }
  return values;
}

StudyReadings AssembleStudyReadings(const std::vector<MeasurementSummary>& measurements) {
  StudyReadings study;
  const std::vector<std::string> part_names = PartNames(measurements);
  using Cell = std::pair<std::string, std::string>;  // (part, appraiser)
  std::map<Cell, int> implicit_trials;               // counted results without a trial number, so far
  std::set<Cell> explicit_cells;
  std::map<std::tuple<std::string, std::string, int>, std::size_t> explicit_reading;  // -> readings index
  std::vector<bool> superseded;
  for (std::size_t i = 0; i < measurements.size(); ++i) {
    const MeasurementSummary& m = measurements[i];
    if (const std::optional<ExclusionReason> reason = QualityExclusion(m)) {
      study.excluded.push_back({m, *reason});
      continue;
    }
    StudyReading reading{m, part_names[i], m.appraiser.empty() ? m.device_id : m.appraiser, 0};
    const Cell cell{reading.part, reading.appraiser};
    if (m.trial ? implicit_trials.count(cell) != 0 : explicit_cells.count(cell) != 0) {
      throw core::InvalidInputError("part '" + cell.first + "', appraiser '" + cell.second +
                                    "' has results with and without a trial number (result " + m.result_id +
                                    "); tag every result of a cell with its trial, or none");
    }
    if (m.trial) {
      explicit_cells.insert(cell);
      reading.trial = *m.trial;
      // Rows come oldest first: a result of a cell and trial already read supersedes it.
      const auto [slot, fresh] = explicit_reading.try_emplace({cell.first, cell.second, *m.trial}, 0);
      if (!fresh) {
        study.excluded.push_back({study.readings[slot->second].measurement, ExclusionReason::kSuperseded});
        superseded[slot->second] = true;
      }
      slot->second = study.readings.size();
    } else {
      reading.trial = ++implicit_trials[cell];
    }
    study.readings.push_back(std::move(reading));
    superseded.push_back(false);
  }
  std::vector<StudyReading> kept;
  for (std::size_t i = 0; i < study.readings.size(); ++i) {
    if (!superseded[i]) kept.push_back(std::move(study.readings[i]));
  }
  // By part and appraiser in the order they first appeared, then by trial.
  std::vector<std::string> part_order, appraiser_order;
  for (const StudyReading& r : kept) {
    Rank(part_order, r.part);
    Rank(appraiser_order, r.appraiser);
  }
  std::stable_sort(kept.begin(), kept.end(), [&](const StudyReading& a, const StudyReading& b) {
    return std::make_tuple(Rank(part_order, a.part), Rank(appraiser_order, a.appraiser), a.trial) <
           std::make_tuple(Rank(part_order, b.part), Rank(appraiser_order, b.appraiser), b.trial);
  });
  study.readings = std::move(kept);
  for (const StudyReading& r : study.readings) {
    const double tolerance_um = r.measurement.tolerance_um;
    if (&r == &study.readings.front()) {
      study.common_tolerance_um = tolerance_um;
    } else if (study.common_tolerance_um && *study.common_tolerance_um != tolerance_um) {
      study.common_tolerance_um.reset();
      break;
    }
  }
  return study;
}

ChartSeries AssembleChartSeries(const std::vector<MeasurementSummary>& measurements, ChartSeriesKind kind) {
  ChartSeries series;
  std::vector<const MeasurementSummary*> counted;
  for (const MeasurementSummary& m : measurements) {
    if (const std::optional<ExclusionReason> reason = QualityExclusion(m)) {
      series.excluded.push_back({m, *reason});
    } else {
      counted.push_back(&m);
    }
  }
  if (kind == ChartSeriesKind::kRivetPosition) {
    // One point per aircraft: its latest counted result of the rivet.
    std::map<std::string, const MeasurementSummary*> latest;
    for (const MeasurementSummary* m : counted) {
      const MeasurementSummary*& current = latest[m->aircraft_serial];
      if (current == nullptr || IsLater(*m, *current)) current = m;
    }
    std::vector<const MeasurementSummary*> points;
    for (const MeasurementSummary* m : counted) {
      if (latest.at(m->aircraft_serial) == m) {
        points.push_back(m);
      } else {
        series.excluded.push_back({*m, ExclusionReason::kSuperseded});
      }
    }
    counted = std::move(points);
  }
  std::stable_sort(counted.begin(), counted.end(),
                   [](const MeasurementSummary* a, const MeasurementSummary* b) { return IsLater(*b, *a); });
  for (const MeasurementSummary* m : counted) series.points.push_back(*m);
  return series;
}

}  // namespace rivet::core
