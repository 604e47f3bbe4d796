#pragma once
// One place that turns what the core and storage throw into a gRPC status with a message that
// says what to fix, and logs it. Every RPC body runs inside GuardedCall, so no exception ever
// reaches gRPC (which would abort the process) and a failed request stores nothing.
#include <grpcpp/grpcpp.h>

#include <functional>
#include <string>

namespace rivet::server {

class AccessControl;
struct Caller;

// An error the service itself raises, with the status code it must carry.
class StatusError : public std::runtime_error {
 public:
  StatusError(grpc::StatusCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  grpc::StatusCode code() const { return code_; }

 private:
  grpc::StatusCode code_;
};

// Runs `body` with the caller of `context` once `access` allows it `rpc` (PERMISSION_DENIED
// otherwise: server/auth/auth.h holds the role table); maps core::InvalidInputError and
// std::invalid_argument to INVALID_ARGUMENT, storage::NotFoundError to NOT_FOUND,
// storage::ConflictError to ALREADY_EXISTS, storage::BusyError to UNAVAILABLE,
// storage::CorruptRecordError to DATA_LOSS, StatusError to its code, anything else to INTERNAL.
// Messages are cut at 2 KiB. The body's log lines carry the call's request id (server/logging.h).
// `context` is a sync call's (grpc::ServerContext) or a callback-API call's.
grpc::Status GuardedCall(const char* rpc, grpc::ServerContextBase* context, const AccessControl& access,
                         const std::function<void(const Caller&)>& body);
// GuardedCall's mapping of what `body` throws, alone: for the later steps of a callback-API call
// that GuardedCall authorized (its log lines need their own ScopedRequestId).
grpc::Status Mapped(const char* rpc, const std::function<void()>& body);

// Longest identifier the API takes, in bytes; a device id is shorter (it names files and
// labels of a measuring head), and the same in every call that takes one.
constexpr std::size_t kMaxTextBytes = 256;
constexpr std::size_t kMaxDeviceIdBytes = 64;

// INVALID_ARGUMENT "<field> is required" when `value` is empty; otherwise as LimitText.
void RequireText(const std::string& value, const char* field, std::size_t max_length = kMaxTextBytes);
// INVALID_ARGUMENT when `value` is longer than `max_length` bytes or holds a character that could
// split or disguise a log line: an ASCII control, or beyond ASCII a Unicode control, format or
// line / paragraph separator (classes Cc, Cf, Zl, Zp: NEL, U+2028, U+2029, bidi overrides), naming
// the character and its byte.
void LimitText(const std::string& value, const char* field, std::size_t max_length = kMaxTextBytes);

// DEADLINE_EXCEEDED / CANCELLED when the client has given up, so nothing is stored for it.
void ThrowIfCallEnded(grpc::ServerContext* context, const char* stage);

}  // namespace rivet::server
