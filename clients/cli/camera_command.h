#pragma once
// rivetctl camera: what an engineer setting up a head asks of the server's camera.
//   camera info                 what the camera is: kind, vendor, model, serial, protocol, sensor, formats
//   camera settings             its current settings, read back from it: format, size, exposure, gain,
//   trigger camera grab -o FRAME.png    one frame, neither measured nor stored, saved as PNG (colour
//   8/16-bit,
//                               or raw Bayer as 16-bit grey: what rivetctl measure reads back)
#include <CLI/CLI.hpp>

#include "clients/cli/client.h"

namespace rivet::client {

void AddCameraCommand(CLI::App& app, const ClientOptions& connection, int& exit_code);

}  // namespace rivet::client
