#pragma once
// RivetClient: the one place that owns the channel and the stubs of a rivetd server, so that
// rivetctl and other C++ programs call the service the same way (address, TLS, deadline).
#include <chrono>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "grpc/health/v1/health.grpc.pb.h"
#include "rivet/v1/calibration.grpc.pb.h"
#include "rivet/v1/device_check.grpc.pb.h"
#include "rivet/v1/measurement_service.grpc.pb.h"
#include "rivet/v1/statistics.grpc.pb.h"
#include "rivet/v1/system.grpc.pb.h"

namespace rivet::client {

struct ClientOptions {
  // host:port of the server.
  std::string address = "127.0.0.1:50051";
  // TLS: CA bundle (PEM) to verify the server with; empty = plaintext unless `tls` is set.
  std::string tls_ca_path;
  // Mutual TLS: this client's certificate chain and key (PEM).
  std::string tls_cert_path;
  std::string tls_key_path;
  // Use TLS with the system's CA store when no CA bundle is given.
  bool tls = false;
  // Deadline of each call, in seconds.
  double timeout_s = 30.0;
  std::string Check() const;
};

// Whether the client speaks TLS: --tls, a CA or a client certificate given.
bool UsesTls(const ClientOptions& options);

class RivetClient {
 public:
  explicit RivetClient(const ClientOptions& options);

  // SERVING / NOT_SERVING / ..., or a non-OK status when the server cannot be reached.
  grpc::Status Health(grpc::health::v1::HealthCheckResponse* response);
  grpc::Status GetServerInfo(rivet::v1::ServerInfo* response);

  // The stubs, for every other call: make its context with NewContext() so that it carries
  // the configured deadline.
  rivet::v1::MeasurementService::Stub& measurements() { return *measurements_; }
  rivet::v1::CalibrationService::Stub& calibrations() { return *calibrations_; }
  rivet::v1::StatisticsService::Stub& statistics() { return *statistics_; }
  rivet::v1::DeviceCheckService::Stub& device_checks() { return *device_checks_; }
  rivet::v1::SystemService::Stub& system() { return *system_; }
  std::unique_ptr<grpc::ClientContext> NewContext() const;
  // A call that is known to take long (a calibration: seconds of CPU on the server, a minute on
  // a loaded one): the configured deadline, but at least `min_timeout_s`.
  std::unique_ptr<grpc::ClientContext> NewContext(double min_timeout_s) const;
  // Deadline of a long streaming call (an export), which the per-call timeout would cut short.
  std::unique_ptr<grpc::ClientContext> NewStreamingContext() const;
  const ClientOptions& options() const { return options_; }

 private:
  void SetDeadline(grpc::ClientContext& context) const;

  ClientOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<grpc::health::v1::Health::Stub> health_;
  std::unique_ptr<rivet::v1::SystemService::Stub> system_;
  std::unique_ptr<rivet::v1::MeasurementService::Stub> measurements_;
  std::unique_ptr<rivet::v1::CalibrationService::Stub> calibrations_;
  std::unique_ptr<rivet::v1::StatisticsService::Stub> statistics_;
  std::unique_ptr<rivet::v1::DeviceCheckService::Stub> device_checks_;
};

// Polls the health service at options.address until it answers SERVING or `limit` passes
// (a server that is starting). Each try has a deadline of options.timeout_s.
bool WaitUntilServing(const ClientOptions& options, std::chrono::milliseconds limit);

}  // namespace rivet::client
