#pragma once
// The measurement context flags shared by `rivetctl measure` (server mode) and `capture`, and
// the measurement-options flags, with the API messages they fill.
#include <CLI/CLI.hpp>

#include <optional>
#include <string>

#include "rivet/v1/measurement_service.pb.h"

namespace rivet::client {

struct ContextFlags {
  std::string program, serial, part, rivet, device = "RH-0001", station, operator_id, request_id;
  std::optional<double> x_mm, y_mm;
  std::string study_id, appraiser;  // gauge study tags (rivetctl study)
  std::optional<int> trial;
  // Options; the server's defaults when unset.
  std::optional<double> tolerance_um;
  std::string method, decision_rule;
  std::optional<int> calibration_version;
  bool measure_unverified = false;  // measure although the device's interim check failed or is overdue

  rivet::v1::MeasurementContext Context(const std::string& request_id_suffix = "") const;
  rivet::v1::MeasureOptions Options() const;
};

void AddContextFlags(CLI::App& command, ContextFlags& flags);

// One line for a stored measurement: verdict, heights, ids, grid use, pattern offsets.
std::string RecordLine(const rivet::v1::MeasurementRecord& record, bool replayed);

// "grids both", or "grids red only, DEGRADED (one grid, no red/blue cross-check)".
std::string GridUseText(const rivet::v1::MeasurementResult& result);
// "+0.123 px (+1.21 um)" (um when the result carries it), or "n/a (no lattice fitted)".
std::string PatternOffsetText(const rivet::v1::ProjectorResult& projector);

}  // namespace rivet::client
