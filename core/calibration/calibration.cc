#include "core/calibration/calibration.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/image/frame.h"
#include "core/util/error.h"
#include "core/util/json_reader.h"

namespace rivet::core {
namespace {

using nlohmann::json;

json EstimateToJson(const Estimate& estimate) {
  json j = {{"value", estimate.value}};
  if (estimate.uncertainty >= 0.0) j["uncertainty"] = estimate.uncertainty;
  return j;
}

Estimate ReadEstimate(JsonObjectReader reader) {
  Estimate estimate;
  if (!reader.Has("value")) throw InvalidInputError(reader.path() + ".value is missing");
  reader.Read("value", estimate.value);
  reader.Read("uncertainty", estimate.uncertainty);
  reader.Finish();
  return estimate;
}

template <typename T>
void Require(JsonObjectReader& reader, const char* key, T& value) {
  if (!reader.Has(key)) throw InvalidInputError(reader.path() + "." + key + " is missing");
  reader.Read(key, value);
}

json PillarsToJson(const std::vector<PillarIndex>& pillars) {
  json list = json::array();
  for (const PillarIndex& pillar : pillars) list.push_back({pillar.row, pillar.col});
  return list;
}

// [[row, col], ...]: each within the target, none twice.
std::vector<PillarIndex> ReadPillars(const json& j, const std::string& path, const TargetSpec& target) {
  if (!j.is_array()) throw InvalidInputError(path + " must be an array of [row, col] pairs");
  std::vector<PillarIndex> pillars;
  for (std::size_t k = 0; k < j.size(); ++k) {
    const json& pair = j[k];
    const std::string where = path + "[" + std::to_string(k) + "]";
    if (!pair.is_array() || pair.size() != 2 || !pair[0].is_number_integer() || !pair[1].is_number_integer())
      throw InvalidInputError(where + " must be a [row, col] pair of integers");
    const PillarIndex pillar{pair[0].get<int>(), pair[1].get<int>()};
    if (pillar.row < 0 || pillar.row >= target.rows || pillar.col < 0 || pillar.col >= target.cols) {
      throw InvalidInputError(where + " is outside the target's " + std::to_string(target.rows) + " rows x " +
                              std::to_string(target.cols) + " cols");
    }
    if (std::find(pillars.begin(), pillars.end(), pillar) != pillars.end())
      throw InvalidInputError(where + " names a pillar twice");
    pillars.push_back(pillar);
  }
  return pillars;
}

json ProjectorToJson(const ProjectorCalibration& p, int schema_version) {
  json j = {{"name", p.name},
            {"channel", p.channel},
            {"thetaDeg", EstimateToJson(p.theta_deg)},
            {"phiDeg", EstimateToJson(p.phi_deg)},
            {"betaDeg", EstimateToJson(p.beta_deg)},
            {"latticeAPx", p.lattice_a_px},
            {"latticeBPx", p.lattice_b_px},
            {"periodAPx", EstimateToJson(p.period_a_px)},
            {"periodBPx", EstimateToJson(p.period_b_px)},
            {"originPx", p.origin_px},
            {"periodUm", EstimateToJson(p.period_um)},
            {"lineWidthAUm", EstimateToJson(p.line_width_a_um)},
            {"lineWidthBUm", EstimateToJson(p.line_width_b_um)},
            {"lineWidthAPx", p.line_width_a_px},
            {"lineWidthBPx", p.line_width_b_px},
            {"threshold", p.threshold},
            {"crossPattern",
             {{"halfWidthPx", p.cross_pattern.half_width_px},
              {"halfHeightPx", p.cross_pattern.half_height_px},
              {"rows", p.cross_pattern.rows}}},
            {"shadowThetaDeg", EstimateToJson(p.shadow_theta_deg)},
            {"shadowPhiDeg", EstimateToJson(p.shadow_phi_deg)},
            {"shadowsFound", p.shadows_found}};
  if (schema_version >= 2) j["pillarsUsed"] = PillarsToJson(p.pillars_used);
  return j;
}

// `raw` is the object `reader` reads; `target` bounds the pillar indices. Version 2 requires
// pillarsUsed, version 1 refuses it (as an unknown key).
ProjectorCalibration ReadProjector(JsonObjectReader reader, const json& raw, int schema_version,
                                   const TargetSpec& target) {
  ProjectorCalibration p;
  Require(reader, "name", p.name);
  Require(reader, "channel", p.channel);
  p.theta_deg = ReadEstimate(reader.Child("thetaDeg"));
  p.phi_deg = ReadEstimate(reader.Child("phiDeg"));
  p.beta_deg = ReadEstimate(reader.Child("betaDeg"));
  Require(reader, "latticeAPx", p.lattice_a_px);
  Require(reader, "latticeBPx", p.lattice_b_px);
  p.period_a_px = ReadEstimate(reader.Child("periodAPx"));
  p.period_b_px = ReadEstimate(reader.Child("periodBPx"));
  Require(reader, "originPx", p.origin_px);
  p.period_um = ReadEstimate(reader.Child("periodUm"));
  p.line_width_a_um = ReadEstimate(reader.Child("lineWidthAUm"));
  p.line_width_b_um = ReadEstimate(reader.Child("lineWidthBUm"));
  Require(reader, "lineWidthAPx", p.line_width_a_px);
  Require(reader, "lineWidthBPx", p.line_width_b_px);
  Require(reader, "threshold", p.threshold);
  JsonObjectReader pattern = reader.Child("crossPattern");
  Require(pattern, "halfWidthPx", p.cross_pattern.half_width_px);
  Require(pattern, "halfHeightPx", p.cross_pattern.half_height_px);
  Require(pattern, "rows", p.cross_pattern.rows);
  pattern.Finish();
  const auto& cp = p.cross_pattern;
  if (cp.half_width_px < 1 || cp.half_height_px < 1 ||
      cp.rows.size() != static_cast<std::size_t>(2 * cp.half_height_px + 1)) {
    throw InvalidInputError(reader.path() + ".crossPattern must have 2 halfHeightPx + 1 rows");
  }
  for (const std::string& row : cp.rows) {
    if (row.size() != static_cast<std::size_t>(2 * cp.half_width_px + 1) ||
        row.find_first_not_of("01") != std::string::npos) {
      throw InvalidInputError(reader.path() +
                              ".crossPattern rows must be 2 halfWidthPx + 1 characters of 0 or 1");
    }
  }
  p.shadow_theta_deg = ReadEstimate(reader.Child("shadowThetaDeg"));
  p.shadow_phi_deg = ReadEstimate(reader.Child("shadowPhiDeg"));
  reader.Read("shadowsFound", p.shadows_found);
  if (schema_version >= 2) {
    if (!reader.Has("pillarsUsed")) throw InvalidInputError(reader.path() + ".pillarsUsed is missing");
    reader.Skip("pillarsUsed");
    p.pillars_used = ReadPillars(raw["pillarsUsed"], reader.path() + ".pillarsUsed", target);
  }
  reader.Finish();
  if (p.channel < 0 || p.channel > 2) throw InvalidInputError(reader.path() + ".channel must be 0, 1 or 2");
  return p;
}

json RgbToJson(const std::array<Estimate, 3>& rgb) {
  return json::array({EstimateToJson(rgb[0]), EstimateToJson(rgb[1]), EstimateToJson(rgb[2])});
}

std::array<Estimate, 3> ReadRgb(const json& j, const std::string& path) {
  if (!j.is_array() || j.size() != 3)
    throw InvalidInputError(path + " must be an array of 3 estimates (R, G, B)");
  std::array<Estimate, 3> rgb;
  for (std::size_t c = 0; c < 3; ++c)
    rgb[c] = ReadEstimate(JsonObjectReader(j[c], path + "[" + std::to_string(c) + "]"));
  return rgb;
}

}  // namespace

std::string TargetSpec::Check() const {
  if (!(pillar_pitch_um > 0.0)) return "pillarPitchUm must be > 0";
  if (!(pillar_height_um > 0.0)) return "pillarHeightUm must be > 0";
  if (!(pillar_diameter_um > 0.0 && pillar_diameter_um < pillar_pitch_um)) {
    return "pillarDiameterUm must be > 0 and smaller than pillarPitchUm";
  }
  if (rows < 2 || cols < 2 || rows > 50 || cols > 50) return "rows and cols must be between 2 and 50";
  return {};
}

TargetSpec TargetSpecFromJson(const json& j) {
  TargetSpec spec;
  JsonObjectReader reader(j, "target");
  Require(reader, "pillarPitchUm", spec.pillar_pitch_um);
  Require(reader, "pillarHeightUm", spec.pillar_height_um);
  Require(reader, "pillarDiameterUm", spec.pillar_diameter_um);
  Require(reader, "rows", spec.rows);
  Require(reader, "cols", spec.cols);
  reader.Finish();
  if (const std::string problem = spec.Check(); !problem.empty())
    throw InvalidInputError("target spec: " + problem);
  return spec;
}

json TargetSpecToJson(const TargetSpec& spec) {
  return {{"pillarPitchUm", spec.pillar_pitch_um},
          {"pillarHeightUm", spec.pillar_height_um},
          {"pillarDiameterUm", spec.pillar_diameter_um},
          {"rows", spec.rows},
          {"cols", spec.cols}};
}

TargetSpec LoadTargetSpec(const std::string& path) {
  try {
    return TargetSpecFromJson(ReadJsonFile(path, "target spec"));
  } catch (const InvalidInputError& error) {
    throw InvalidInputError(std::string(error.what()) + " (in '" + path + "')");
  }
}

int CrossPattern::ones() const {
  int count = 0;
  for (const std::string& row : rows) count += static_cast<int>(std::count(row.begin(), row.end(), '1'));
  return count;
}

namespace {

json LensToJson(const LensDistortion& lens) {
  return {{"kPerPx2", EstimateToJson({lens.k_per_px2, lens.k_uncertainty_per_px2})},
          {"centreUPx", lens.centre_u_px},
          {"centreVPx", lens.centre_v_px},
          {"flatCrossings", lens.flat_crossings},
          {"residualAcrossPx", lens.residual_across_px}};
}

LensDistortion ReadLens(JsonObjectReader reader) {
  LensDistortion lens;
  const Estimate k = ReadEstimate(reader.Child("kPerPx2"));
  lens.k_per_px2 = k.value;
  lens.k_uncertainty_per_px2 = k.uncertainty;
  Require(reader, "centreUPx", lens.centre_u_px);
  Require(reader, "centreVPx", lens.centre_v_px);
  reader.Read("flatCrossings", lens.flat_crossings);
  reader.Read("residualAcrossPx", lens.residual_across_px);
  reader.Finish();
  // 5e-8 per px^2 moves the corner of a 2048 x 1500 frame by 8 % of its radius: no telecentric
  // lens does that, and the fixed-point inversion converges well within it.
  if (!std::isfinite(lens.k_per_px2) || std::abs(lens.k_per_px2) >= 5e-8) {
    throw InvalidInputError(reader.path() + ".kPerPx2.value must be finite and below 5e-8 in magnitude");
  }
  return lens;
}

}  // namespace

Estimate LensCornerDistortionPct(const Calibration& c) {
  const double corner_px2 = std::pow(std::max(c.lens.centre_u_px, c.width_px - c.lens.centre_u_px), 2) +
                            std::pow(std::max(c.lens.centre_v_px, c.height_px - c.lens.centre_v_px), 2);
  return {100.0 * c.lens.k_per_px2 * corner_px2,
          c.lens.k_uncertainty_per_px2 < 0.0 ? -1.0 : 100.0 * c.lens.k_uncertainty_per_px2 * corner_px2};
}

json CalibrationToJson(const Calibration& c) {
  json j = {{"schemaVersion", c.schema_version},
            {"deviceId", c.device_id},
            {"createdAt", c.created_at},
            {"softwareVersion", c.software_version},
            {"widthPx", c.width_px},
            {"heightPx", c.height_px},
            {"pixelPitchUm", EstimateToJson(c.pixel_pitch_um)},
            {"red", ProjectorToJson(c.red, c.schema_version)},
            {"blue", ProjectorToJson(c.blue, c.schema_version)},
            {"redLedRgb", RgbToJson(c.red_led_rgb)},
            {"blueLedRgb", RgbToJson(c.blue_led_rgb)},
            {"target", TargetSpecToJson(c.target)},
            {"sourceImages", {{"pillarsSha256", c.pillars_sha256}, {"flatSha256", c.flat_sha256}}}};
  if (c.schema_version >= 3) j["lens"] = LensToJson(c.lens);
  return j;
}

Calibration CalibrationFromJson(const json& j) {
  Calibration c;
  JsonObjectReader reader(j, "calibration");
  Require(reader, "schemaVersion", c.schema_version);
  if (c.schema_version < kOldestCalibrationSchemaVersion || c.schema_version > kCalibrationSchemaVersion) {
    throw InvalidInputError("calibration schemaVersion " + std::to_string(c.schema_version) +
                            " is not supported (this software reads versions " +
                            std::to_string(kOldestCalibrationSchemaVersion) + " to " +
                            std::to_string(kCalibrationSchemaVersion) + ")");
  }
  // The target first: it bounds the projectors' pillar indices.
  if (!j.contains("target")) throw InvalidInputError("calibration.target is missing");
  reader.Skip("target");
  c.target = TargetSpecFromJson(j["target"]);
  Require(reader, "deviceId", c.device_id);
  Require(reader, "createdAt", c.created_at);
  reader.Read("softwareVersion", c.software_version);
  Require(reader, "widthPx", c.width_px);
  Require(reader, "heightPx", c.height_px);
  c.pixel_pitch_um = ReadEstimate(reader.Child("pixelPitchUm"));
  c.lens = NoDistortion(c.width_px, c.height_px);
  if (c.schema_version >= 3) c.lens = ReadLens(reader.Child("lens"));
  c.red = ReadProjector(reader.Child("red"), j.value("red", json::object()), c.schema_version, c.target);
  c.blue = ReadProjector(reader.Child("blue"), j.value("blue", json::object()), c.schema_version, c.target);
  reader.Skip("redLedRgb");
  reader.Skip("blueLedRgb");
  if (!j.contains("redLedRgb") || !j.contains("blueLedRgb")) {
    throw InvalidInputError("calibration.redLedRgb and calibration.blueLedRgb are required");
  }
  c.red_led_rgb = ReadRgb(j["redLedRgb"], "calibration.redLedRgb");
  c.blue_led_rgb = ReadRgb(j["blueLedRgb"], "calibration.blueLedRgb");
  JsonObjectReader sources = reader.Child("sourceImages");
  Require(sources, "pillarsSha256", c.pillars_sha256);
  Require(sources, "flatSha256", c.flat_sha256);
  sources.Finish();
  reader.Finish();
  if (!(c.pixel_pitch_um.value > 0.0)) throw InvalidInputError("calibration pixelPitchUm must be > 0");
  // The frame size it calibrated is the size every measurement with it decodes: the same bound.
  if (const std::string problem = FrameFormat{c.width_px, c.height_px}.Check(); !problem.empty()) {
    throw InvalidInputError("calibration widthPx x heightPx (" + std::to_string(c.width_px) + " x " +
                            std::to_string(c.height_px) + "): " + problem);
  }
  return c;
}

Calibration LoadCalibration(const std::string& path) {
  try {
    return CalibrationFromJson(ReadJsonFile(path, "calibration"));
  } catch (const InvalidInputError& error) {
    throw InvalidInputError(std::string(error.what()) + " (in '" + path + "')");
  }
}

}  // namespace rivet::core
