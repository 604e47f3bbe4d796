#pragma once
// rivetctl subcommands that talk to a rivetd server over gRPC.
#include <CLI/CLI.hpp>

#include "clients/cli/client.h"

namespace rivet::client {

// Adds the connection options (--address, --tls-*, --timeout, with RIVET_* environment
// variables) to `app`, bound to `options`.
void AddConnectionOptions(CLI::App& app, ClientOptions& options);

// Adds `health` and `info`; each sets `exit_code` when it runs.
void AddServerCommands(CLI::App& app, const ClientOptions& options, int& exit_code);

// Maps a non-OK gRPC status to a one-line message on stderr and an exit code.
int ReportStatus(const grpc::Status& status, const char* what);

}  // namespace rivet::client
