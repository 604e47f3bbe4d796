#pragma once
// rivetctl measure: one frame measured offline with a calibration file, without a server.
//   rivetctl measure --calibration CALIB.json [--method paper|default] [--tolerance-um 100]
//                    [--decision-rule iso14253|simple] [--overlay OUT.png] [--json] IMAGE
// With --json, exactly one JSON object on stdout: the protobuf JSON mapping of
// rivet.v1.MeasurementResult. Exit 0 whenever a result was produced, whatever its verdict.
#include <CLI/CLI.hpp>

namespace rivet::client {

void AddMeasureCommand(CLI::App& app, int& exit_code);

}  // namespace rivet::client
