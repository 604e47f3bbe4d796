#include "core/sim/calibration_set.h"

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/util/error.h"
#include "core/util/json_reader.h"

namespace rivet::sim {

CalibrationSetSpec::CalibrationSetSpec() {
  target.present = true;
  target.offset_u_um = 150.0;
  target.offset_v_um = -90.0;
  target.rotation_deg = 0.8;
}

CalibrationSetSpec CalibrationSetFromJson(const nlohmann::json& json) {
  if (!json.is_object()) {
    throw core::InvalidInputError("calibration set must be a JSON object");
  }
  // Reuse the scene reader so that every field is checked the same way.
  nlohmann::json scene_json = nlohmann::json::object();
  for (const auto& [key, value] : json.items()) {
    if (key == "target") {
      if (!value.is_object()) throw core::InvalidInputError("calibration set: target must be a JSON object");
      scene_json["pillars"] = value;
    } else if (key == "name" || key == "seed" || key == "device" || key == "appearance" || key == "sensor") {
      scene_json[key] = value;
    } else {
      throw core::InvalidInputError("calibration set has an unknown key '" + key +
                                    "' (known: name, seed, device, target, appearance, sensor)");
    }
  }
  scene_json["rivet"] = {{"present", false}};
  scene_json["pillars"]["present"] = true;
  const Scene scene = SceneFromJson(scene_json);
  CalibrationSetSpec spec;
  spec.name = scene.name == "custom" ? spec.name : scene.name;
  spec.seed = scene.seed;
  spec.device = scene.device;
  spec.target = scene.pillars;
  if (!json.contains("target") || !json["target"].contains("offset_u_um")) spec.target.offset_u_um = 150.0;
  if (!json.contains("target") || !json["target"].contains("offset_v_um")) spec.target.offset_v_um = -90.0;
  if (!json.contains("target") || !json["target"].contains("rotation_deg")) spec.target.rotation_deg = 0.8;
  spec.appearance = scene.appearance;
  spec.sensor = scene.sensor;
  return spec;
}

CalibrationSetSpec LoadCalibrationSet(const std::string& path) {
  return CalibrationSetFromJson(core::ReadJsonFile(path, "calibration set"));
}

Scene PillarScene(const CalibrationSetSpec& spec) {
  Scene scene;
  scene.name = spec.name + "-pillars";
  scene.seed = spec.seed * 2 + 1;
  scene.device = spec.device;
  scene.rivet.present = false;
  scene.pillars = spec.target;
  scene.pillars.present = true;
  scene.appearance = spec.appearance;
  scene.sensor = spec.sensor;
  return scene;
}

Scene FlatScene(const CalibrationSetSpec& spec) {
  Scene scene = PillarScene(spec);
  scene.name = spec.name + "-flat";
  scene.seed = spec.seed * 2 + 2;
  scene.pillars.present = false;
  return scene;
}

nlohmann::json TargetSpecJson(const PillarTarget& target) {
  return {{"pillarPitchUm", target.pitch_um},
          {"pillarHeightUm", target.height_um},
          {"pillarDiameterUm", target.diameter_um},
          {"rows", target.rows},
          {"cols", target.cols}};
}

}  // namespace rivet::sim
