#include "api/chart_conversion.h"

#include <algorithm>
#include <set>
#include <stdexcept>
#include <string>

namespace rivet::api {

void ToProto(const core::IndividualsChart& chart, rivet::v1::ControlChart* m) {
  if (static_cast<std::size_t>(m->points_size()) != chart.moving_ranges.size() + 1) {
    throw std::invalid_argument("a chart of " + std::to_string(chart.moving_ranges.size() + 1) +
                                " values given " + std::to_string(m->points_size()) + " points");
  }
  m->set_centre_um(chart.individuals.centre);
  m->set_sigma_um(chart.individuals.sigma);
  m->set_lcl_um(chart.individuals.lcl);
  m->set_ucl_um(chart.individuals.ucl);
  m->set_mr_centre_um(chart.mr_centre);
  m->set_mr_ucl_um(chart.mr_ucl);
  m->set_baseline_points(chart.baseline_points);
  m->set_baseline_complete(chart.baseline_complete);
  m->set_baseline_excluded(static_cast<int>(chart.baseline_excluded.size()));
  for (int i = 0; i < m->points_size(); ++i) {
    rivet::v1::ChartPoint* point = m->mutable_points(i);
    if (i > 0) point->set_moving_range_um(chart.moving_ranges[static_cast<std::size_t>(i) - 1]);
    point->set_baseline(i < chart.baseline_span &&
                        std::find(chart.baseline_excluded.begin(), chart.baseline_excluded.end(), i) ==
                            chart.baseline_excluded.end());
  }
  for (const int index : chart.moving_range_beyond) m->mutable_points(index)->set_moving_range_beyond(true);
  for (const core::RuleViolation& violation : chart.violations) {
    rivet::v1::RuleViolation* out = m->add_violations();
    out->set_rule(violation.rule);
    for (const int index : violation.indices) {
      rivet::v1::ChartPoint* point = m->mutable_points(index);
      if (point->check_id() != 0) {
        out->add_check_ids(point->check_id());
      } else {
        out->add_result_ids(point->result_id());
      }
      if (std::find(point->rules().begin(), point->rules().end(), violation.rule) == point->rules().end()) {
        point->add_rules(violation.rule);
      }
    }
  }
  for (rivet::v1::ChartPoint& point : *m->mutable_points()) {
    std::sort(point.mutable_rules()->begin(), point.mutable_rules()->end());
  }
}

namespace {

// The run-length fields of NelsonRules and of the options, paired once for both directions.
template <typename Visit>
void ForEachRunLength(core::ControlChartOptions& o, Visit visit) {
  using M = rivet::v1::NelsonRules;
  visit(o.rule2_run, &M::has_rule2_run, &M::rule2_run, &M::set_rule2_run);
  visit(o.rule3_run, &M::has_rule3_run, &M::rule3_run, &M::set_rule3_run);
  visit(o.rule4_run, &M::has_rule4_run, &M::rule4_run, &M::set_rule4_run);
  visit(o.rule5_points, &M::has_rule5_points, &M::rule5_points, &M::set_rule5_points);
  visit(o.rule5_window, &M::has_rule5_window, &M::rule5_window, &M::set_rule5_window);
  visit(o.rule6_points, &M::has_rule6_points, &M::rule6_points, &M::set_rule6_points);
  visit(o.rule6_window, &M::has_rule6_window, &M::rule6_window, &M::set_rule6_window);
  visit(o.rule7_run, &M::has_rule7_run, &M::rule7_run, &M::set_rule7_run);
  visit(o.rule8_run, &M::has_rule8_run, &M::rule8_run, &M::set_rule8_run);
}

}  // namespace

void FromProto(const rivet::v1::NelsonRules& m, core::ControlChartOptions* options) {
  if (m.enabled_size() > 0) {
    std::set<int> enabled;  // its range is the core's check, below
    for (const int rule : m.enabled()) {
      if (!enabled.insert(rule).second) {
        throw std::invalid_argument("rules.enabled names rule " + std::to_string(rule) + " twice");
      }
    }
    options->enabled_rules = enabled;
  }
  ForEachRunLength(*options, [&](int& value, auto has, auto get, auto) {
    if ((m.*has)()) value = (m.*get)();
  });
  // The bounds are the core's (one place); its message names the field as NelsonRules does.
  if (const std::string problem = options->CheckRules(); !problem.empty()) {
    throw std::invalid_argument("rules." + problem);
  }
}

void ToProto(const core::ControlChartOptions& options, rivet::v1::NelsonRules* m) {
  m->Clear();
  for (const int rule : options.enabled_rules) m->add_enabled(rule);
  core::ControlChartOptions copy = options;
  ForEachRunLength(copy, [&](int& value, auto, auto, auto set) { (m->*set)(value); });
}

}  // namespace rivet::api
