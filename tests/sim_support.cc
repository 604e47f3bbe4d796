#include "tests/sim_support.h"

#include <nlohmann/json.hpp>

#include "core/calibration/calibrate.h"
#include "core/image/frame.h"
#include "core/sim/renderer.h"

namespace rivet::testing {

CalibrationFrames RenderCalibrationFrames(const sim::CalibrationSetSpec& spec) {
  CalibrationFrames frames;
  frames.pillars_png = core::EncodePng(sim::Render(sim::PillarScene(spec)).colour);
  frames.flat_png = core::EncodePng(sim::Render(sim::FlatScene(spec)).colour);
  frames.target = core::TargetSpecFromJson(sim::TargetSpecJson(spec.target));
  return frames;
}

core::Calibration CalibrateSimulatedDevice(const sim::CalibrationSetSpec& spec) {
  const CalibrationFrames frames = RenderCalibrationFrames(spec);
  return core::Calibrate(frames.pillars_png, frames.flat_png, frames.target, {});
}

std::vector<std::uint8_t> RenderPresetPng(const std::string& preset, std::uint64_t seed) {
  sim::Scene scene = sim::PresetScene(preset);
  scene.seed = seed;
  return core::EncodePng(sim::Render(scene).colour);
}

}  // namespace rivet::testing
