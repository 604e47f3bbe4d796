#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/resource_quota.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "server/admission.h"
#include "server/auth/auth.h"
#include "server/calibration_service.h"
#include "server/cameras/camera.h"
#include "server/device_check_service.h"
#include "server/interceptors.h"
#include "server/measurement_service.h"
#include "server/metrics.h"
#include "server/statistics_service.h"
#include "server/stream_gate.h"
#include "server/system_service.h"

namespace rivet::server {
namespace {

// gRPC threads beyond the admitted and queued frames (see the quota below).
constexpr int kThreadsBesideFrames = 8;

// The methods served on gRPC's callback API, which hold no thread of the synchronous server:
// ExportMeasurements (server/stream_gate.h) and gRPC's default health service.
const std::set<std::string> kCallbackMethods = {"/rivet.v1.MeasurementService/ExportMeasurements",
                                                "/grpc.health.v1.Health/Check",
                                                "/grpc.health.v1.Health/Watch"};

void AddConnectionArguments(grpc::ServerBuilder& builder, const ConnectionOptions& options) {
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIME_MS, options.keepalive_time_ms);
  builder.AddChannelArgument(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, options.keepalive_timeout_ms);
  builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_IDLE_MS, options.max_idle_ms);
  builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_MS, options.max_age_ms);
  builder.AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_GRACE_MS, options.max_age_grace_ms);
}

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error("cannot read '" + path + "'");
  }
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// gRPC reports a key that does not parse, or does not belong to the certificate, only as a
// failure to bind ("address in use?"); say what is wrong with which file instead.
void CheckKeyPair(const ServerConfig& config, const std::string& cert_pem, const std::string& key_pem) {
  const auto read_pem = [](const std::string& pem, auto* read) {
    std::unique_ptr<BIO, decltype(&BIO_free)> bio(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())),
                                                  &BIO_free);
    return read(bio.get(), nullptr, nullptr, nullptr);
  };
  std::unique_ptr<X509, decltype(&X509_free)> cert(read_pem(cert_pem, &PEM_read_bio_X509), &X509_free);
  if (!cert) {
    throw std::runtime_error("--tls-cert '" + config.tls_cert_path + "' holds no PEM certificate");
  }
  std::unique_ptr<EVP_PKEY, decltype(&EVP_PKEY_free)> key(read_pem(key_pem, &PEM_read_bio_PrivateKey),
                                                          &EVP_PKEY_free);
  if (!key) {
    throw std::runtime_error("--tls-key '" + config.tls_key_path +
                             "' holds no PEM private key (or one protected by a passphrase)");
  }
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    throw std::runtime_error("--tls-key '" + config.tls_key_path +
                             "' is not the key of the certificate in '" + config.tls_cert_path + "'");
  }
}

std::shared_ptr<grpc::ServerCredentials> MakeCredentials(const ServerConfig& config) {
  if (config.tls_cert_path.empty()) {
    return grpc::InsecureServerCredentials();
  }
  grpc::SslServerCredentialsOptions options(config.tls_client_ca_path.empty()
                                                ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                                                : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  const std::string key_pem = ReadTextFile(config.tls_key_path);
  const std::string cert_pem = ReadTextFile(config.tls_cert_path);
  CheckKeyPair(config, cert_pem, key_pem);
  options.pem_key_cert_pairs.push_back({key_pem, cert_pem});
  if (!config.tls_client_ca_path.empty()) {
    options.pem_root_certs = ReadTextFile(config.tls_client_ca_path);
  }
  return grpc::SslServerCredentials(options);
}

std::unique_ptr<storage::Repository> OpenDatabase(const ServerConfig& config) {
  const std::string& database = config.database_path;
  if (storage::IsPostgresUri(database)) {
    // One connection per frame analysed at once, and two for the calls outside admission control
    // (listings, statistics, health), so that those never wait behind the frames.
    storage::RepositoryOptions options;
    options.max_connections = std::min(64, config.admission.Resolved().max_in_flight + 2);
    auto repository = storage::OpenPostgresRepository(database, options);
    spdlog::info("database postgresql={} connections={}", storage::RedactedPostgresUri(database),
                 options.max_connections);
    return repository;
  }
  const std::filesystem::path parent = std::filesystem::path(database).parent_path();
  if (!parent.empty()) {
    std::filesystem::create_directories(parent);
  }
  auto repository = storage::OpenSqliteRepository(database);
  spdlog::info("database path={}", database);
  return repository;
}

std::unique_ptr<AccessControl> MakeAccessControl(const ServerConfig& config) {
  AccessSettings settings;
  settings.tls = !config.tls_cert_path.empty();
  settings.client_certificates = !config.tls_client_ca_path.empty();
  settings.allow_insecure_remote = config.allow_insecure_remote;
  if (!config.policy_path.empty()) settings.policy = LoadPolicyFile(config.policy_path);
  if (settings.policy) {
    LogPolicy(config.policy_path, *settings.policy);
  } else if (settings.client_certificates) {
    spdlog::info(
        "access: no --policy; every client certificate of the CA may read and measure, none may "
        "calibrate (name the admins in a --policy file)");
  }
  if (!settings.tls && !IsLoopbackListenAddress(config.listen_address)) {
    spdlog::warn(
        "access: plaintext on {} with --allow-insecure-remote: everyone who reaches it has full access, "
        "including changing calibrations",
        config.listen_address);
  }
  return std::make_unique<AccessControl>(std::move(settings));
}

}  // namespace

