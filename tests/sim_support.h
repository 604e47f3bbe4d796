#pragma once
// What the tests and benchmarks that measure need from the simulator: a device calibrated the
// way a quality engineer would, from its simulated pillar-target and flat-plate frames.
#include "core/calibration/calibration.h"
#include "core/sim/calibration_set.h"

namespace rivet::testing {

core::Calibration CalibrateSimulatedDevice(const sim::CalibrationSetSpec& spec);

}  // namespace rivet::testing
