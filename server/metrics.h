#pragma once
// rivetd's Prometheus metrics (prometheus-cpp, Debian's 1.0.1), served on /metrics over HTTP
// (civetweb) when rivetd is started with --metrics-listen HOST:PORT; off by default. The list of
// metrics, their labels and units is in docs/service.md, "Metrics".
//
// Where each is observed: calls (count and latency per service, method and status code) in the
// call interceptor (server/interceptors.h), the one place every call passes, including those
// that never reach a service method; frames, analysis stages, pattern offsets and database
// writes by the services, from what the core and storage return (the core knows nothing of
// metrics: it reports its stage timings and offsets in its result); the admission queue is read
// from the AdmissionController at each scrape, so it is exact when scraped.
//
// Label cardinality is bounded: a device label takes the first kMaxDeviceLabels device ids seen
// (only calibrated devices are measured, so in practice every head of the line), later ones
// count under "other"; method labels likewise (gRPC dispatches only registered methods).
#include <grpcpp/support/status.h>

#include <chrono>
#include <memory>
#include <string>
#include <string_view>

#include "core/measurement.h"

namespace rivet::server {

class AdmissionController;

constexpr std::size_t kMaxDeviceLabels = 64;
constexpr std::size_t kMaxMethodLabels = 64;

// Empty when `address` may be given to --metrics-listen (empty: off; otherwise IPV4:PORT or
// [IPV6]:PORT with an IP address literal and a port of 1 to 65535), otherwise what to fix.
std::string CheckMetricsListen(const std::string& address);

// "OK", "INVALID_ARGUMENT", ...: the code's name as gRPC's documentation spells it.
const char* StatusCodeName(grpc::StatusCode code);

class ServerMetrics {
 public:
  ServerMetrics();
  ~ServerMetrics();
  ServerMetrics(const ServerMetrics&) = delete;
  ServerMetrics& operator=(const ServerMetrics&) = delete;

  // One finished call: `method` as gRPC names it ("/rivet.v1.MeasurementService/Measure").
  void ObserveCall(std::string_view method, grpc::StatusCode code, double seconds);
  // Decoding one frame (server side, before the core).
  void ObserveDecode(double seconds);
  // One frame the core measured: its stage times, its verdict, and the pattern offset of each
  // projector whose lattice was fitted.
  void ObserveMeasurement(const std::string& device_id, const core::MeasurementResult& result);
  // One write transaction that succeeded: "add_measurement", "add_calibration",
  // "activate_calibration".
  void ObserveDatabaseWrite(const char* operation, double seconds);
  // Runs `write` (a repository call) and observes its time when it returns.
  template <typename Write>
  auto TimedWrite(const char* operation, Write&& write) {
    const auto start = std::chrono::steady_clock::now();
    auto result = write();
    ObserveDatabaseWrite(operation,
                         std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    return result;
  }
  // Gauges of `admission` (in flight, queued, their limits), read at each scrape; it must
  // outlive the served endpoint.
  void WatchAdmission(const AdmissionController& admission);

  // Serves /metrics on `address` (as CheckMetricsListen accepts). Throws std::runtime_error
  // when it cannot listen there.
  void Serve(const std::string& address);

  // The text exposition format of everything registered (what /metrics answers).
  std::string Text() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rivet::server
