#include "api/conversion.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace rivet::api {
namespace {

void ToProto(const core::ProjectorOutcome& outcome, rivet::v1::Projector projector,
             std::optional<double> pixel_pitch_um, rivet::v1::ProjectorResult* m) {
  m->set_projector(projector);
  m->set_usable(outcome.usable);
  m->set_problem(outcome.problem);
  m->set_mean_height_um(outcome.statistics.mean_height_um);
  m->set_max_abs_height_um(outcome.statistics.max_abs_height_um);
  m->set_out_of_tolerance_pct(outcome.statistics.out_of_tolerance_pct);
  m->set_rivet_point_count(outcome.statistics.rivet_point_count);
  m->set_skin_point_count(outcome.statistics.skin_point_count);
  m->set_head_tilt_deg(outcome.statistics.head_tilt_deg);
  m->set_reference_sigma_um(outcome.reference_sigma_um);
  m->set_lattice_fitted(outcome.lattice_fitted);
  m->set_pattern_offset_across_px(outcome.pattern_offset_across_px);
  if (pixel_pitch_um) m->set_pattern_offset_across_um(outcome.pattern_offset_across_px * *pixel_pitch_um);
  m->set_saturated_crossing_count(outcome.saturated_crossing_count);
  m->set_mislocated_crossing_count(outcome.mislocated_crossing_count);
}

using RawFormat = rivet::v1::RawFrame;
constexpr std::pair<RawFormat::PixelFormat, core::PixelFormat> kPixelFormats[] = {
    {RawFormat::BAYER_RG8, core::PixelFormat::kBayerRg8},
    {RawFormat::BAYER_RG12, core::PixelFormat::kBayerRg12},
    {RawFormat::BAYER_RG12P, core::PixelFormat::kBayerRg12Packed},
    {RawFormat::BAYER_RG16, core::PixelFormat::kBayerRg16},
    {RawFormat::RGB8, core::PixelFormat::kRgb8},
    {RawFormat::RGB16, core::PixelFormat::kRgb16},
};

}  // namespace

core::PixelView FromProto(const rivet::v1::RawFrame& m) {
  const auto* known = std::find_if(std::begin(kPixelFormats), std::end(kPixelFormats),
                                   [&](const auto& pair) { return pair.first == m.pixel_format(); });
  if (known == std::end(kPixelFormats)) {
    std::string names;
    for (const auto& [value, format] : kPixelFormats) {
      names += (names.empty() ? "" : ", ") + RawFormat::PixelFormat_Name(value);
    }
    const std::string given = RawFormat::PixelFormat_IsValid(m.pixel_format())
                                  ? RawFormat::PixelFormat_Name(m.pixel_format())
                                  : std::to_string(m.pixel_format());
    throw std::invalid_argument("raw_frame.pixel_format " + given +
                                " is not one rivetd measures; expected one of " + names);
  }
  constexpr std::uint32_t kLargest = 1u << 16;  // px a side: far beyond any sensor, and no overflow
  if (m.width_px() > kLargest || m.height_px() > kLargest) {
    throw std::invalid_argument("raw_frame is " + std::to_string(m.width_px()) + " x " +
                                std::to_string(m.height_px()) + " px; at most " + std::to_string(kLargest) +
                                " px a side");
  }
  return {known->second, static_cast<int>(m.width_px()), static_cast<int>(m.height_px()),
          std::span(reinterpret_cast<const std::uint8_t*>(m.pixels().data()), m.pixels().size())};
}

rivet::v1::RawFrame::PixelFormat ToProto(core::PixelFormat format) {
  for (const auto& [value, known] : kPixelFormats) {
    if (known == format) return value;
  }
  return RawFormat::PIXEL_FORMAT_UNSPECIFIED;
}

rivet::v1::MeasurementResult::Verdict ToProtoVerdict(core::Verdict verdict) {
  switch (verdict) {
    case core::Verdict::kPass: return rivet::v1::MeasurementResult::PASS;
    case core::Verdict::kFail: return rivet::v1::MeasurementResult::FAIL;
    case core::Verdict::kInconclusive: return rivet::v1::MeasurementResult::INCONCLUSIVE;
  }
  return rivet::v1::MeasurementResult::VERDICT_UNSPECIFIED;
}

