#include "server/interceptors.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <string>

#include "core/util/error.h"
#include "server/logging.h"
#include "server/metrics.h"
#include "server/request_id.h"

namespace rivet::server {
namespace {

using Hook = grpc::experimental::InterceptionHookPoints;

class CallInterceptor final : public grpc::experimental::Interceptor {
 public:
  CallInterceptor(const char* method, ServerMetrics& metrics)
      : method_(method != nullptr ? method : "?"),
        metrics_(metrics),
        start_(std::chrono::steady_clock::now()) {}

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(Hook::POST_RECV_INITIAL_METADATA)) {
      ResolveRequestId(*methods->GetRecvInitialMetadata());
    }
    if (request_id_.empty()) request_id_ = NewUuid();  // no initial metadata came (never seen)
    if (methods->QueryInterceptionHookPoint(Hook::PRE_SEND_INITIAL_METADATA)) {
      methods->GetSendInitialMetadata()->emplace(kRequestIdMetadataKey, request_id_);
    }
    if (methods->QueryInterceptionHookPoint(Hook::PRE_SEND_STATUS)) {
      methods->ModifySendStatus(FinalStatus(methods->GetSendStatus()));
      methods->GetSendTrailingMetadata()->emplace(kRequestIdMetadataKey, request_id_);
    }
    methods->Proceed();
  }

 private:
  // The caller's id when usable, else a new one; left as the only x-request-id of the client
  // metadata (the strings it points at are this interceptor's, which lives as long as the call).
  void ResolveRequestId(std::multimap<grpc::string_ref, grpc::string_ref>& metadata) {
    const auto [first, last] = metadata.equal_range(kRequestIdMetadataKey);
    const bool given = first != last;
    std::string sent, problem = "none was sent";
    if (given) {
      sent.assign(first->second.data(), first->second.size());
      problem = std::next(first) != last ? "it was sent more than once" : RequestIdProblem(sent);
    }
    request_id_ = problem.empty() ? sent : NewUuid();
    metadata.erase(first, last);
    metadata.emplace(grpc::string_ref(kRequestIdMetadataKey), grpc::string_ref(request_id_));
    if (!problem.empty() && given) {
      const ScopedRequestId scope(request_id_);
      spdlog::info("rpc={} x-request-id {} replaced by a new one: {}", method_, core::Quoted(sent), problem);
    }
  }

  grpc::Status FinalStatus(const grpc::Status& sent) {
    const ScopedRequestId scope(request_id_);
    grpc::StatusCode code = sent.error_code();
    std::string message = sent.error_message();
    if (code == grpc::StatusCode::INTERNAL && message.empty()) {
      code = grpc::StatusCode::INVALID_ARGUMENT;
      message = "the request to " + method_ +
                " is not a valid protobuf message of its request type; build it with the rivet.v1 protos";
      spdlog::info("rpc={} code={} rejected={}", method_, static_cast<int>(code), message);
    }
    metrics_.ObserveCall(method_, code,
                         std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
    if (code == grpc::StatusCode::OK) return sent;
    return {code, message + " (request id " + request_id_ + ")", sent.error_details()};
  }

  const std::string method_;
  ServerMetrics& metrics_;
  const std::chrono::steady_clock::time_point start_;
  std::string request_id_;
};

class CallInterceptorFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit CallInterceptorFactory(ServerMetrics& metrics) : metrics_(metrics) {}

  grpc::experimental::Interceptor* CreateServerInterceptor(grpc::experimental::ServerRpcInfo* info) override {
    return new CallInterceptor(info->method(), metrics_);
  }

 private:
  ServerMetrics& metrics_;
};

}  // namespace

std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> MakeInterceptors(
    ServerMetrics& metrics) {
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> factories;
  factories.push_back(std::make_unique<CallInterceptorFactory>(metrics));
  return factories;
}

}  // namespace rivet::server
