#pragma once
// Simulated measuring heads other than the nominal one of DEVICE.md, shared by the evaluation
// programs (eval_measurement, eval_robustness, and later eval_calibration) so that every one of
// them judges the same devices.
//
// Why: a core that only ever meets the nominal head (theta 45 deg, phi 0 / 180 deg, beta 0) can
// hard-wire those numbers without any test noticing. Real heads are assembled to within about
// a degree: each projector's zenith, azimuth and reticle rotation come out a little different,
// and a calibration of that very head is what the core must rely on. These heads are such
// assemblies; each is measured with its own calibration.
#include "core/sim/scene.h"

namespace rivet::testing {

// Device 2 ("SIM-0002"): red beta +1.5 deg, phi +1.0 deg, theta 44.2 deg;
// blue beta -1.0 deg, phi 181.5 deg, theta 45.8 deg. Everything else nominal.
sim::DeviceTruth SecondDevice();

// Device 3 ("SIM-0003"): red beta -2.0 deg, phi -0.8 deg, theta 45.7 deg;
// blue beta +1.2 deg, phi 179.2 deg, theta 44.4 deg. Everything else nominal.
sim::DeviceTruth ThirdDevice();

}  // namespace rivet::testing