rivet::v1::MeasurementResult::GridUse ToProtoGridUse(core::GridUse grids) {
  switch (grids) {
    case core::GridUse::kNone: return rivet::v1::MeasurementResult::NO_GRID;
    case core::GridUse::kBoth: return rivet::v1::MeasurementResult::BOTH_GRIDS;
    case core::GridUse::kRedOnly: return rivet::v1::MeasurementResult::RED_ONLY;
    case core::GridUse::kBlueOnly: return rivet::v1::MeasurementResult::BLUE_ONLY;
  }
  return rivet::v1::MeasurementResult::GRID_USE_UNSPECIFIED;
}

void ToProto(const core::MeasurementResult& r, rivet::v1::MeasurementResult* m,
             std::optional<double> pixel_pitch_um) {
  m->set_verdict(ToProtoVerdict(r.verdict));
  m->set_reason(r.reason);
  m->set_grids(ToProtoGridUse(r.grids));
  m->set_degraded(core::IsDegraded(r.grids));
  m->set_method(core::MethodName(r.method));
  m->set_decision_rule(core::DecisionRuleName(r.decision_rule));
  m->set_tolerance_um(r.tolerance_um);
  m->set_mean_height_um(r.statistics.mean_height_um);
  m->set_max_abs_height_um(r.statistics.max_abs_height_um);
  m->set_out_of_tolerance_pct(r.statistics.out_of_tolerance_pct);
  m->set_rivet_point_count(r.statistics.rivet_point_count);
  m->set_skin_point_count(r.statistics.skin_point_count);
  m->set_head_tilt_deg(r.statistics.head_tilt_deg);
  m->set_head_tilt_direction_deg(r.statistics.head_tilt_direction_deg);
  m->set_mean_uncertainty_um(r.mean_uncertainty_um);
  m->set_max_uncertainty_um(r.max_uncertainty_um);
  m->set_head_found(r.head_found);
  m->set_head_centre_u(r.head_centre_u_px);
  m->set_head_centre_v(r.head_centre_v_px);
  m->set_head_diameter_px(r.head_diameter_px);
  m->set_red_blue_difference_um(r.red_blue_difference_um);
  m->set_head_model(core::HeadModelName(r.head_model));
  m->set_head_coverage(r.head_coverage);
  m->set_head_circle_from_rim(r.head_circle_from_rim);
  m->set_head_model_max_abs_um(r.head_model_max_abs_um);
  ToProto(r.red, rivet::v1::RED, pixel_pitch_um, m->add_projectors());
  ToProto(r.blue, rivet::v1::BLUE, pixel_pitch_um, m->add_projectors());
  m->mutable_points()->Reserve(static_cast<int>(r.points.size()));
  for (const core::MeasuredPoint& p : r.points) {
    rivet::v1::MeasuredPoint* point = m->add_points();
    point->set_u(p.u_px);
    point->set_v(p.v_px);
    point->set_theoretical_u(p.theoretical_u_px);
    point->set_theoretical_v(p.theoretical_v_px);
    point->set_height_um(p.height_um);
    point->set_on_rivet(p.on_rivet);
    point->set_out_of_tolerance(p.out_of_tolerance);
    point->set_rejected(p.rejected);
    point->set_projector(p.projector == 0 ? rivet::v1::RED : rivet::v1::BLUE);
  }
  rivet::v1::StageTimes* times = m->mutable_times();
  times->set_channels_ms(r.times.channels_ms);
  times->set_crossings_ms(r.times.crossings_ms);
  times->set_grid_ms(r.times.grid_ms);
  times->set_heights_ms(r.times.heights_ms);
  times->set_total_ms(r.times.total_ms);
}

void ToProto(const core::TargetSpec& spec, rivet::v1::TargetSpec* m) {
  m->set_pillar_pitch_um(spec.pillar_pitch_um);
  m->set_pillar_height_um(spec.pillar_height_um);
  m->set_pillar_diameter_um(spec.pillar_diameter_um);
  m->set_rows(spec.rows);
  m->set_cols(spec.cols);
}

core::TargetSpec FromProto(const rivet::v1::TargetSpec& m) {
  core::TargetSpec spec;
  spec.pillar_pitch_um = m.pillar_pitch_um();
  spec.pillar_height_um = m.pillar_height_um();
  spec.pillar_diameter_um = m.pillar_diameter_um();
  spec.rows = m.rows();
  spec.cols = m.cols();
  return spec;
}

std::string ToJson(const google::protobuf::Message& message, bool pretty) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = pretty;
  options.always_print_primitive_fields = true;  // a zero height is a measurement, not a gap
  options.preserve_proto_field_names = false;
  std::string json;
  const auto status = google::protobuf::util::MessageToJsonString(message, &json, options);
  if (!status.ok()) throw std::runtime_error("cannot write JSON: " + status.ToString());
  return json;
}

}  // namespace rivet::api
