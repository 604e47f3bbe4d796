#pragma once
// The device calibration record (DEVICE.md section 4): immutable, versioned by the service,
// stored as JSON by the offline tools and as the same JSON in the service's database.
//
// Per projector it holds the angles that turn a crossing's shift into a height (theta, phi),
// the reticle rotation beta, the flat-plate lattice (two crossing-to-crossing vectors in
// colour pixels), the line widths, the cross pattern P and the binarisation threshold of the
// paper's detector; for the device, the object-side pixel pitch p and the colour crosstalk.
// Every estimate carries a standard uncertainty (k = 1) where one could be estimated; the
// notes in docs/calibration.md say how each is obtained.
#include <array>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "core/calibration/lens.h"

namespace rivet::core {

// Version 2 added each projector's pillarsUsed, version 3 the lens's distortion. Older records
// are still read (their pillars_used stays empty, their lens distortion-free, as they were
// measured, and their schema_version as it was, so they are written back unchanged).
inline constexpr int kCalibrationSchemaVersion = 3;
inline constexpr int kOldestCalibrationSchemaVersion = 1;

// The pillar target as its maker specifies it (JSON keys in camelCase, as supplied).
struct TargetSpec {
  double pillar_pitch_um = 3000.0;
  double pillar_height_um = 300.0;
  double pillar_diameter_um = 400.0;
  int rows = 4;
  int cols = 6;
  std::string Check() const;
};

// JSON {"pillarPitchUm", "pillarHeightUm", "pillarDiameterUm", "rows", "cols"}; strict.
TargetSpec TargetSpecFromJson(const nlohmann::json& json);
nlohmann::json TargetSpecToJson(const TargetSpec& spec);
TargetSpec LoadTargetSpec(const std::string& path);

// A value with its standard uncertainty (k = 1); uncertainty < 0 means "not estimated".
struct Estimate {
  double value = 0.0;
  double uncertainty = -1.0;
};

// The binary cross pattern P of the paper's detector, centred on a crossing.
struct CrossPattern {
  int half_width_px = 0;          // P spans [-half_width, half_width] in u
  int half_height_px = 0;         // and [-half_height, half_height] in v
  std::vector<std::string> rows;  // '1' where P is set, top row first
  int ones() const;
  bool at(int du, int dv) const {
    return rows[static_cast<std::size_t>(dv) + static_cast<std::size_t>(half_height_px)]
               [static_cast<std::size_t>(du) + static_cast<std::size_t>(half_width_px)] == '1';
  }
};

// One pillar of the target: its row (along +v before rotation) and column (along +u), from 0.
struct PillarIndex {
  int row = 0;
  int col = 0;
  bool operator==(const PillarIndex&) const = default;
  auto operator<=>(const PillarIndex&) const = default;
};

struct ProjectorCalibration {
  std::string name;    // "red" or "blue"
  int channel = 0;     // colour channel carrying this projector: 0 R, 1 G, 2 B
  Estimate theta_deg;  // zenith angle
  Estimate phi_deg;    // azimuth, from +u towards +v
  Estimate beta_deg;   // reticle rotation
  // Flat-plate lattice: displacement between neighbouring crossings along the first (lines
  // across the azimuth) and the second line family's index, in colour pixels.
  std::array<double, 2> lattice_a_px = {0.0, 0.0};
  std::array<double, 2> lattice_b_px = {0.0, 0.0};
  Estimate period_a_px;  // |lattice_a|: along the azimuth when beta = 0 (27.17 px red)
  Estimate period_b_px;  // |lattice_b|: across it (19.21 px red)
  // One crossing of the flat-plate lattice, continuous colour-pixel coordinates.
  std::array<double, 2> origin_px = {0.0, 0.0};
  // Line spacing and width on the plane perpendicular to the beam (reticle x magnification).
  Estimate period_um;
  Estimate line_width_a_um;
  Estimate line_width_b_um;
  double line_width_a_px = 0.0;  // on the image, across the lines of each family
  double line_width_b_px = 0.0;
  // The paper's detector: threshold (fraction of full scale) and cross pattern.
  double threshold = 0.0;
  CrossPattern cross_pattern;
  // Baseline estimates from the pillar shadows (the paper's method), for cross-checking.
  Estimate shadow_theta_deg;
  Estimate shadow_phi_deg;
  int shadows_found = 0;  // distinct pillars whose shadow (complete or not) this channel shows
  // The pillars whose shadows were complete in this channel and entered its lattice fit (the
  // pixel pitch), sorted; empty in a version 1 record, which did not say.
  std::vector<PillarIndex> pillars_used;
};

struct Calibration {
  int schema_version = kCalibrationSchemaVersion;
  std::string device_id;
  std::string created_at;  // RFC 3339, UTC
  std::string software_version;
  int width_px = 0;
  int height_px = 0;
  Estimate pixel_pitch_um;
  // The camera lens's radial distortion (core/calibration/lens.h): every other pixel quantity
  // here (the pitch, the lattices, the angles) is of the ideal, undistorted image.
  LensDistortion lens;
  ProjectorCalibration red;
  ProjectorCalibration blue;
  // Camera channel response (R, G, B) to each LED relative to its own channel's response;
  // uncertainty < 0 where it could not be measured.
  std::array<Estimate, 3> red_led_rgb;
  std::array<Estimate, 3> blue_led_rgb;
  TargetSpec target;
  std::string pillars_sha256;
  std::string flat_sha256;
};

// The lens's radial shift at the frame's corner, in per cent of the corner's distance from the
// distortion's centre (positive: pincushion), with its standard uncertainty (k = 1).
Estimate LensCornerDistortionPct(const Calibration& calibration);

nlohmann::json CalibrationToJson(const Calibration& calibration);
// Strict: throws InvalidInputError naming the field for a missing or malformed one, and for a
// schema version this software does not know.
Calibration CalibrationFromJson(const nlohmann::json& json);
Calibration LoadCalibration(const std::string& path);

}  // namespace rivet::core