RivetServer::RivetServer(const ServerConfig& config) {
  if (const std::string problem = config.Check(); !problem.empty()) {
    throw std::runtime_error(problem);
  }
  access_ = MakeAccessControl(config);
  policy_path_ = config.policy_path;
  repository_ = OpenDatabase(config);
  camera_ = MakeCamera(config.camera);
  admission_ = std::make_unique<AdmissionController>(config.admission);
  metrics_ = std::make_unique<ServerMetrics>();
  metrics_->WatchAdmission(*admission_);
  if (!config.metrics_listen.empty()) {
    metrics_->Serve(config.metrics_listen);
    if (!IsLoopbackListenAddress(config.metrics_listen)) {
      spdlog::warn(
          "metrics: /metrics on {} is plaintext and open to everyone who reaches it (device ids included)",
          config.metrics_listen);
    }
    spdlog::info("metrics address={} path=/metrics", config.metrics_listen);
  }
  system_service_ =
      std::make_unique<SystemService>(storage::RedactedPostgresUri(config.database_path), *access_);
  MeasurementServiceOptions measurement_options;
  measurement_options.default_tolerance_um = config.default_tolerance_um;
  measurement_options.archive_images = config.archive_images;
  measurement_options.require_device_checks = config.require_device_checks;
  streams_ = std::make_unique<StreamGate>(config.streams);
  measurement_service_ = std::make_unique<MeasurementService>(*repository_, *camera_, *access_, *admission_,
                                                              *streams_, measurement_options, *metrics_);
  calibration_service_ = std::make_unique<CalibrationService>(*repository_, *access_, *admission_, *metrics_);
  statistics_service_ = std::make_unique<StatisticsService>(*repository_, *access_);
  device_check_service_ =
      std::make_unique<DeviceCheckService>(*repository_, *access_, *admission_, config.require_device_checks);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  // gRPC sets SO_REUSEPORT by default, which lets a second rivetd bind the same port and take
  // half of the calls; an address in use must be an error instead.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.AddListeningPort(config.listen_address, MakeCredentials(config), &port_);
  builder.SetMaxReceiveMessageSize(config.max_message_mib * 1024 * 1024);
  builder.SetMaxSendMessageSize(config.max_message_mib * 1024 * 1024);
  AddConnectionArguments(builder, config.connections);
  // Threads for every call: the admitted and queued frames, and room beside them for reads,
  // health checks and the refusals of admission control, which must never wait for a frame.
  const AdmissionOptions& admission = admission_->options();
  const int max_threads = admission.max_in_flight + admission.max_queued + kThreadsBesideFrames;
  grpc::ResourceQuota quota("rivetd");
  quota.SetMaxThreads(max_threads);
  builder.SetResourceQuota(quota);
  thread_load_ = std::make_unique<ThreadLoad>(max_threads, config.max_reflection_streams, kCallbackMethods,
                                              [this] { ThreadLoadChanged(); });
  builder.experimental().SetInterceptorCreators(MakeInterceptors(*metrics_, *thread_load_));
  builder.RegisterService(system_service_.get());
  builder.RegisterService(measurement_service_.get());
  builder.RegisterService(calibration_service_.get());
  builder.RegisterService(statistics_service_.get());
  builder.RegisterService(device_check_service_.get());
  server_ = builder.BuildAndStart();
  if (!server_ || port_ == 0) {
    throw std::runtime_error("cannot listen on '" + config.listen_address +
                             "' (address in use or not local); choose another --listen");
  }
  UpdateHealth();
  health_thread_ = std::thread([this] { WatchHealth(); });
  spdlog::info("listening address={} port={} tls={} mtls={} camera={} archive_images={} threads={} queue={}",
               config.listen_address, port_, !config.tls_cert_path.empty(),
               !config.tls_client_ca_path.empty(), config.camera.kind, config.archive_images,
               admission.max_in_flight, admission.max_queued);
}

