#pragma once
// rivetctl simulate: the head simulator of core/sim/ as an offline tool. It renders a scene (or
// the two frames of a calibration set) to PNG files together with their ground truth, so that
// frames for the server, the tests and the demo can be made without the hardware. The scene
// format is documented in docs/scene-format.md.
#include <CLI/CLI.hpp>

namespace rivet::client {

// Adds `simulate`; it sets `exit_code` when it runs. Bad flags, unusable scenes and files that
// cannot be written are thrown (std::invalid_argument or core::InvalidInputError), which
// main() maps to exit code 2.
void AddSimulateCommand(CLI::App& app, int& exit_code);

}  // namespace rivet::client
