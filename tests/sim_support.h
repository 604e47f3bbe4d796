#pragma once
// What the tests and benchmarks that measure need from the simulator: a device calibrated the
// way a quality engineer would, from its simulated pillar-target and flat-plate frames.
#include <cstdint>
#include <vector>

#include "core/calibration/calibration.h"
#include "core/sim/calibration_set.h"

namespace rivet::testing {

// The two calibration frames of a simulated device, PNG-encoded as a client would send them,
// and the target spec its maker would supply.
struct CalibrationFrames {
  std::vector<std::uint8_t> pillars_png;
  std::vector<std::uint8_t> flat_png;
  core::TargetSpec target;
};
CalibrationFrames RenderCalibrationFrames(const sim::CalibrationSetSpec& spec);

core::Calibration CalibrateSimulatedDevice(const sim::CalibrationSetSpec& spec);

// A preset scene rendered and PNG-encoded (the colour frame), with the scene's noise seed.
std::vector<std::uint8_t> RenderPresetPng(const std::string& preset, std::uint64_t seed = 1);

}  // namespace rivet::testing
