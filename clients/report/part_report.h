#pragma once
// The part report: one self-contained HTML page (inline SVG and CSS, no script, nothing fetched
// from anywhere) with the tolerance statistics of one aircraft part, for people and printers.
//
// The renderer is pure: it takes the API's messages, as rivetctl fetched them, and returns the
// page. The charts carry semantic hooks that tests (and a browser test) can count:
//   <table id="summary">        <td data-field="rivets_measured|pass|fail|inconclusive|pass_rate|
//                                mean_um|stddev_um|pp|ppk|cp|cpk|...">
//   <table id="capability">     one <tr class="capability" data-scope="part|rivet|device" data-key
//                               data-meaningful> each, cells data-field="pp|ppk|cp|cpk"
//   <svg id="histogram">        one <rect class="bin" data-count="N"> per bin, <rect class="band">
//                               and two <line class="tolerance-limit" data-um="-T|T">
//   <svg id="run-chart">        one <circle class="point" data-verdict="PASS|FAIL|INCONCLUSIVE">
//                               per measurement with a head, the band and limits as above
//   <svg id="part-map">         only when some rivet has part coordinates: one
//                               <circle class="marker" data-status="..."> per such rivet, and a
//                               <g class="legend-entry" data-status="..." data-count="N"> each
//   <section id="control-charts"> one <figure class="control-chart" data-series="..."
//                               data-rules-applied="1,2,3,4"> a chart, each with <svg class=
//                               "control-chart"> holding a <line class="centre-line" data-um>,
//                               two <line class="control-limit" data-limit="UCL|LCL" data-um>,
//                               one <circle class="chart-point" data-result-id data-flagged=
//                               "true|false" data-rules="1,2" data-assignable-cause="true|false"
//                               data-baseline="true|false"> per point (a <circle class=
//                               "assignable-cause"> ring around a flagged one), a <p class="note
//                               rules-applied">, and a <tr class="violation" data-rule data-points> each
//   <table id="worst-rivets">   one <tr class="rivet"> per worst rivet, with an <img class=
//                               "thumbnail"> (data: URI) or a <div class="thumbnail missing">
//   <table id="calibrations">, <table id="devices">  one <tr class="calibration|device"> each; a
//                               device's <td class="device-check" data-check="verified|
//                               not-verified|not-gated|unknown"> its interim-check status, then
//                               a <figure class="control-chart" data-series="checks DEVICE"> of
//                               its checks' bias per device that has two or more
#include <map>
#include <string>
#include <vector>

#include <google/protobuf/timestamp.pb.h>

#include "rivet/v1/calibration.pb.h"
#include "rivet/v1/device_check.pb.h"
#include "rivet/v1/measurement_service.pb.h"
#include "rivet/v1/quality.pb.h"
#include "rivet/v1/statistics.pb.h"

namespace rivet::report {

// One control chart of the report: a rivet position across aircraft or a device on this part,
// as GetControlChart answered it.
struct ControlChartPanel {
  std::string title;   // e.g. "rivet R0005 across aircraft", "device RH-0001"
  std::string series;  // its data-series hook, e.g. "rivet R0005", "device RH-0001"
  rivet::v1::ControlChart chart;
};

struct PartReportInput {
  rivet::v1::PartStatistics statistics;
  // The part's measurements (re-measurements included), any order; points are not needed.
  std::vector<rivet::v1::MeasurementRecord> measurements;
  // The calibration versions the measurements used (others are ignored).
  std::vector<rivet::v1::CalibrationRecord> calibrations;
  // Interim-check status of each device, by device id, as GetDeviceCheckStatus answered when the
  // report was made; a device missing here is shown as unknown (e.g. an older rivetd).
  std::map<std::string, rivet::v1::DeviceCheckStatus> device_checks;
  // The interim checks of each device on their own control chart (GetControlChart with
  // interim_checks), drawn beside the devices' status; a device with fewer than two checks has none.
  std::vector<ControlChartPanel> device_check_charts;
  // Control charts (limits, centre line, flagged points), and why a series has none.
  std::vector<ControlChartPanel> control_charts;
  std::vector<std::string> control_chart_notes;
  // Overlay pictures of the worst rivets, result id -> PNG bytes.
  std::map<std::string, std::string> thumbnails_png;
  // Shown in place of a missing thumbnail, e.g. why it is missing.
  std::string missing_thumbnail_note = "no overlay: frame not archived";
  // What the report covers beyond the part number, e.g. "aircraft serial MSN0421"; may be empty.
  std::string scope;
  google::protobuf::Timestamp generated_at;
  std::string server_version;
};

// The page, UTF-8. Every text from the input is escaped.
std::string RenderPartReport(const PartReportInput& input);

// Building blocks, exposed for the tests.
// Text for HTML content and attribute values: & < > " ' escaped.
std::string EscapeHtml(const std::string& text);
std::string Base64(const std::string& bytes);
// "2026-12-12 08:42:45Z" (UTC, whole seconds).
std::string FormatTime(const google::protobuf::Timestamp& time);
// True when the measurement found a rivet head: only then is its mean height a height.
bool HasHead(const rivet::v1::MeasurementResult& result);

}  // namespace rivet::report
