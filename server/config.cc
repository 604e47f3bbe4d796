#include "server/config.h"

#include <CLI/CLI.hpp>

#include <cctype>
#include <filesystem>
#include <string>
#include <type_traits>

#include "core/pipeline.h"
#include "server/auth/auth.h"
#include "server/metrics.h"

namespace rivet::server {
namespace {

bool ReadableFile(const std::string& path) {
  std::error_code error;
  return std::filesystem::is_regular_file(path, error);
}

// A setting's flag and its environment variable: RIVETD_ and the flag's name in capitals
// (--queue-wait-ms: RIVETD_QUEUE_WAIT_MS), the one naming rule of every setting.
template <typename T>
CLI::Option* AddFlag(CLI::App& app, const std::string& flag, T& value, const std::string& help) {
  std::string env = "RIVETD_" + flag.substr(2);
  for (char& c : env) c = c == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if constexpr (std::is_same_v<T, bool>) {
    return app.add_flag(flag, value, help)->envname(env);
  } else {
    return app.add_option(flag, value, help)->envname(env);
  }
}

// --camera genicam's settings (server/cameras/genicam_options.h says what each does).
void AddGenicamOptions(CLI::App& app, GenicamOptions& genicam) {
  AddFlag(app, "--camera-id", genicam.camera_id,
          "genicam camera: an Aravis device id, a serial number or an IP address (Fake_1: Aravis's fake)");
  AddFlag(app, "--camera-pixel-format", genicam.pixel_format,
          "genicam camera: BayerRG8, BayerRG12, BayerRG12p, BayerRG16, RGB8 or RGB16");
  AddFlag(app, "--camera-width", genicam.width_px, "genicam camera: frame width, px (0: the whole sensor)");
  AddFlag(app, "--camera-height", genicam.height_px,
          "genicam camera: frame height, px (0: the whole sensor)");
  AddFlag(app, "--camera-exposure-us", genicam.exposure_us,
          "genicam camera: exposure time, us (unset: the camera's)");
  AddFlag(app, "--camera-gain", genicam.gain,
          "genicam camera: gain, dB (steps on cameras with only GainRaw; unset: the camera's)");
  AddFlag(app, "--camera-trigger", genicam.trigger,
          "genicam camera: software (one trigger per Capture) or free-run (the next frame)");
  AddFlag(app, "--camera-timeout-ms", genicam.frame_timeout_ms,
          "genicam camera: longest wait for a frame, ms");
  AddFlag(app, "--camera-packet-size", genicam.packet_size_bytes,
          "genicam camera, GigE Vision: stream packet size, bytes (0: the camera's)");
  AddFlag(app, "--camera-retries", genicam.max_retries,
          "genicam camera: incomplete frames retried per Capture before it fails");
}

}  // namespace

std::string ConnectionOptions::Check() const {
  for (const auto& [value, flag] : {std::pair{keepalive_time_ms, "--keepalive-ms"},
                                    {keepalive_timeout_ms, "--keepalive-timeout-ms"},
                                    {max_idle_ms, "--max-connection-idle-ms"},
                                    {max_age_ms, "--max-connection-age-ms"},
                                    {max_age_grace_ms, "--max-connection-age-grace-ms"}}) {
    if (value < 1000 || value > 604800000) {
      return std::string(flag) + " " + std::to_string(value) +
             " must be between 1000 (1 s) and 604800000 (7 days)";
    }
  }
  return {};
}

std::string ServerConfig::Check() const {
  if (listen_address.empty() || listen_address.find(':') == std::string::npos) {
    return "--listen '" + listen_address + "' must be host:port, e.g. 127.0.0.1:50051";
  }
  if (database_path.empty()) {
    return "--database must name a SQLite file, e.g. var/rivet.db, or a PostgreSQL URI, e.g. "
           "postgresql://rivet@db.plant.example/rivet";
  }
  for (const std::string& problem : {admission.Check(), streams.Check(), connections.Check()}) {
    if (!problem.empty()) return problem;
  }
  if (max_reflection_streams < 0 || max_reflection_streams > 64) {
    return "--max-reflection-streams " + std::to_string(max_reflection_streams) + " must be between 0 and 64";
  }
  if (max_message_mib < 1 || max_message_mib > 1024) {
    return "--max-message-mib " + std::to_string(max_message_mib) + " must be between 1 and 1024";
  }
  if (tls_cert_path.empty() != tls_key_path.empty()) {
    return "--tls-cert and --tls-key must be given together";
  }
  for (const std::string* path : {&tls_cert_path, &tls_key_path, &tls_client_ca_path}) {
    if (!path->empty() && !ReadableFile(*path)) {
      return "TLS file '" + *path + "' does not exist or is not a regular file";
    }
  }
  if (!tls_client_ca_path.empty() && tls_cert_path.empty()) {
    return "--tls-client-ca (mutual TLS) needs --tls-cert and --tls-key";
  }
  if (std::string problem = CheckAccess(); !problem.empty()) {
    return problem;
  }
  if (log_format != "text" && log_format != "json") {
    return "--log-format '" + log_format + "' must be text or json";
  }
  // The core's own rule for a tolerance, so that the default is one every Measure accepts.
  core::MeasureOptions measure_options;
  measure_options.tolerance_um = default_tolerance_um;
  if (const std::string problem = measure_options.Check(); !problem.empty()) {
    return "--default-tolerance-um " + std::to_string(default_tolerance_um) + ": " + problem;
  }
  if (std::string problem = camera.Check(); !problem.empty()) {
    return problem;
  }
  if (std::string problem = CheckMetricsListen(metrics_listen); !problem.empty()) {
    return problem;
  }
  return {};
}

std::string ServerConfig::CheckAccess() const {
  if (!IsLoopbackListenAddress(listen_address) && tls_cert_path.empty() && !allow_insecure_remote) {
    return "--listen '" + listen_address +
           "' is not a loopback address and TLS is off: anyone who reaches it could change every head's "
           "calibration. Serve TLS (--tls-cert, --tls-key, and --tls-client-ca with a --policy naming the "
           "admins), listen on 127.0.0.1, or, on a network you trust, add --allow-insecure-remote";
  }
  if (policy_path.empty()) {
    return {};
  }
  if (tls_client_ca_path.empty()) {
    return "--policy needs mutual TLS: it names client certificates, so give --tls-cert, --tls-key and "
           "--tls-client-ca too";
  }
  try {
    LoadPolicyFile(policy_path);
  } catch (const std::exception& error) {
    return error.what();
  }
  return {};
}

void AddConfigOptions(CLI::App& app, ServerConfig& config) {
  AddFlag(app, "--listen", config.listen_address, "host:port to listen on")->capture_default_str();
  AddFlag(app, "--database", config.database_path,
          "SQLite database file, or a PostgreSQL URI (postgresql://user@host/database, libpq syntax)")
      ->capture_default_str();
  AddFlag(app, "--threads", config.admission.max_in_flight,
          "frames analysed at once (Measure, Capture, Calibrate, GetOverlay), 0 = one per core")
      ->capture_default_str();
  AddFlag(app, "--queue", config.admission.max_queued,
          "calls waiting beyond --threads before RESOURCE_EXHAUSTED, -1 = twice --threads")
      ->capture_default_str();
  AddFlag(app, "--queue-wait-ms", config.admission.max_queue_wait_ms,
          "longest wait in the queue before RESOURCE_EXHAUSTED, ms")
      ->capture_default_str();
  AddFlag(app, "--max-wait-service-times", config.admission.max_wait_service_times,
          "longest an admitted call may wait for a slot, in recent mean service times; a call that would "
          "wait longer is refused at once (0 = only --queue-wait-ms)")
      ->capture_default_str();
  AddFlag(app, "--max-streams-per-caller", config.streams.max_streams_per_caller,
          "ExportMeasurements streams one caller may hold open at once")
      ->capture_default_str();
  AddFlag(app, "--max-streams", config.streams.max_streams_total,
          "ExportMeasurements streams open at once, in all")
      ->capture_default_str();
  AddFlag(app, "--stream-write-wait-ms", config.streams.max_write_wait_ms,
          "longest a streamed record may wait for its client to read it before the stream is cancelled, ms")
      ->capture_default_str();
  AddFlag(app, "--max-stream-ms", config.streams.max_stream_ms, "longest one stream may last, ms")
      ->capture_default_str();
  AddFlag(app, "--max-reflection-streams", config.max_reflection_streams,
          "server reflection streams served at once (each holds a call thread while open)")
      ->capture_default_str();
  AddFlag(app, "--keepalive-ms", config.connections.keepalive_time_ms,
          "ping a connection silent this long, ms")
      ->capture_default_str();
  AddFlag(app, "--keepalive-timeout-ms", config.connections.keepalive_timeout_ms,
          "close a connection whose ping is unanswered this long, ms")
      ->capture_default_str();
  AddFlag(app, "--max-connection-idle-ms", config.connections.max_idle_ms,
          "close a connection without calls this long, ms")
      ->capture_default_str();
  AddFlag(app, "--max-connection-age-ms", config.connections.max_age_ms,
          "ask a connection this old to go (GOAWAY), ms")
      ->capture_default_str();
  AddFlag(app, "--max-connection-age-grace-ms", config.connections.max_age_grace_ms,
          "then cut its remaining calls after this long, ms")
      ->capture_default_str();
  AddFlag(app, "--max-message-mib", config.max_message_mib, "largest message in MiB")->capture_default_str();
  AddFlag(app, "--tls-cert", config.tls_cert_path, "server certificate chain (PEM)");
  AddFlag(app, "--tls-key", config.tls_key_path, "server private key (PEM)");
  AddFlag(app, "--tls-client-ca", config.tls_client_ca_path,
          "CA bundle for client certificates (mutual TLS)");
  AddFlag(app, "--policy", config.policy_path,
          "access policy (JSON): the role of each client certificate; needs --tls-client-ca");
  AddFlag(app, "--allow-insecure-remote", config.allow_insecure_remote,
          "DANGEROUS: serve plaintext beyond loopback, everyone reaching the port with full access");
  AddFlag(app, "--log-level", config.log_level, "trace, debug, info, warn or error")->capture_default_str();
  AddFlag(app, "--log-format", config.log_format, "text or json")->capture_default_str();
  AddFlag(app, "--default-tolerance-um", config.default_tolerance_um,
          "tolerance on the head height when a request gives none, um")
      ->capture_default_str();
  AddFlag(app, "--archive-images", config.archive_images, "keep measured frames for re-analysis");
  AddFlag(app, "--require-device-checks", config.require_device_checks,
          "refuse Measure and Capture for every device without a passed, current interim check "
          "(without it, only devices with check settings are gated)");
  AddFlag(app, "--camera", config.camera.kind, "Capture's camera: none, simulated, directory or genicam")
      ->capture_default_str();
  AddFlag(app, "--camera-scene", config.camera.scene, "simulated camera: a preset name or a scene JSON file")
      ->capture_default_str();
  AddFlag(app, "--spool-dir", config.camera.spool_dir, "directory camera: the folder frames arrive in");
  AddGenicamOptions(app, config.camera.genicam);
  AddFlag(app, "--metrics-listen", config.metrics_listen,
          "IP:PORT to serve Prometheus metrics on (/metrics, plain HTTP), e.g. 127.0.0.1:9464; off if empty");
}

}  // namespace rivet::server
