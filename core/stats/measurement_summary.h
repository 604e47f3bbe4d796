#pragma once
// One stored measurement as the part and quality statistics need it (no points):
// core/stats/part_statistics.h and quality_statistics.h compute on these; storage selects the rows
// (storage::Repository::PartMeasurements, Summaries, StudyMeasurements).
#include <cstdint>
#include <optional>
#include <string>

#include "core/measurement.h"

namespace rivet::core {

struct MeasurementSummary {
  std::string result_id;
  std::int64_t created_at_us = 0;
  std::string aircraft_serial;
  std::string rivet_id;
  std::string device_id;
  int calibration_version = 0;
  std::optional<double> part_x_mm, part_y_mm;
  Verdict verdict = Verdict::kInconclusive;
  std::string reason;
  double tolerance_um = 0.0;
  double mean_height_um = 0.0;
  double max_abs_height_um = 0.0;
  double mean_uncertainty_um = 0.0;  // expanded, k = 2, of the mean height
  double max_uncertainty_um = 0.0;   // expanded, k = 2, of the worst point (what the verdict used)
  DecisionRule decision_rule = DecisionRule::kIso14253;
  double out_of_tolerance_pct = 0.0;
  int rivet_point_count = 0;
  GridUse grids = GridUse::kNone;  // kRedOnly / kBlueOnly: degraded
  std::string part_number;
  std::string study_id, appraiser;  // the gauge study tags, empty when none
  std::optional<int> trial;
  bool unverified = false;  // storage::MeasurementRecord::unverified: never counted
};

}  // namespace rivet::core
