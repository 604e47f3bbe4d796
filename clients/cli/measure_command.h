#pragma once
// rivetctl measure: one frame measured offline with a calibration file, without a server.
//   rivetctl measure --calibration CALIB.json [--method paper|default] [--tolerance-um 100]
//                    [--decision-rule iso14253|simple] [--overlay OUT.png] [--json] IMAGE
// With --json, exactly one JSON object on stdout: the protobuf JSON mapping of
// rivet.v1.MeasurementResult. Exit 0 whenever a result was produced, whatever its verdict.
// Server mode (no --calibration): rivetctl measure --serial S --part P --rivet R [--device D]
//   [--request-id K] [--x-mm X --y-mm Y] [--tolerance-um T] [--json] [--overlay OUT.png] FILE...
// sends each file to rivetd, which measures and stores it.
#include <CLI/CLI.hpp>

#include "clients/cli/client.h"

namespace rivet::client {

void AddMeasureCommand(CLI::App& app, const ClientOptions& connection, int& exit_code);

}  // namespace rivet::client
