#pragma once
// rivetctl subcommands over the stored records of a rivetd server:
//   capture                         measure the frame the server's camera takes now
//   calibrations list|show|activate the device calibration versions
//   history                         stored measurements by filter, as a table, CSV or JSON lines
//   stats PART                      tolerance statistics of a part, as a table or JSON
//   stats ... --chart               a control chart (clients/cli/chart_command.h)
#include <CLI/CLI.hpp>

#include "clients/cli/client.h"

namespace rivet::client {

void AddRecordsCommands(CLI::App& app, const ClientOptions& connection, int& exit_code);

}  // namespace rivet::client
