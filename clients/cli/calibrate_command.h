#pragma once
// rivetctl calibrate: the device calibration of core/calibration/ as an offline tool, for
// quality engineers and acceptance tests. Reads a pillar-target frame, a flat-plate frame and
// the target spec, writes the calibration record as JSON.
#include <CLI/CLI.hpp>

namespace rivet::client {

// Adds `calibrate`; it sets `exit_code` when it runs. Unusable frames or specs are thrown as
// core::InvalidInputError (exit code 2 in main()).
void AddCalibrateCommand(CLI::App& app, int& exit_code);

}  // namespace rivet::client
