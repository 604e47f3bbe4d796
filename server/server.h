#pragma once
// The rivetd process minus its main: builds the gRPC server from a ServerConfig with every
// service, the standard health service and server reflection, and owns the storage it serves.
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <grpcpp/grpcpp.h>

#include "server/config.h"
#include "storage/repository.h"

namespace rivet::server {

class SystemService;
class MeasurementService;
class CalibrationService;
class StatisticsService;
class DeviceCheckService;
class Camera;
class AdmissionController;
class AccessControl;
class ServerMetrics;
class StreamGate;
class ThreadLoad;

class RivetServer {
 public:
  // Opens (and migrates) the database, binds the listen address and starts serving.
  // Throws std::runtime_error with a message when the configuration cannot be used.
  explicit RivetServer(const ServerConfig& config);
  ~RivetServer();

  // The port actually bound (useful with a listen address of host:0).
  int port() const { return port_; }
  // A channel to this server through the process, bypassing the network (for tests).
  std::shared_ptr<grpc::Channel> InProcessChannel();
  void Wait();
  // Marks the server NOT_SERVING, then stops taking calls, letting calls in flight finish
  // for up to `grace_ms`.
  void Shutdown(int grace_ms = 5000);
  // Re-reads the --policy file and puts it in force for the calls that arrive from now on
  // (rivetd does on SIGHUP). A file that cannot be read or parsed changes nothing: the previous
  // policy stays, and the error is logged. False when nothing was replaced.
  bool ReloadPolicy();

  // How often health is re-checked: SERVING only while the database can serve.
  static constexpr std::chrono::seconds kHealthCheckInterval{2};

 private:
  void UpdateHealth();
  void WatchHealth();
  // Sets health from the last database check and the threads in use (health_mutex_ held).
  void PublishHealthLocked();
  void ThreadLoadChanged();

  std::unique_ptr<ServerMetrics> metrics_;  // first: the services and interceptors report to it
  std::unique_ptr<storage::Repository> repository_;
  std::unique_ptr<Camera> camera_;
  std::unique_ptr<AdmissionController> admission_;
  std::unique_ptr<AccessControl> access_;
  std::string policy_path_;  // --policy, empty when none
  std::unique_ptr<SystemService> system_service_;
  std::unique_ptr<MeasurementService> measurement_service_;
  std::unique_ptr<CalibrationService> calibration_service_;
  std::unique_ptr<StatisticsService> statistics_service_;
  std::unique_ptr<DeviceCheckService> device_check_service_;
  std::unique_ptr<StreamGate> streams_;
  std::unique_ptr<ThreadLoad> thread_load_;

  std::mutex health_mutex_;
  std::condition_variable health_changed_;
  bool stopping_ = false;
  bool thread_load_changed_ = false;
  std::string database_problem_;  // from the last check, every kHealthCheckInterval
  std::string health_problem_;    // in force: the database's and the threads'
  std::thread health_thread_;

  std::unique_ptr<grpc::Server> server_;  // last: its calls use everything above
  int port_ = 0;
};

}  // namespace rivet::server
