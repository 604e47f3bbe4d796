#include "tests/sim_support.h"

#include "core/calibration/calibrate.h"
#include "core/image/frame.h"
#include "core/sim/renderer.h"

namespace rivet::testing {

core::Calibration CalibrateSimulatedDevice(const sim::CalibrationSetSpec& spec) {
  return core::Calibrate(core::EncodePng(sim::Render(sim::PillarScene(spec)).colour),
                         core::EncodePng(sim::Render(sim::FlatScene(spec)).colour), core::TargetSpec{}, {});
}

}  // namespace rivet::testing
