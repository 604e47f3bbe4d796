#include "server/interceptors.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <string_view>

#include "core/util/error.h"
#include "server/logging.h"
#include "server/metrics.h"
#include "server/request_id.h"

namespace rivet::server {
namespace {

using Hook = grpc::experimental::InterceptionHookPoints;
using Clock = std::chrono::steady_clock;

// gRPC's message when its synchronous server has no thread for a call (src/cpp/server/server_cc.cc).
constexpr std::string_view kThreadpoolExhausted = "Server Threadpool Exhausted";
// gRPC's reflection stream (grpcpp/ext/proto_server_reflection_plugin.h), bounded by ThreadLoad.
constexpr std::string_view kReflectionMethod =
    "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo";
// Weight of the latest call in the mean call time.
constexpr double kCallTimeWeight = 0.1;

class CallInterceptor final : public grpc::experimental::Interceptor {
 public:
  CallInterceptor(const char* method, grpc::ServerContextBase* context, ServerMetrics& metrics,
                  ThreadLoad& load)
      : method_(method != nullptr ? method : "?"),
        context_(context),
        metrics_(metrics),
        load_(load),
        holds_thread_(load.HoldsThread(method_)),
        reflection_(method_ == kReflectionMethod),
        reflection_admitted_(reflection_ && load.TryEnterReflection()),
        start_(std::chrono::steady_clock::now()) {
    if (holds_thread_) load_.Enter();
  }
  ~CallInterceptor() override {
    if (holds_thread_) load_.Leave(Clock::now() - start_);
    if (reflection_admitted_) load_.LeaveReflection();
  }
  CallInterceptor(const CallInterceptor&) = delete;
  CallInterceptor& operator=(const CallInterceptor&) = delete;

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(Hook::POST_RECV_INITIAL_METADATA)) {
      ResolveRequestId(*methods->GetRecvInitialMetadata());
      if (reflection_ && !reflection_admitted_) CancelReflection();
    }
    if (request_id_.empty()) request_id_ = NewUuid();  // no initial metadata came (never seen)
    if (methods->QueryInterceptionHookPoint(Hook::PRE_SEND_INITIAL_METADATA)) {
      methods->GetSendInitialMetadata()->emplace(kRequestIdMetadataKey, request_id_);
    }
    if (methods->QueryInterceptionHookPoint(Hook::PRE_SEND_STATUS)) {
      methods->ModifySendStatus(FinalStatus(methods->GetSendStatus(), *methods->GetSendTrailingMetadata()));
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
      spdlog::info("rpc={} x-request-id {} replaced by a new one: {}", method_, LogQuoted(sent), problem);
    }
  }

  // A reflection stream past ThreadLoad's bound: cancelled before its handler waits for a request.
  void CancelReflection() {
    const ScopedRequestId scope(request_id_);
    spdlog::warn(
        "rpc={} cancelled at its start: as many reflection streams are open as are served at once "
        "(--max-reflection-streams); each holds a call thread while its client sends nothing",
        method_);
    if (context_ != nullptr) context_->TryCancel();
  }

  grpc::Status FinalStatus(const grpc::Status& sent, std::multimap<std::string, std::string>& trailers) {
    const ScopedRequestId scope(request_id_);
    grpc::StatusCode code = sent.error_code();
    std::string message = sent.error_message();
    if (code == grpc::StatusCode::RESOURCE_EXHAUSTED && message == kThreadpoolExhausted) {
      const int retry_after_ms = load_.RetryAfterMs();
      message = method_ + " refused: every one of the server's " + std::to_string(load_.max_threads()) +
                " call threads is busy; nothing was done; retry after about " +
                std::to_string(retry_after_ms) + " ms";
      trailers.emplace("retry-after-ms", std::to_string(retry_after_ms));
      spdlog::warn("rpc={} code={} rejected={}", method_, static_cast<int>(code), LogQuoted(message, 2048));
    } else if (code == grpc::StatusCode::INTERNAL && message.empty()) {
      code = grpc::StatusCode::INVALID_ARGUMENT;
      message = "the request to " + method_ +
                " is not a valid protobuf message of its request type; build it with the rivet.v1 protos";
      spdlog::info("rpc={} code={} rejected={}", method_, static_cast<int>(code), LogQuoted(message, 2048));
    }
    metrics_.ObserveCall(method_, code,
                         std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
    if (code == grpc::StatusCode::OK) return sent;
    return {code, message + " (request id " + request_id_ + ")", sent.error_details()};
  }

  const std::string method_;
  grpc::ServerContextBase* const context_;
  ServerMetrics& metrics_;
  ThreadLoad& load_;
  const bool holds_thread_;
  const bool reflection_;
  const bool reflection_admitted_;
  const std::chrono::steady_clock::time_point start_;
  std::string request_id_;
};

class CallInterceptorFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  CallInterceptorFactory(ServerMetrics& metrics, ThreadLoad& load) : metrics_(metrics), load_(load) {}

  grpc::experimental::Interceptor* CreateServerInterceptor(grpc::experimental::ServerRpcInfo* info) override {
    return new CallInterceptor(info->method(), info->server_context(), metrics_, load_);
  }

 private:
  ServerMetrics& metrics_;
  ThreadLoad& load_;
};

}  // namespace

ThreadLoad::ThreadLoad(int max_threads, int max_reflection_streams, std::set<std::string> callback_methods,
                       std::function<void()> on_change)
    : max_threads_(max_threads),
      max_reflection_streams_(max_reflection_streams),
      callback_methods_(std::move(callback_methods)),
      on_change_(std::move(on_change)) {}

void ThreadLoad::Enter() {
  bool changed = false;
  {
    const std::lock_guard lock(mutex_);
    ++in_use_;
    changed = in_use_ == max_threads_ - 1;
  }
  if (changed && on_change_) on_change_();
}

void ThreadLoad::Leave(Clock::duration held) {
  bool changed = false;
  {
    const std::lock_guard lock(mutex_);
    changed = in_use_ == max_threads_ - 1;
    --in_use_;
    mean_call_ms_ +=
        kCallTimeWeight * (std::chrono::duration<double, std::milli>(held).count() - mean_call_ms_);
  }
  if (changed && on_change_) on_change_();
}

bool ThreadLoad::TryEnterReflection() {
  const std::lock_guard lock(mutex_);
  if (reflection_streams_ >= max_reflection_streams_) return false;
  ++reflection_streams_;
  return true;
}

void ThreadLoad::LeaveReflection() {
  const std::lock_guard lock(mutex_);
  --reflection_streams_;
}

bool ThreadLoad::exhausted() const {
  const std::lock_guard lock(mutex_);
  return in_use_ >= max_threads_ - 1;
}

int ThreadLoad::in_use() const {
  const std::lock_guard lock(mutex_);
  return in_use_;
}

int ThreadLoad::RetryAfterMs() const {
  const std::lock_guard lock(mutex_);
  return std::max(1, static_cast<int>(mean_call_ms_));
}

std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> MakeInterceptors(
    ServerMetrics& metrics, ThreadLoad& load) {
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> factories;
  factories.push_back(std::make_unique<CallInterceptorFactory>(metrics, load));
  return factories;
}

}  // namespace rivet::server
