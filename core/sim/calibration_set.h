#pragma once
// The calibration frames of DEVICE.md section 4 for any device truth: a pillar target (flat
// plate with a lattice of cylindrical pillars at a small unknown offset and rotation, both
// projectors on) and a plain flat plate, with the same appearance and sensor nuisances as
// measurement frames.
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "core/sim/scene.h"

namespace rivet::sim {

struct CalibrationSetSpec {
  std::string name = "calibration";
  std::uint64_t seed = 1;
  DeviceTruth device;
  PillarTarget target;
  Appearance appearance;
  SensorModel sensor;
  CalibrationSetSpec();
};

// JSON keys: name, seed, device, target (as a scene's "pillars"), appearance, sensor.
CalibrationSetSpec CalibrationSetFromJson(const nlohmann::json& json);
CalibrationSetSpec LoadCalibrationSet(const std::string& path);

Scene PillarScene(const CalibrationSetSpec& spec);
Scene FlatScene(const CalibrationSetSpec& spec);

// The target spec the calibration reads (pillarPitchUm, pillarHeightUm, pillarDiameterUm, rows, cols).
nlohmann::json TargetSpecJson(const PillarTarget& target);

}  // namespace rivet::sim
