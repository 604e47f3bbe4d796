#include "tests/sim_devices.h"

namespace rivet::testing {
namespace {

// One projector's assembly: zenith, azimuth and reticle rotation in degrees.
void Assemble(sim::ProjectorTruth& projector, double theta_deg, double phi_deg, double beta_deg) {
  projector.theta_deg = theta_deg;
  projector.phi_deg = phi_deg;
  projector.beta_deg = beta_deg;
}

}  // namespace

sim::DeviceTruth SecondDevice() {
  sim::DeviceTruth device;
  device.device_id = "SIM-0002";
  Assemble(device.red, 44.2, 1.0, 1.5);
  Assemble(device.blue, 45.8, 181.5, -1.0);
  return device;
}

sim::DeviceTruth ThirdDevice() {
  sim::DeviceTruth device;
  device.device_id = "SIM-0003";
  Assemble(device.red, 45.7, -0.8, -2.0);
  Assemble(device.blue, 44.4, 179.2, 1.2);
  return device;
}

}  // namespace rivet::testing
