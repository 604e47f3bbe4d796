#include "api/record_conversion.h"

#include <google/protobuf/util/time_util.h>
#include <nlohmann/json.hpp>

#include <ctime>
#include <stdexcept>

#include "api/capability_conversion.h"
#include "api/conversion.h"
#include "core/calibration/calibration.h"

namespace rivet::api {
namespace {

using google::protobuf::util::TimeUtil;

void ToProto(const core::Estimate& estimate, rivet::v1::Estimate* m) {
  m->set_value(estimate.value);
  m->set_uncertainty(estimate.uncertainty);
}

void ToProto(const core::ProjectorCalibration& p, rivet::v1::ProjectorCalibrationSummary* m) {
  ToProto(p.theta_deg, m->mutable_theta_deg());
  ToProto(p.phi_deg, m->mutable_phi_deg());
  ToProto(p.beta_deg, m->mutable_beta_deg());
  ToProto(p.period_um, m->mutable_period_um());
  ToProto(p.period_a_px, m->mutable_period_a_px());
  ToProto(p.period_b_px, m->mutable_period_b_px());
}

void ToProto(const core::VerdictCounts& counts, rivet::v1::VerdictCounts* m) {
  m->set_pass(counts.pass);
  m->set_fail(counts.fail);
  m->set_inconclusive(counts.inconclusive);
}

void ToProto(const core::HeightSummary& s, rivet::v1::HeightSummary* m) {
  m->set_count(s.count);
  m->set_mean_um(s.mean_um);
  m->set_stddev_um(s.stddev_um);
  m->set_min_um(s.min_um);
  m->set_max_um(s.max_um);
  m->set_p05_um(s.p05_um);
  m->set_p50_um(s.p50_um);
  m->set_p95_um(s.p95_um);
}

void ToProto(const storage::MeasurementSummary& s, rivet::v1::RivetStatus* m) {
  m->set_aircraft_serial(s.aircraft_serial);
  m->set_rivet_id(s.rivet_id);
  m->set_result_id(s.result_id);
  *m->mutable_measured_at() = ToTimestamp(s.created_at_us);
  m->set_verdict(ToProtoVerdict(s.verdict));
  m->set_reason(s.reason);
  m->set_mean_height_um(s.mean_height_um);
  m->set_max_abs_height_um(s.max_abs_height_um);
  m->set_mean_uncertainty_um(s.mean_uncertainty_um);
  m->set_max_uncertainty_um(s.max_uncertainty_um);
  m->set_decision_rule(core::DecisionRuleName(s.decision_rule));
  m->set_out_of_tolerance_pct(s.out_of_tolerance_pct);
  m->set_tolerance_um(s.tolerance_um);
  m->set_device_id(s.device_id);
  m->set_calibration_version(s.calibration_version);
  if (s.part_x_mm) m->set_part_x_mm(*s.part_x_mm);
  if (s.part_y_mm) m->set_part_y_mm(*s.part_y_mm);
  m->set_grids(ToProtoGridUse(s.grids));
  m->set_degraded(core::IsDegraded(s.grids));  // the rule the counts use
  m->set_has_height(core::HasHeight(s));       // likewise
}

void ToProto(const core::Breakdown& b, rivet::v1::Breakdown* m) {
  m->set_key(b.key);
  ToProto(b.measurements, m->mutable_measurements());
  ToProto(b.mean_height, m->mutable_mean_height());
  m->set_degraded_measurements(b.degraded_measurements);
}

}  // namespace

google::protobuf::Timestamp ToTimestamp(std::int64_t time_us) {
  return TimeUtil::MicrosecondsToTimestamp(time_us);
}

std::string Rfc3339Utc(std::int64_t time_us) {
  const std::time_t seconds =
      static_cast<std::time_t>(time_us / 1'000'000 - (time_us % 1'000'000 < 0 ? 1 : 0));
  std::tm utc{};
  if (gmtime_r(&seconds, &utc) == nullptr) return "(time out of range)";
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

std::int64_t FromTimestamp(const google::protobuf::Timestamp& timestamp, const char* field) {
  // google.protobuf.Timestamp's own range (years 1 to 9999) and nanos within a second; protobuf's
  // conversion would otherwise take any numbers silently.
  if (timestamp.seconds() < TimeUtil::kTimestampMinSeconds ||
      timestamp.seconds() > TimeUtil::kTimestampMaxSeconds || timestamp.nanos() < 0 ||
      timestamp.nanos() > 999999999) {
    throw std::invalid_argument(std::string(field) + " {seconds: " + std::to_string(timestamp.seconds()) +
                                ", nanos: " + std::to_string(timestamp.nanos()) +
                                "} is not a valid Timestamp (years 1 to 9999, nanos 0 to 999999999)");
  }
  return TimeUtil::TimestampToMicroseconds(timestamp);
}

storage::MeasurementContext FromProto(const rivet::v1::MeasurementContext& m) {
  storage::MeasurementContext c;
  c.aircraft_program = m.aircraft_program();
  c.aircraft_serial = m.aircraft_serial();
  c.part_number = m.part_number();
  c.rivet_id = m.rivet_id();
  c.device_id = m.device_id();
  c.station = m.station();
  c.operator_id = m.operator_id();
  c.request_id = m.request_id();
  if (m.has_part_x_mm()) c.part_x_mm = m.part_x_mm();
  if (m.has_part_y_mm()) c.part_y_mm = m.part_y_mm();
  c.study_id = m.study_id();
  c.appraiser = m.appraiser();
  if (m.has_trial()) c.trial = m.trial();
  return c;
}

void ToProto(const storage::MeasurementContext& c, rivet::v1::MeasurementContext* m) {
  m->set_aircraft_program(c.aircraft_program);
  m->set_aircraft_serial(c.aircraft_serial);
  m->set_part_number(c.part_number);
  m->set_rivet_id(c.rivet_id);
  m->set_device_id(c.device_id);
  m->set_station(c.station);
  m->set_operator_id(c.operator_id);
  m->set_request_id(c.request_id);
  if (c.part_x_mm) m->set_part_x_mm(*c.part_x_mm);
  if (c.part_y_mm) m->set_part_y_mm(*c.part_y_mm);
  m->set_study_id(c.study_id);
  m->set_appraiser(c.appraiser);
  if (c.trial) m->set_trial(*c.trial);
}

void ToProto(const storage::MeasurementRecord& r, rivet::v1::MeasurementRecord* m) {
  m->set_result_id(r.result_id);
  *m->mutable_created_at() = ToTimestamp(r.created_at_us);
  ToProto(r.context, m->mutable_context());
  m->set_calibration_version(r.calibration_version);
  m->set_software_version(r.software_version);
  m->set_image_sha256(r.image_sha256);
  m->set_image_width_px(r.image_width_px);
  m->set_image_height_px(r.image_height_px);
  m->set_simulated(r.simulated);
  m->set_image_archived(r.image_archived);
  m->set_frame_source(storage::FrameSourceName(r.frame_source));
  m->set_unverified(r.unverified);
  m->set_acquisition_ms(r.acquisition_ms);
  m->set_processing_ms(r.processing_ms);
  ToProto(r.result, m->mutable_result());
  if (r.acquisition) ToProto(*r.acquisition, m->mutable_acquisition());
}

void ToProto(const core::Acquisition& a, rivet::v1::Acquisition* out) {
  out->set_camera_vendor(a.camera_vendor);
  out->set_camera_model(a.camera_model);
  out->set_camera_serial(a.camera_serial);
  out->set_pixel_format(a.pixel_format);
  out->set_exposure_us(a.exposure_us);
  out->set_gain(a.gain);
  out->set_gain_feature(a.gain_feature);
  out->set_camera_timestamp_ns(a.camera_timestamp_ns);
  *out->mutable_received_at() = ToTimestamp(a.received_at_us);
  out->set_frame_id(a.frame_id);
  out->set_discarded_buffers(static_cast<std::uint32_t>(a.discarded_buffers));
}

storage::MeasurementFilter FromProto(const rivet::v1::MeasurementFilter& m) {
  storage::MeasurementFilter f;
  f.part_number = m.part_number();
  f.aircraft_serial = m.aircraft_serial();
  f.rivet_id = m.rivet_id();
  f.device_id = m.device_id();
  if (m.has_calibration_version()) f.calibration_version = m.calibration_version();
  switch (m.verdict()) {
    case rivet::v1::MeasurementResult::VERDICT_UNSPECIFIED: break;
    case rivet::v1::MeasurementResult::PASS: f.verdict = core::Verdict::kPass; break;
    case rivet::v1::MeasurementResult::FAIL: f.verdict = core::Verdict::kFail; break;
    case rivet::v1::MeasurementResult::INCONCLUSIVE: f.verdict = core::Verdict::kInconclusive; break;
    default:
      throw std::invalid_argument("filter.verdict " + std::to_string(m.verdict()) + " is not a verdict");
  }
  if (m.has_created_from()) f.created_from_us = FromTimestamp(m.created_from(), "filter.created_from");
  if (m.has_created_to()) f.created_to_us = FromTimestamp(m.created_to(), "filter.created_to");
  if (f.created_from_us && f.created_to_us && *f.created_from_us > *f.created_to_us) {
    throw std::invalid_argument("filter.created_from is after filter.created_to");
  }
  return f;
}

void ToProto(const storage::CalibrationRecord& r, rivet::v1::CalibrationRecord* m) {
  const core::Calibration& c = r.calibration;
  m->set_device_id(r.device_id);
  m->set_version(r.version);
  *m->mutable_created_at() = ToTimestamp(r.created_at_us);
  m->set_active(r.active);
  m->set_software_version(c.software_version);
  m->set_pillars_sha256(c.pillars_sha256);
  m->set_flat_sha256(c.flat_sha256);
  m->set_width_px(c.width_px);
  m->set_height_px(c.height_px);
  ToProto(c.pixel_pitch_um, m->mutable_pixel_pitch_um());
  ToProto(core::LensCornerDistortionPct(c), m->mutable_lens_distortion_corner_pct());
  ToProto(c.red, m->mutable_red());
  ToProto(c.blue, m->mutable_blue());
  m->set_calibration_json(core::CalibrationToJson(c).dump(2));
  m->set_created_by(r.created_by);
  m->set_activated_by(r.activated_by);
  if (r.activated_at_us > 0) *m->mutable_activated_at() = ToTimestamp(r.activated_at_us);
}

void ToProto(const core::PartStatistics& s, rivet::v1::PartStatistics* m) {
  m->set_part_number(s.part_number);
  m->set_tolerance_um(s.tolerance_um);
  m->set_rivets_measured(s.rivets_measured);
  ToProto(s.current, m->mutable_current());
  ToProto(s.all, m->mutable_all_measurements());
  ToProto(s.mean_height, m->mutable_mean_height());
  m->set_out_of_tolerance_points_pct(s.out_of_tolerance_points_pct);
  ToProto(s.capability, m->mutable_capability());
  for (const core::PositionCapability& p : s.by_rivet_position) {
    rivet::v1::PositionCapability* position = m->add_by_rivet_position();
    position->set_rivet_id(p.rivet_id);
    ToProto(p.capability, position->mutable_capability());
  }
  rivet::v1::Histogram* histogram = m->mutable_histogram();
  for (double edge : s.histogram.edges_um) histogram->add_edges_um(edge);
  for (int count : s.histogram.counts) histogram->add_counts(count);
  histogram->set_underflow(s.histogram.underflow);
  histogram->set_overflow(s.histogram.overflow);
  for (const auto& rivet : s.rivets) ToProto(rivet, m->add_rivets());
  for (const auto& rivet : s.worst) ToProto(rivet, m->add_worst_rivets());
  for (const auto& b : s.by_calibration) ToProto(b, m->add_by_calibration());
  for (const auto& b : s.by_device) {
    rivet::v1::Breakdown* device = m->add_by_device();
    ToProto(b, device);
    ToProto(b.capability, device->mutable_capability());  // devices only: see statistics.proto
  }
  m->set_degraded_rivets(s.degraded_rivets);
  m->set_degraded_measurements(s.degraded_measurements);
}

void ToProto(const storage::PartListing& p, rivet::v1::PartListing* m) {
  m->set_part_number(p.part_number);
  m->set_aircraft_count(p.aircraft_count);
  m->set_rivet_count(p.rivet_count);
  m->set_measurement_count(p.measurement_count);
  *m->mutable_last_measured_at() = ToTimestamp(p.last_measured_at_us);
}

storage::DeviceCheckSetting FromProto(const rivet::v1::DeviceCheckSettings& m) {
  storage::DeviceCheckSetting setting;
  setting.device_id = m.device_id();
  setting.interval_s = m.interval_s();
  setting.mpe_um = m.mpe_um();
  setting.max_repeatability_um = m.max_repeatability_um();
  setting.artefact_id = m.artefact_id();
  setting.certified_height_um = m.certified_height_um();
  setting.certified_uncertainty_um = m.certified_uncertainty_um();
  return setting;
}

void ToProto(const storage::DeviceCheckSetting& s, rivet::v1::DeviceCheckSettings* m) {
  m->set_device_id(s.device_id);
  m->set_interval_s(s.interval_s);
  m->set_mpe_um(s.mpe_um);
  m->set_max_repeatability_um(s.max_repeatability_um);
  m->set_artefact_id(s.artefact_id);
  m->set_certified_height_um(s.certified_height_um);
  m->set_certified_uncertainty_um(s.certified_uncertainty_um);
  m->set_set_by(s.set_by);
  *m->mutable_set_at() = ToTimestamp(s.set_at_us);
}

void ToProto(const storage::DeviceCheckRecord& c, rivet::v1::DeviceCheck* m) {
  m->set_check_id(c.check_id);
  m->set_device_id(c.device_id);
  m->set_calibration_version(c.calibration_version);
  m->set_artefact_id(c.artefact_id);
  m->set_certified_height_um(c.certified_height_um);
  m->set_certified_uncertainty_um(c.certified_uncertainty_um);
  m->set_frame_count(c.frame_count);
  m->set_measured_height_um(c.measured_height_um);
  m->set_bias_um(c.bias_um);
  m->set_repeatability_um(c.repeatability_um);
  m->set_max_abs_error_um(c.max_abs_error_um);
  m->set_mpe_um(c.mpe_um);
  m->set_passed(c.passed);
  m->set_reason(c.reason);
  m->set_checked_by(c.checked_by);
  *m->mutable_checked_at() = ToTimestamp(c.checked_at_us);
}

}  // namespace rivet::api
