#include "clients/report/control_chart_svg.h"

#include <algorithm>
#include <cmath>

#include "clients/report/svg.h"
#include "core/stats/nelson_rules.h"

namespace rivet::report {
namespace {

using rivet::v1::ChartPoint;
using rivet::v1::ControlChart;
using svg::Attr;
using svg::Number;
using svg::Raw;

constexpr double kChartHeight = 260.0;
constexpr double kBottomMargin = 40.0;  // less than the other charts: no date axis
constexpr const char* kFlagged = "#c62828";
constexpr const char* kPoint = "#37474f";
constexpr const char* kAssignable = "#ef6c00";

std::string Rules(const ChartPoint& point) {
  std::string rules;
  for (const int rule : point.rules()) {
    if (!rules.empty()) rules += ',';
    rules += std::to_string(rule);
  }
  return rules;
}

std::string RenderChart(const ControlChart& c, const std::string& label) {
  const double bottom = kChartHeight - kBottomMargin;
  const bool checks = c.points_size() > 0 && c.points(0).check_id() != 0;
  double lo_um = std::min(c.lcl_um(), c.centre_um()), hi_um = std::max(c.ucl_um(), c.centre_um());
  for (const ChartPoint& p : c.points()) {
    lo_um = std::min(lo_um, p.value_um());
    hi_um = std::max(hi_um, p.value_um());
  }
  const double pad_um = std::max(0.08 * (hi_um - lo_um), 1.0);
  lo_um -= pad_um;
  hi_um += pad_um;
  const svg::Scale y{lo_um, hi_um, bottom, svg::kMarginTop};
  const svg::Scale x{0.0, static_cast<double>(std::max(1, c.points_size() - 1)), svg::kMarginLeft + 10,
                     svg::kMarginLeft + svg::kPlotWidth - 10};
  std::string svg =
      svg::SvgOpen(Attr("class", "control-chart") + Attr("data-centre-um", Raw(c.centre_um())) +
                       Attr("data-lcl-um", Raw(c.lcl_um())) + Attr("data-ucl-um", Raw(c.ucl_um())),
                   kChartHeight, label);
  svg += svg::Line(svg::kMarginLeft, y(c.centre_um()), svg::kMarginLeft + svg::kPlotWidth, y(c.centre_um()),
                   "centre-line", Attr("data-um", Raw(c.centre_um())));
  for (const auto& [name, value] : {std::pair{"UCL", c.ucl_um()}, {"LCL", c.lcl_um()}}) {
    svg += svg::Line(svg::kMarginLeft, y(value), svg::kMarginLeft + svg::kPlotWidth, y(value),
                     "control-limit", Attr("data-limit", name) + Attr("data-um", Raw(value)));
    svg += svg::Text(svg::kMarginLeft + svg::kPlotWidth - 2, y(value) - 4,
                     std::string(name) + " " + Number(value, 1), "end");
  }
  svg += svg::Text(svg::kMarginLeft + svg::kPlotWidth - 2, y(c.centre_um()) - 4,
                   "centre " + Number(c.centre_um(), 1), "end");
  std::string trace, points;
  for (int i = 0; i < c.points_size(); ++i) {
    const ChartPoint& p = c.points(i);
    const bool flagged = p.rules_size() > 0;
    const bool assignable = p.assignable_cause().flagged();
    std::string rule_note;
    if (flagged) rule_note.append(", rule ").append(Rules(p));
    if (assignable) rule_note.append(", assignable cause: ").append(p.assignable_cause().reason());
    trace += svg::Coord(x(i)) + "," + svg::Coord(y(p.value_um())) + " ";
    // A ring around a point with an assignable cause: charted, but not one of the limits' points.
    if (assignable) {
      points += "<circle class=\"assignable-cause\"" + Attr("data-result-id", p.result_id()) +
                Attr("cx", svg::Coord(x(i))) + Attr("cy", svg::Coord(y(p.value_um()))) + Attr("r", "9") +
                Attr("fill", "none") + Attr("stroke", kAssignable) + Attr("stroke-width", "2") + "/>";
    }
    points += "<circle class=\"chart-point\"" + Attr("data-result-id", ChartPointId(p)) +
              Attr("data-value-um", Raw(p.value_um())) + Attr("data-flagged", flagged ? "true" : "false") +
              Attr("data-rules", Rules(p)) + Attr("data-assignable-cause", assignable ? "true" : "false") +
              Attr("data-baseline", p.baseline() ? "true" : "false") + Attr("cx", svg::Coord(x(i))) +
              Attr("cy", svg::Coord(y(p.value_um()))) + Attr("r", flagged ? "6" : "3.5") +
              Attr("fill", flagged ? kFlagged : kPoint) + "><title>" +
              EscapeHtml(std::string("#").append(std::to_string(i + 1)) + " " + p.aircraft_serial() + " " +
                         p.rivet_id() + " " + p.device_id() + ": " + Number(p.value_um(), 2) + " um" +
                         rule_note + " (" + ChartPointId(p) + ")") +
              "</title></circle>";
  }
  svg += "<polyline class=\"chart-trace\"" + Attr("points", trace) + "/>" + points;
  svg += svg::Line(svg::kMarginLeft, bottom, svg::kMarginLeft + svg::kPlotWidth, bottom, "axis");
  svg += svg::Line(svg::kMarginLeft, bottom, svg::kMarginLeft, svg::kMarginTop, "axis");
  svg += svg::Text(svg::kMarginLeft - 6, y(hi_um) + 10, Number(hi_um, 0), "end");
  svg += svg::Text(svg::kMarginLeft - 6, y(lo_um), Number(lo_um, 0), "end");
  svg += svg::Text(svg::kMarginLeft + svg::kPlotWidth / 2, kChartHeight - 8,
                   checks ? "interim checks in order; bias (measured - certified), um"
                          : "points in measurement order; mean height, um");
  return svg + "</svg>\n";
}

std::string RenderViolations(const ControlChart& c) {
  if (c.violations_size() == 0) return "<p class=\"note no-violations\">No rule violated.</p>\n";
  std::string html =
      "<table class=\"violations\">\n<thead><tr><th>Rule</th><th>Points</th><th>Results</th></tr>"
      "</thead>\n<tbody>\n";
  for (const rivet::v1::RuleViolation& v : c.violations()) {
    std::string ids;
    for (const std::string& id : v.result_ids()) ids += (ids.empty() ? "" : " ") + id;
    for (const std::int64_t id : v.check_ids())
      ids += (ids.empty() ? "check " : " check ") + std::to_string(id);
    const int count = v.result_ids_size() + v.check_ids_size();
    html += "<tr class=\"violation\"" + Attr("data-rule", std::to_string(v.rule())) +
            Attr("data-points", std::to_string(count)) + "><td>" + std::to_string(v.rule()) + ": " +
            EscapeHtml(AppliedRuleName(c, v.rule())) + "</td><td>" + std::to_string(count) +
            "</td><td class=\"ids\">" + EscapeHtml(ids) + "</td></tr>\n";
  }
  return html + "</tbody>\n</table>\n";
}

std::string Caption(const ControlChartPanel& panel) {
  const ControlChart& c = panel.chart;
  std::string baseline =
      c.frozen()
          ? "limits from a frozen baseline"
          : "limits from the first " + std::to_string(c.baseline_points() + c.baseline_excluded()) +
                " points" +
                (c.baseline_excluded() > 0
                     ? " less " + std::to_string(c.baseline_excluded()) + " with an assignable cause (ringed)"
                     : std::string()) +
                (c.baseline_complete() ? "" : " (provisional: the baseline is not complete)");
  return "<figcaption><strong>" + EscapeHtml(panel.title) + "</strong>: " + std::to_string(c.points_size()) +
         " points, centre " + Number(c.centre_um(), 2) + " um, sigma " + Number(c.sigma_um(), 2) + " um, " +
         EscapeHtml(baseline) + "; moving range centre " + Number(c.mr_centre_um(), 2) + " um, UCL " +
         Number(c.mr_ucl_um(), 2) + " um; " + std::to_string(c.excluded_size()) +
         " result(s) left out (degraded, no height or superseded).</figcaption>\n";
}

// "Nelson tests applied: 1 (one point beyond 3 sigma), 2 (9 in a row ...)."
std::string AppliedRulesNote(const ControlChart& c) {
  std::string text;
  for (const int rule : AppliedRules(c)) {
    if (!text.empty()) text += ", ";
    text.append(std::to_string(rule)).append(" (").append(AppliedRuleName(c, rule)).append(")");
  }
  return "<p class=\"note rules-applied\">Nelson tests applied: " + EscapeHtml(text) + ".</p>\n";
}

std::string RulesAttribute(const ControlChart& c) {
  std::string rules;
  for (const int rule : AppliedRules(c)) {
    if (!rules.empty()) rules += ',';
    rules += std::to_string(rule);
  }
  return rules;
}

}  // namespace

std::string RenderControlChartPanel(const ControlChartPanel& panel) {
  return "<figure class=\"control-chart\"" + Attr("data-series", panel.series) +
         Attr("data-rules-applied", RulesAttribute(panel.chart)) + ">\n" + Caption(panel) +
         RenderChart(panel.chart, "Individuals control chart of " + panel.title) +
         AppliedRulesNote(panel.chart) + RenderViolations(panel.chart) + "</figure>\n";
}

std::string ChartPointId(const ChartPoint& point) {
  return point.check_id() != 0 ? "check " + std::to_string(point.check_id()) : point.result_id();
}

std::vector<int> AppliedRules(const ControlChart& c) {
  if (!c.has_rules() || c.rules().enabled_size() == 0) return {1, 2, 3, 4};
  return {c.rules().enabled().begin(), c.rules().enabled().end()};
}

std::string AppliedRuleName(const ControlChart& c, int rule) {
  if (!c.has_rules()) return std::string(core::NelsonRuleName(rule));
  const rivet::v1::NelsonRules& r = c.rules();
  switch (rule) {
    case 2: return core::NelsonRuleName(2, r.rule2_run(), 0);
    case 3: return core::NelsonRuleName(3, r.rule3_run(), 0);
    case 4: return core::NelsonRuleName(4, r.rule4_run(), 0);
    case 5: return core::NelsonRuleName(5, r.rule5_points(), r.rule5_window());
    case 6: return core::NelsonRuleName(6, r.rule6_points(), r.rule6_window());
    case 7: return core::NelsonRuleName(7, r.rule7_run(), 0);
    case 8: return core::NelsonRuleName(8, r.rule8_run(), 0);
    default: return std::string(core::NelsonRuleName(rule));
  }
}

std::string RenderControlCharts(const PartReportInput& input) {
  std::string html;
  if (input.control_charts.empty()) {
    html +=
        "<p class=\"empty\" id=\"control-charts-empty\">No control chart: no series with two counted "
        "results.</p>\n";
  }
  for (const ControlChartPanel& panel : input.control_charts) html += RenderControlChartPanel(panel);
  for (const std::string& note : input.control_chart_notes) {
    html += "<p class=\"note control-chart-note\">" + EscapeHtml(note) + "</p>\n";
  }
  return html;
}

}  // namespace rivet::report
