#pragma once
// Request ids: every call to rivetd has one, so that one call's log lines, its error message and
// what the caller saw can be matched. The caller may give it in the `x-request-id` metadata (a
// tracing id of the MES, a load balancer's); otherwise rivetd makes one (a random UUID). The
// call interceptor (server/interceptors.h) decides it before anything else runs, and sends it
// back as `x-request-id` initial and trailing metadata.
//
// A caller's id that is not usable (empty, longer than kMaxRequestIdBytes, or holding a space or
// a character outside printable ASCII) is replaced by a generated one, not refused: a tracing
// header must never fail a measurement. The replacement is logged with the id sent, quoted.
//
// Not the idempotency key: that is MeasurementContext.request_id, part of the measurement.
#include <grpcpp/grpcpp.h>

#include <cstddef>
#include <string>
#include <string_view>

namespace rivet::server {

inline constexpr char kRequestIdMetadataKey[] = "x-request-id";
constexpr std::size_t kMaxRequestIdBytes = 128;

// Empty when `id` may be a request id, otherwise why not.
std::string RequestIdProblem(std::string_view id);

// A random (version 4) UUID, unique across processes: generated request ids and result ids.
std::string NewUuid();

// The request id of a call that went through the interceptor (which leaves exactly one valid
// `x-request-id` in the client metadata); empty for a call that did not.
std::string RequestIdOf(const grpc::ServerContextBase& context);

}  // namespace rivet::server
