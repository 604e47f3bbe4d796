#include "api/quality_conversion.h"

#include <map>

#include "api/chart_conversion.h"
#include "api/record_conversion.h"

namespace rivet::api {
namespace {

namespace v1 = rivet::v1;

v1::ExclusionReason ToProto(core::ExclusionReason reason) {
  switch (reason) {
    case core::ExclusionReason::kDegraded: return v1::DEGRADED;
    case core::ExclusionReason::kNoHeight: return v1::NO_HEIGHT;
    case core::ExclusionReason::kSuperseded: return v1::SUPERSEDED;
    case core::ExclusionReason::kUnverified: return v1::UNVERIFIED;
  }
  return v1::EXCLUSION_REASON_UNSPECIFIED;
}

v1::GaugeVerdict ToProto(core::GaugeVerdict verdict) {
  switch (verdict) {
    case core::GaugeVerdict::kAcceptable: return v1::ACCEPTABLE;
    case core::GaugeVerdict::kConditional: return v1::CONDITIONAL;
    case core::GaugeVerdict::kUnacceptable: return v1::UNACCEPTABLE;
  }
  return v1::GAUGE_VERDICT_UNSPECIFIED;
}

void ToProto(const core::AnovaRow& row, v1::AnovaRow* m) {
  m->set_df(row.df);
  m->set_ss_um2(row.ss);
  m->set_ms_um2(row.ms);
  if (row.f) m->set_f(*row.f);
  if (row.p) m->set_p(*row.p);
}

void ToProto(const core::AnovaTable& table, v1::AnovaTable* m) {
  m->set_interaction_included(table.has_interaction);
  ToProto(table.part, m->mutable_part());
  ToProto(table.appraiser, m->mutable_appraiser());
  ToProto(table.interaction, m->mutable_interaction());
  ToProto(table.repeatability, m->mutable_repeatability());
  ToProto(table.total, m->mutable_total());
}

void ToProto(const core::GaugeComponent& c, v1::GaugeComponent* m) {
  m->set_variance_um2(c.variance);
  m->set_sd_um(c.sd);
  m->set_study_variation_um(c.study_variation);
  m->set_percent_total_variation(c.percent_total_variation);
  m->set_percent_contribution(c.percent_contribution);
  if (c.percent_tolerance) m->set_percent_tolerance(*c.percent_tolerance);
}

// EV, AV, GRR, PV, TV, ndc and the verdicts: the same fields in both methods' results and messages.
template <typename Result, typename Message>
void ComponentsToProto(const Result& r, Message* m) {
  ToProto(r.repeatability, m->mutable_repeatability());
  ToProto(r.reproducibility, m->mutable_reproducibility());
  ToProto(r.grr, m->mutable_grr());
  ToProto(r.part, m->mutable_part());
  ToProto(r.total, m->mutable_total());
  m->set_distinct_categories(r.distinct_categories);
  m->set_distinct_categories_note(r.distinct_categories_note);
  m->set_verdict(ToProto(r.verdict));
  if (r.verdict_tolerance) m->set_verdict_tolerance(ToProto(*r.verdict_tolerance));
}

void ToProto(const core::ConfidenceInterval& i, v1::EstimateInterval* m) {
  m->set_estimate(i.estimate);
  m->set_lower(i.lower);
  m->set_upper(i.upper);
}

void ToProto(const core::GaugeStudyIntervals& i, v1::GaugeIntervals* m) {
  m->set_confidence_level(i.confidence_level);
  ToProto(i.repeatability_variance, m->mutable_repeatability_variance_um2());
  ToProto(i.part_variance, m->mutable_part_variance_um2());
  ToProto(i.grr_variance, m->mutable_grr_variance_um2());
  ToProto(i.total_variance, m->mutable_total_variance_um2());
  ToProto(i.percent_grr, m->mutable_percent_grr());
  ToProto(i.ndc_ratio, m->mutable_ndc_ratio());
}

}  // namespace

void ToProto(const core::StudyReading& r, v1::StudyReading* m) {
  m->set_result_id(r.measurement.result_id);
  *m->mutable_measured_at() = ToTimestamp(r.measurement.created_at_us);
  m->set_part(r.part);
  m->set_appraiser(r.appraiser);
  m->set_trial(r.trial);
  m->set_mean_height_um(r.measurement.mean_height_um);
  m->set_device_id(r.measurement.device_id);
  m->set_calibration_version(r.measurement.calibration_version);
}

void ToProto(const core::ExcludedMeasurement& e, v1::ExcludedResult* m) {
  m->set_result_id(e.measurement.result_id);
  m->set_reason(ToProto(e.reason));
  m->set_rivet_id(e.measurement.rivet_id);
  m->set_aircraft_serial(e.measurement.aircraft_serial);
}

void ToProto(const core::GaugeStudyResult& r, v1::GaugeStudy* m) {
  m->set_parts(r.parts);
  m->set_appraisers(r.appraisers);
  m->set_trials(r.trials);
  for (const std::string& name : r.part_names) m->add_part_names(name);
  for (const std::string& name : r.appraiser_names) m->add_appraiser_names(name);
  m->set_grand_mean_um(r.grand_mean);
  ToProto(r.with_interaction, m->mutable_with_interaction());
  if (r.without_interaction) ToProto(*r.without_interaction, m->mutable_without_interaction());
  m->set_interaction_pooled(r.interaction_pooled);
  ToProto(r.appraiser, m->mutable_appraiser());
  ToProto(r.interaction, m->mutable_interaction());
  ComponentsToProto(r, m);
  ToProto(r.intervals, m->mutable_intervals());
}

void ToProto(const core::GaugeRangeMethodResult& r, v1::GaugeRangeMethod* m) {
  m->set_average_range_um(r.statistics.average_range);
  m->set_appraiser_average_difference_um(r.statistics.appraiser_average_difference);
  m->set_part_average_range_um(r.statistics.part_average_range);
  for (const double average : r.appraiser_averages) m->add_appraiser_averages_um(average);
  for (const double average : r.part_averages) m->add_part_averages_um(average);
  m->set_k1(r.k1);
  m->set_k2(r.k2);
  m->set_k3(r.k3);
  m->set_range_upper_limit_um(r.range_upper_limit);
  m->set_ranges_above_limit(r.ranges_above_limit);
  ComponentsToProto(r, m);
}

void ToProto(const core::Type1StudyResult& r, v1::Type1Study* m) {
  m->set_count(r.readings.count);
  m->set_mean_um(r.readings.mean);
  m->set_stddev_um(r.readings.stddev);
  m->set_reference_um(r.reference);
  m->set_tolerance_width_um(r.tolerance_width);
  m->set_bias_um(r.bias);
  m->set_bias_t(r.bias_t);
  m->set_bias_p(r.bias_p);
  m->set_bias_significant(r.bias_significant);
  m->set_cg(r.cg);
  m->set_cgk(r.cgk);
  m->set_percent_var_repeatability(r.percent_var_repeatability);
  m->set_percent_var_repeatability_and_bias(r.percent_var_repeatability_and_bias);
  m->set_capable(r.capable);
  if (r.percent_resolution) m->set_percent_resolution(*r.percent_resolution);
  if (r.resolution_adequate) m->set_resolution_adequate(*r.resolution_adequate);
}

void ToProto(const core::IndividualsChart& chart, const std::vector<storage::MeasurementSummary>& points,
             v1::ControlChart* m) {
  for (const storage::MeasurementSummary& p : points) {
    v1::ChartPoint* point = m->add_points();
    point->set_result_id(p.result_id);
    *point->mutable_measured_at() = ToTimestamp(p.created_at_us);
    point->set_aircraft_serial(p.aircraft_serial);
    point->set_part_number(p.part_number);
    point->set_rivet_id(p.rivet_id);
    point->set_device_id(p.device_id);
    point->set_calibration_version(p.calibration_version);
    point->set_value_um(p.mean_height_um);
  }
  ToProto(chart, m);
}

void ToProto(const storage::AssignableCauseRecord& record, v1::AssignableCause* m) {
  m->set_flag_id(record.flag_id);
  m->set_result_id(record.result_id);
  m->set_device_id(record.device_id);
  m->set_flagged(record.flagged);
  m->set_reason(record.reason);
  m->set_flagged_by(record.flagged_by);
  *m->mutable_flagged_at() = ToTimestamp(record.flagged_at_us);
}

void ToProto(const core::IndividualsChart& chart, const std::vector<storage::MeasurementSummary>& points,
             const std::vector<storage::AssignableCauseRecord>& causes, v1::ControlChart* m) {
  ToProto(chart, points, m);
  std::map<std::string, const storage::AssignableCauseRecord*> by_result;
  for (const storage::AssignableCauseRecord& cause : causes) by_result[cause.result_id] = &cause;
  for (v1::ChartPoint& point : *m->mutable_points()) {
    if (const auto found = by_result.find(point.result_id()); found != by_result.end())
      ToProto(*found->second, point.mutable_assignable_cause());
  }
}

}  // namespace rivet::api
