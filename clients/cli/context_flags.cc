#include "clients/cli/context_flags.h"

#include <cstdio>

namespace rivet::client {
namespace {

std::string ProjectorName(rivet::v1::Projector projector) {
  return projector == rivet::v1::RED ? "red" : projector == rivet::v1::BLUE ? "blue" : "?";
}

}  // namespace

rivet::v1::MeasurementContext ContextFlags::Context(const std::string& request_id_suffix) const {
  rivet::v1::MeasurementContext c;
  c.set_aircraft_program(program);
  c.set_aircraft_serial(serial);
  c.set_part_number(part);
  c.set_rivet_id(rivet);
  c.set_device_id(device);
  c.set_station(station);
  c.set_operator_id(operator_id);
  if (!request_id.empty()) c.set_request_id(request_id + request_id_suffix);
  if (x_mm) c.set_part_x_mm(*x_mm);
  if (y_mm) c.set_part_y_mm(*y_mm);
  c.set_study_id(study_id);
  c.set_appraiser(appraiser);
  if (trial) c.set_trial(*trial);
  return c;
}

rivet::v1::MeasureOptions ContextFlags::Options() const {
  rivet::v1::MeasureOptions o;
  if (tolerance_um) o.set_tolerance_um(*tolerance_um);
  o.set_method(method);
  o.set_decision_rule(decision_rule);
  if (calibration_version) o.set_calibration_version(*calibration_version);
  o.set_measure_unverified(measure_unverified);
  return o;
}

void AddContextFlags(CLI::App& command, ContextFlags& flags) {
  const char* group = "Measurement context (server)";
  command.add_option("--program", flags.program, "aircraft programme, e.g. A350")->group(group);
  command.add_option("--serial", flags.serial, "aircraft serial number (MSN)")->group(group);
  command.add_option("--part", flags.part, "part number")->group(group);
  command.add_option("--rivet", flags.rivet, "rivet id on the part")->group(group);
  command.add_option("--device", flags.device, "measuring head serial")->capture_default_str()->group(group);
  command.add_option("--station", flags.station, "work station")->group(group);
  command.add_option("--operator", flags.operator_id, "operator or robot program")->group(group);
  command.add_option("--request-id", flags.request_id, "idempotency key: a retry stores nothing twice")
      ->group(group);
  command.add_option("--x-mm", flags.x_mm, "rivet position on the part, mm")->group(group);
  command.add_option("--y-mm", flags.y_mm, "rivet position on the part, mm")->group(group);
  command.add_option("--study", flags.study_id, "gauge study id this measurement is a reading of")
      ->group(group);
  command
      .add_option("--appraiser", flags.appraiser,
                  "the study's appraiser, e.g. a re-positioning (default: the device)")
      ->group(group);
  command.add_option("--trial", flags.trial, "the study's trial number (default: order of measurement)")
      ->group(group);
  command
      .add_option("--calibration-version", flags.calibration_version,
                  "device calibration version (default: the active one)")
      ->group(group);
  command
      .add_flag("--measure-unverified", flags.measure_unverified,
                "measure although the device's interim check failed or is overdue (stored marked unverified, "
                "never counted in statistics)")
      ->group(group);
}

std::string GridUseText(const rivet::v1::MeasurementResult& result) {
  std::string text;
  switch (result.grids()) {
    case rivet::v1::MeasurementResult::BOTH_GRIDS: text = "grids both"; break;
    case rivet::v1::MeasurementResult::RED_ONLY: text = "grids red only"; break;
    case rivet::v1::MeasurementResult::BLUE_ONLY: text = "grids blue only"; break;
    case rivet::v1::MeasurementResult::NO_GRID: text = "grids none"; break;
    default: text = "grids unknown"; break;
  }
  // The server's flag, not a rule of our own: the API says which results are degraded.
  if (result.degraded()) text += ", DEGRADED (one grid, no red/blue cross-check)";
  return text;
}

std::string PatternOffsetText(const rivet::v1::ProjectorResult& projector) {
  if (!projector.lattice_fitted()) return "n/a (no lattice fitted)";
  char text[64];
  if (projector.has_pattern_offset_across_um()) {
    std::snprintf(text, sizeof(text), "%+.3f px (%+.2f um)", projector.pattern_offset_across_px(),
                  projector.pattern_offset_across_um());
  } else {
    std::snprintf(text, sizeof(text), "%+.3f px", projector.pattern_offset_across_px());
  }
  return text;
}

namespace {

// "; pattern offset across: red +0.123 px, blue n/a (no lattice fitted)"
std::string PatternOffsetsText(const rivet::v1::MeasurementResult& result) {
  std::string text;
  for (const rivet::v1::ProjectorResult& projector : result.projectors()) {
    text += (text.empty() ? "; pattern offset across: " : ", ") + ProjectorName(projector.projector()) + " " +
            PatternOffsetText(projector);
  }
  return text;
}

}  // namespace

std::string RecordLine(const rivet::v1::MeasurementRecord& record, bool replayed) {
  const rivet::v1::MeasurementResult& r = record.result();
  char line[512];
  std::snprintf(
      line, sizeof(line), "%s %s %s: %s mean %.2f um (U %.2f) max |h| %.2f um, result %s, calibration v%d%s",
      record.context().aircraft_serial().c_str(), record.context().part_number().c_str(),
      record.context().rivet_id().c_str(), rivet::v1::MeasurementResult::Verdict_Name(r.verdict()).c_str(),
      r.mean_height_um(), r.mean_uncertainty_um(), r.max_abs_height_um(), record.result_id().c_str(),
      record.calibration_version(), replayed ? " (replayed)" : "");
  std::string text = std::string(line) + "; " + GridUseText(r) + PatternOffsetsText(r);
  if (r.verdict() != rivet::v1::MeasurementResult::PASS && !r.reason().empty()) text += " - " + r.reason();
  if (record.unverified()) text += " [UNVERIFIED device: not counted in statistics]";
  return text;
}

}  // namespace rivet::client
