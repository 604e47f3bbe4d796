#include "api/chart_conversion.h"

#include <algorithm>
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
  for (int i = 0; i < m->points_size(); ++i) {
    rivet::v1::ChartPoint* point = m->mutable_points(i);
    if (i > 0) point->set_moving_range_um(chart.moving_ranges[static_cast<std::size_t>(i) - 1]);
    point->set_baseline(i < chart.baseline_points);
  }
  for (const int index : chart.moving_range_beyond) m->mutable_points(index)->set_moving_range_beyond(true);
  for (const core::RuleViolation& violation : chart.violations) {
    rivet::v1::RuleViolation* out = m->add_violations();
    out->set_rule(violation.rule);
    for (const int index : violation.indices) {
      rivet::v1::ChartPoint* point = m->mutable_points(index);
      out->add_result_ids(point->result_id());
      if (std::find(point->rules().begin(), point->rules().end(), violation.rule) == point->rules().end()) {
        point->add_rules(violation.rule);
      }
    }
  }
  for (rivet::v1::ChartPoint& point : *m->mutable_points()) {
    std::sort(point.mutable_rules()->begin(), point.mutable_rules()->end());
  }
}

}  // namespace rivet::api
