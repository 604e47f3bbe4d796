#pragma once
// rivetd's configuration: every setting has a flag and an environment variable (flags win),
// and a default that is safe on a factory network (loopback only, a database under ./var/).
#include <cstdint>
#include <string>

#include "server/admission.h"
#include "server/cameras/camera.h"
#include "server/stream_gate.h"

namespace CLI {
class App;
}

namespace rivet::server {

// How the server reclaims the connections of peers that are gone (gRPC's channel arguments).
struct ConnectionOptions {
  // A ping on a connection silent this long, ms, and the connection closed when the ping is not
  // answered within keepalive_timeout_ms: a peer that vanished (cable pulled, host crashed)
  // without closing its TCP connection.
  int keepalive_time_ms = 60000;
  int keepalive_timeout_ms = 20000;
  // A connection without a call for this long is closed, ms (its client reconnects when it calls).
  int max_idle_ms = 600000;
  // A connection older than this is asked to go (GOAWAY), ms; calls still running on it are cut
  // max_age_grace_ms later. No connection holds the server's resources for ever; the grace is
  // the longest stream (StreamOptions::max_stream_ms) so that none is cut by it.
  int max_age_ms = 3600000;
  int max_age_grace_ms = 600000;

  // Empty when usable, otherwise what is wrong.
  std::string Check() const;
};

struct ServerConfig {
  // host:port to listen on. Default loopback: exposing the service is a deliberate choice.
  std::string listen_address = "127.0.0.1:50051";
  // SQLite database file (its folder is created when missing), or a PostgreSQL libpq URI
  // (postgresql://...; storage::OpenRepository), served by a pool of --threads + 2 connections.
  std::string database_path = "var/rivet.db";
  // Admission control (server/admission.h): frames analysed at once (Measure, Capture,
  // Calibrate, GetOverlay; 0 = one per hardware core), calls waiting beyond those (-1 = twice
  // the threads), and the longest wait before RESOURCE_EXHAUSTED, ms.
  AdmissionOptions admission;
  // Server-streaming calls (ExportMeasurements): streams per caller and in all, how long a record
  // may wait unread and how long a stream may last (server/stream_gate.h).
  StreamOptions streams;
  // Keepalive and connection age (see ConnectionOptions).
  ConnectionOptions connections;
  // Server reflection streams served at once (grpc_cli needs one per session): each holds one
  // of the server's call threads while its client sends nothing (server/interceptors.h), so a
  // few, never so many that they could take the threads Measure and Capture need.
  int max_reflection_streams = 2;
  // Largest request or response message, in MiB (a raw Bayer frame PNG is up to ~25 MiB).
  int max_message_mib = 64;
  // TLS: server certificate chain and private key (PEM). Both empty = plaintext.
  std::string tls_cert_path;
  std::string tls_key_path;
  // Mutual TLS: CA bundle (PEM) that client certificates must chain to; requires TLS.
  std::string tls_client_ca_path;
  // Access control (server/auth/auth.h): the policy file giving client-certificate identities their
  // roles (server/auth/policy.h); requires mutual TLS. Empty: certificates may read and measure.
  std::string policy_path;
  // Serve plaintext on an address other hosts can reach, everyone there with full access.
  // Dangerous: without it rivetd refuses to listen beyond loopback without TLS.
  bool allow_insecure_remote = false;
  // Log level (trace, debug, info, warn, error) and format ("text" or "json" lines).
  std::string log_level = "info";
  std::string log_format = "text";
  // Tolerance on the absolute head height when a request gives none, um.
  double default_tolerance_um = 100.0;
  // Keep every measured frame in the database (content-addressed) so it can be re-analysed.
  bool archive_images = false;
  // The interim-check gate (server/device_gate.h) for every device, not only for those with
  // check settings.
  bool require_device_checks = false;
  // Where Capture takes frames from.
  CameraConfig camera;
  // IP:PORT to serve Prometheus metrics on (/metrics, plain HTTP; server/metrics.h); empty = off.
  std::string metrics_listen;

  // Empty when usable, otherwise a message naming the setting and what to fix.
  std::string Check() const;
  // The part of Check() about who may call: listen address, TLS and the policy file.
  std::string CheckAccess() const;
};

// Declares the flags (with their RIVETD_* environment variables) on `app`, bound to `config`.
void AddConfigOptions(CLI::App& app, ServerConfig& config);

}  // namespace rivet::server