RivetServer::~RivetServer() {
  Shutdown(0);
  if (health_thread_.joinable()) health_thread_.join();
  server_.reset();  // its calls done before the services, the stream gate and the thread count go
}

void RivetServer::UpdateHealth() {
  const std::string problem = repository_->HealthProblem();
  const std::lock_guard lock(health_mutex_);
  database_problem_ = problem;
  PublishHealthLocked();
}

void RivetServer::PublishHealthLocked() {
  if (stopping_) return;
  std::string problem = database_problem_;
  if (thread_load_->exhausted()) {
    problem += std::string(problem.empty() ? "" : "; ") + "every one of the " +
               std::to_string(thread_load_->max_threads()) +
               " call threads is busy: the next call would be refused";
  }
  if (problem != health_problem_) {
    if (problem.empty()) {
      spdlog::info("health SERVING: the database serves and call threads are free again");
    } else {
      spdlog::error("health NOT_SERVING: {}", problem);
    }
  }
  health_problem_ = problem;
  server_->GetHealthCheckService()->SetServingStatus(problem.empty());
}

void RivetServer::ThreadLoadChanged() {
  {
    const std::lock_guard lock(health_mutex_);
    thread_load_changed_ = true;
  }
  health_changed_.notify_all();
}

void RivetServer::WatchHealth() {
  std::unique_lock lock(health_mutex_);
  auto next_check = std::chrono::steady_clock::now() + kHealthCheckInterval;
  while (!stopping_) {
    health_changed_.wait_until(lock, next_check, [this] { return stopping_ || thread_load_changed_; });
    if (stopping_) break;
    if (thread_load_changed_) {  // published now, without waiting for the database's check
      thread_load_changed_ = false;
      PublishHealthLocked();
    }
    if (std::chrono::steady_clock::now() < next_check) continue;
    lock.unlock();
    UpdateHealth();
    lock.lock();
    next_check = std::chrono::steady_clock::now() + kHealthCheckInterval;
  }
}

std::shared_ptr<grpc::Channel> RivetServer::InProcessChannel() { return server_->InProcessChannel({}); }

void RivetServer::Wait() { server_->Wait(); }

bool RivetServer::ReloadPolicy() {
  if (policy_path_.empty()) {
    spdlog::warn("access: policy reload asked, but this rivetd runs without --policy; nothing changed");
    return false;
  }
  try {
    Policy policy = LoadPolicyFile(policy_path_);
    LogPolicy(policy_path_, policy);
    access_->ReplacePolicy(std::move(policy));
    spdlog::info("access: policy reloaded from {}; in force for the calls from now on", policy_path_);
    return true;
  } catch (const std::exception& error) {
    spdlog::error("access: policy not reloaded, the previous one stays in force: {}", error.what());
    return false;
  }
}

void RivetServer::Shutdown(int grace_ms) {
  if (!server_) {
    return;
  }
  {
    const std::lock_guard lock(health_mutex_);
    stopping_ = true;
  }
  health_changed_.notify_all();
  server_->GetHealthCheckService()->SetServingStatus(false);
  server_->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(grace_ms));
}

}  // namespace rivet::server
