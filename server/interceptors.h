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
#include <grpcpp/support/server_interceptor.h>

#include <memory>
#include <vector>

namespace rivet::server {

class ServerMetrics;

// `metrics` must outlive the server the interceptors are installed on.
std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> MakeInterceptors(
    ServerMetrics& metrics);

}  // namespace rivet::server
