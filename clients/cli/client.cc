#include "clients/cli/client.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace rivet::client {
namespace {

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw std::runtime_error("cannot read '" + path + "'");
  }
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::shared_ptr<grpc::ChannelCredentials> MakeCredentials(const ClientOptions& options) {
  if (!UsesTls(options)) {
    return grpc::InsecureChannelCredentials();
  }
  grpc::SslCredentialsOptions ssl;
  if (!options.tls_ca_path.empty()) {
    ssl.pem_root_certs = ReadTextFile(options.tls_ca_path);
  }
  if (!options.tls_cert_path.empty()) {
    ssl.pem_cert_chain = ReadTextFile(options.tls_cert_path);
    ssl.pem_private_key = ReadTextFile(options.tls_key_path);
  }
  return grpc::SslCredentials(ssl);
}

}  // namespace

bool UsesTls(const ClientOptions& options) {
  return options.tls || !options.tls_ca_path.empty() || !options.tls_cert_path.empty();
}

std::string ClientOptions::Check() const {
  if (address.empty()) {
    return "--address must be host:port of a rivetd server";
  }
  if (timeout_s <= 0.0) {
    return "--timeout must be a positive number of seconds";
  }
  if (tls_cert_path.empty() != tls_key_path.empty()) {
    return "--tls-cert and --tls-key must be given together";
  }
  for (const std::string* path : {&tls_ca_path, &tls_cert_path, &tls_key_path}) {
    std::error_code error;
    if (!path->empty() && !std::filesystem::is_regular_file(*path, error)) {
      return "TLS file '" + *path + "' does not exist";
    }
  }
  return {};
}

RivetClient::RivetClient(const ClientOptions& options) : options_(options) {
  if (const std::string problem = options.Check(); !problem.empty()) {
    throw std::invalid_argument(problem);
  }
  grpc::ChannelArguments arguments;
  arguments.SetMaxReceiveMessageSize(256 * 1024 * 1024);
  arguments.SetMaxSendMessageSize(256 * 1024 * 1024);
  channel_ = grpc::CreateCustomChannel(options.address, MakeCredentials(options), arguments);
  health_ = grpc::health::v1::Health::NewStub(channel_);
  system_ = rivet::v1::SystemService::NewStub(channel_);
  measurements_ = rivet::v1::MeasurementService::NewStub(channel_);
  calibrations_ = rivet::v1::CalibrationService::NewStub(channel_);
  statistics_ = rivet::v1::StatisticsService::NewStub(channel_);
  device_checks_ = rivet::v1::DeviceCheckService::NewStub(channel_);
}

std::unique_ptr<grpc::ClientContext> RivetClient::NewContext() const { return NewContext(0.0); }

std::unique_ptr<grpc::ClientContext> RivetClient::NewContext(double min_timeout_s) const {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(std::chrono::system_clock::now() +
                        std::chrono::microseconds(
                            static_cast<std::int64_t>(std::max(options_.timeout_s, min_timeout_s) * 1e6)));
  return context;
}

std::unique_ptr<grpc::ClientContext> RivetClient::NewStreamingContext() const {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(std::chrono::system_clock::now() + std::chrono::hours(1));
  return context;
}

void RivetClient::SetDeadline(grpc::ClientContext& context) const {
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::microseconds(static_cast<std::int64_t>(options_.timeout_s * 1e6)));
}

grpc::Status RivetClient::Health(grpc::health::v1::HealthCheckResponse* response) {
  grpc::ClientContext context;
  SetDeadline(context);
  return health_->Check(&context, grpc::health::v1::HealthCheckRequest(), response);
}

grpc::Status RivetClient::GetServerInfo(rivet::v1::ServerInfo* response) {
  grpc::ClientContext context;
  SetDeadline(context);
  return system_->GetServerInfo(&context, rivet::v1::GetServerInfoRequest(), response);
}

bool WaitUntilServing(const ClientOptions& options, std::chrono::milliseconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    // A fresh channel each try: a channel that saw "connection refused" backs off for seconds.
    RivetClient client(options);
    grpc::health::v1::HealthCheckResponse response;
    if (client.Health(&response).ok() &&
        response.status() == grpc::health::v1::HealthCheckResponse::SERVING) {
      return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

}  // namespace rivet::client
