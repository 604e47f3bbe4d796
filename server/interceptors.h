#pragma once
// The server interceptor: what must hold for every call, including the ones that never reach a
// service method (malformed requests, the health and reflection services). For each call:
//
// - its request id (server/request_id.h): the caller's `x-request-id` when usable, else a new
//   one; left as the one `x-request-id` of the call's client metadata, where GuardedCall reads
//   it for the log lines of the call (server/logging.h), and sent back as `x-request-id` initial
//   and trailing metadata; an error's message ends with "(request id ID)".
// - a request whose bytes are not a protobuf message of the method's request type never reaches
//   the method: gRPC answers it with INTERNAL and an empty message, as if the server were broken.
//   Exactly that answer (INTERNAL with no message, which no service method gives: GuardedCall
//   always says what failed) becomes INVALID_ARGUMENT naming the method.
// - its outcome and latency, in `metrics` (server/metrics.h), with the final status code.
// - the synchronous server's threads it holds (ThreadLoad below), and gRPC's own refusal when
//   there are none left ("Server Threadpool Exhausted", no hint) made one of ours: what happened,
//   and `retry-after-ms`.
#include <grpcpp/support/server_interceptor.h>

#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

namespace rivet::server {

class ServerMetrics;

// The threads of gRPC's synchronous server in use: each call of a synchronous method holds one
// from its start to its end (the callback-API methods, `callback_methods`, hold none). gRPC
// refuses a call when it cannot start a thread to keep polling; that is when the threads in use
// reach the quota less one. `on_change` is called (outside any lock of this class) each time
// that state is entered or left, so that health follows it.
//
// gRPC's server reflection stream is synchronous and holds its thread while its client sends
// nothing: at most `max_reflection_streams` are served at once, a stream beyond them is cancelled
// at its start (the client sees CANCELLED; reflection's handler is gRPC's, so no status of ours
// can be sent), so that no caller can take the threads of Measure and Capture that way.
class ThreadLoad {
 public:
  ThreadLoad(int max_threads, int max_reflection_streams, std::set<std::string> callback_methods,
             std::function<void()> on_change);

  bool HoldsThread(const std::string& method) const { return callback_methods_.count(method) == 0; }
  void Enter();
  void Leave(std::chrono::steady_clock::duration held);
  // A reflection stream may start (and is counted until LeaveReflection), or not.
  bool TryEnterReflection();
  void LeaveReflection();
  // No thread left for another synchronous call.
  bool exhausted() const;
  int in_use() const;
  int max_threads() const { return max_threads_; }
  // The time the calls now holding threads should take to end, from the recent mean, ms.
  int RetryAfterMs() const;

 private:
  const int max_threads_;
  const int max_reflection_streams_;
  const std::set<std::string> callback_methods_;
  const std::function<void()> on_change_;
  mutable std::mutex mutex_;
  int in_use_ = 0;
  int reflection_streams_ = 0;
  double mean_call_ms_ = 10.0;  // exponentially weighted, seeded with a typical read
};

// `metrics` and `load` must outlive the server the interceptors are installed on.
std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> MakeInterceptors(
    ServerMetrics& metrics, ThreadLoad& load);

}  // namespace rivet::server
