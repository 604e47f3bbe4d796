// rivetctl: the command-line client of rivetd, and the offline tools of the measurement core.
#include <grpc/support/log.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <exception>

#include "clients/cli/calibrate_command.h"
#include "clients/cli/camera_command.h"
#include "clients/cli/chart_command.h"
#include "clients/cli/exit_codes.h"
#include "clients/cli/export_command.h"
#include "clients/cli/measure_command.h"
#include "clients/cli/migrate_command.h"
#include "clients/cli/records_commands.h"
#include "clients/cli/report_command.h"
#include "clients/cli/server_commands.h"
#include "clients/cli/simulate_command.h"
#include "clients/cli/study_command.h"
#include "clients/cli/verify_command.h"
#include "core/util/error.h"

namespace {

// gRPC core's own lines ("E1224 00:12:34.567 ssl_transport_security.cc:1420] Handshake failed
// ...") are not rivetctl's to print: the message rivetctl prints says what failed and what to do
// (a handshake failure is explained by a probe of its own), and a script reading stderr should
// find that alone. GRPC_VERBOSITY or GRPC_TRACE in the environment keep gRPC's lines, for
// whoever debugs the transport.
void DropGrpcLine(gpr_log_func_args* /*args*/) {}

void SilenceGrpcUnlessAsked() {
  const char* verbosity = std::getenv("GRPC_VERBOSITY");
  const char* trace = std::getenv("GRPC_TRACE");
  if ((verbosity == nullptr || *verbosity == '\0') && (trace == nullptr || *trace == '\0')) {
    gpr_set_log_function(DropGrpcLine);
  }
}

// rivetctl itself; main adds the last guard.
int Run(int argc, char** argv) {
  CLI::App app{"rivetctl: client of rivetd and offline tools of the rivet-inspection head"};
  app.footer(
      "Exit codes: 0 done; 1 negative answer (not serving, FAIL); 2 bad flags or input (TLS flags "
      "that do not fit the server included); 3 server unreachable, timed out or at capacity (retry "
      "later); 4 server refused or failed the call; 5 refused by policy (the caller's role or "
      "identity: PERMISSION_DENIED, UNAUTHENTICATED, or a client certificate the TLS handshake "
      "refused).");
  app.require_subcommand(1);
  rivet::client::ClientOptions connection;
  rivet::client::AddConnectionOptions(app, connection);
  int exit_code = rivet::client::kExitOk;
  rivet::client::AddServerCommands(app, connection, exit_code);
  rivet::client::AddSimulateCommand(app, exit_code);
  rivet::client::AddCalibrateCommand(app, connection, exit_code);
  rivet::client::AddMeasureCommand(app, connection, exit_code);
  rivet::client::AddRecordsCommands(app, connection, exit_code);
  rivet::client::AddReportCommand(app, connection, exit_code);
  rivet::client::AddStudyCommand(app, connection, exit_code);
  rivet::client::AddExportCommand(app, connection, exit_code);
  rivet::client::AddCameraCommand(app, connection, exit_code);
  rivet::client::AddMigrateCommand(app, exit_code);
  rivet::client::AddVerifyCommands(app, connection, exit_code);
  rivet::client::AddFlagCommand(app, connection, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    const int code = app.exit(error);
    return code == 0 ? 0 : rivet::client::kExitBadInput;
  } catch (const rivet::core::InvalidInputError& error) {
    std::fprintf(stderr, "rivetctl: %s\n", error.what());
    return rivet::client::kExitBadInput;
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "rivetctl: %s\n", error.what());
    return rivet::client::kExitBadInput;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "rivetctl: %s\n", error.what());
    return rivet::client::kExitServerError;
  }
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  SilenceGrpcUnlessAsked();
  try {
    return Run(argc, argv);
  } catch (...) {  // what Run does not map: the commands' set-up (CLI11's construction errors)
    std::fprintf(stderr, "rivetctl: internal error while setting up the commands\n");
    return rivet::client::kExitServerError;
  }
}
