#pragma once
// rivetctl calibrate: the device calibration of core/calibration/ as an offline tool, for
// quality engineers and acceptance tests. Reads a pillar-target frame, a flat-plate frame and
// the target spec, writes the calibration record as JSON (-o), or, without -o, sends them to
// rivetd, which stores a new calibration version of the device.
#include <CLI/CLI.hpp>

#include "clients/cli/client.h"

namespace rivet::client {

// Adds `calibrate`; it sets `exit_code` when it runs. Unusable frames or specs are thrown as
// core::InvalidInputError (exit code 2 in main()).
void AddCalibrateCommand(CLI::App& app, const ClientOptions& connection, int& exit_code);

}  // namespace rivet::client
