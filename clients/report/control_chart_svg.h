#pragma once
// The part report's control charts (part_report.h): each an individuals chart drawn as inline
// SVG with its centre line, control limits and points in chart order, the points that break a
// Nelson test drawn large and red, and a table of the violations with the
// result ids. The limits, rules and flags are the server's (GetControlChart): drawn, not computed.
#include <string>
#include <vector>

#include "clients/report/part_report.h"

namespace rivet::report {

// The "Control charts" section's content: every panel of input.control_charts, then its notes.
std::string RenderControlCharts(const PartReportInput& input);

// One chart panel: caption, chart, the rules applied and the violations.
std::string RenderControlChartPanel(const ControlChartPanel& panel);
// A point's identity: its result id, or "check N" on an interim-check chart. rivetctl's too.
std::string ChartPointId(const rivet::v1::ChartPoint& point);

// Rule `rule`'s name at the run lengths `chart` says it was tested with (Nelson's own when the
// chart does not say: an older rivetd, which tested 1-4 at Nelson's lengths). rivetctl's too.
std::string AppliedRuleName(const rivet::v1::ControlChart& chart, int rule);
// The tests `chart` applied, in order (1-4 when it does not say).
std::vector<int> AppliedRules(const rivet::v1::ControlChart& chart);

}  // namespace rivet::report
