#include "clients/cli/server_commands.h"

#include <cstdio>

#include "clients/cli/exit_codes.h"
#include "clients/cli/transport_probe.h"

namespace rivet::client {
namespace {

// The connection of this process's commands (AddConnectionOptions), for the diagnosis of a
// failed connection; null in programs that report statuses without it (the tests).
const ClientOptions* connection_options = nullptr;

// The longest each step of the diagnosis may take (connect, handshake, first read).
constexpr std::chrono::milliseconds kProbeLimit{2000};

// After an UNAVAILABLE: whether TLS is why (transport_probe.h), said on stderr, with the exit
// code it calls for; `exit_code` when the probe finds no TLS problem.
int ExplainUnavailable(const char* what, int exit_code) {
  if (connection_options == nullptr) return exit_code;
  const TransportDiagnosis diagnosis = ProbeTransport(*connection_options, kProbeLimit);
  if (const std::string explanation = ExplainTransport(diagnosis); !explanation.empty())
    std::fprintf(stderr, "rivetctl %s: %s\n", what, explanation.c_str());
  switch (diagnosis.problem) {
    case TransportProblem::kClientCertificateNeeded:
    case TransportProblem::kClientCertificateRefused: return kExitRefused;
    case TransportProblem::kServerSpeaksTls:
    case TransportProblem::kServerSpeaksPlaintext:
    case TransportProblem::kServerNotTrusted: return kExitBadInput;
    default: return exit_code;
  }
}

}  // namespace

void AddConnectionOptions(CLI::App& app, ClientOptions& options) {
  connection_options = &options;
  app.add_option("--address", options.address, "rivetd address host:port")
      ->envname("RIVET_ADDRESS")
      ->capture_default_str();
  app.add_option("--tls-ca", options.tls_ca_path, "CA bundle (PEM) to verify the server")
      ->envname("RIVET_TLS_CA");
  app.add_option("--tls-cert", options.tls_cert_path, "client certificate (PEM) for mutual TLS")
      ->envname("RIVET_TLS_CERT");
  app.add_option("--tls-key", options.tls_key_path, "client key (PEM) for mutual TLS")
      ->envname("RIVET_TLS_KEY");
  app.add_flag("--tls", options.tls, "use TLS with the system CA store")->envname("RIVET_TLS");
  app.add_option("--timeout", options.timeout_s, "deadline of each call in seconds")
      ->envname("RIVET_TIMEOUT")
      ->capture_default_str();
}

int ReportStatus(const grpc::Status& status, const char* what) {
  std::fprintf(stderr, "rivetctl %s: %s (gRPC %d)\n", what, status.error_message().c_str(),
               static_cast<int>(status.error_code()));
  switch (status.error_code()) {
    case grpc::StatusCode::UNAVAILABLE: return ExplainUnavailable(what, kExitUnavailable);
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
    case grpc::StatusCode::DEADLINE_EXCEEDED: return kExitUnavailable;
    case grpc::StatusCode::INVALID_ARGUMENT: return kExitBadInput;
    case grpc::StatusCode::PERMISSION_DENIED:
    case grpc::StatusCode::UNAUTHENTICATED: return kExitRefused;
    default: return kExitServerError;
  }
}

void AddServerCommands(CLI::App& app, const ClientOptions& options, int& exit_code) {
  CLI::App* health = app.add_subcommand("health", "ask the server whether it is serving (exit 0 if so)");
  health->callback([&options, &exit_code] {
    RivetClient client(options);
    grpc::health::v1::HealthCheckResponse response;
    const grpc::Status status = client.Health(&response);
    if (!status.ok()) {
      exit_code = ReportStatus(status, "health");
      return;
    }
    const bool serving = response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
    std::printf("%s %s\n", options.address.c_str(),
                grpc::health::v1::HealthCheckResponse::ServingStatus_Name(response.status()).c_str());
    exit_code = serving ? kExitOk : kExitFailed;
  });

  CLI::App* info = app.add_subcommand(
      "info", "print the server's version, uptime and database, and whom it takes you for with your role");
  info->callback([&options, &exit_code] {
    RivetClient client(options);
    rivet::v1::ServerInfo response;
    const grpc::Status status = client.GetServerInfo(&response);
    if (!status.ok()) {
      exit_code = ReportStatus(status, "info");
      return;
    }
    std::printf(
        "software_version %s\napi_version      %s\nstarted_at       %s\nuptime_s         %.1f\n"
        "database_path    %s\nprocess_id       %lld\ncaller           %s\ncaller_role      %s (%s)\n",
        response.software_version().c_str(), response.api_version().c_str(), response.started_at().c_str(),
        response.uptime_s(),
        response.database_path().empty() ? "(told to admins only)" : response.database_path().c_str(),
        static_cast<long long>(response.process_id()), response.caller_identity().c_str(),
        response.caller_role().c_str(), response.caller_role_grounds().c_str());
    exit_code = kExitOk;
  });
}

}  // namespace rivet::client
