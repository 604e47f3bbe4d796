#pragma once
// Process-wide logging for rivetd: spdlog to stderr, as text or as one JSON object per line
// (for log collectors on the line). Log with spdlog::info("event key={}", value).
#include <string>
#include <string_view>

namespace rivet::server {

// Throws std::invalid_argument for an unknown level or format.
void ConfigureLogging(const std::string& level, const std::string& format);

// While one exists, every line this thread logs carries `request_id` (server/request_id.h): in
// text after the pid ("[123] request_id=ID rpc=..."), in JSON as a "request_id" field. Made by
// GuardedCall around a call's body and by the call interceptor around its own lines.
//
// A thread-local, not a logger per call or an argument of every log call: gRPC's synchronous
// server runs a call's body on one thread from start to status, spdlog formats a line on the
// thread that logs it, and so the id reaches every line of the call (the services', storage's,
// admission's) without any of them knowing of it. Work a call hands to another thread would
// have to make its own (none does today: the core's OpenCV threads do not log).
class ScopedRequestId {
 public:
  explicit ScopedRequestId(std::string_view request_id);
  ~ScopedRequestId();
  ScopedRequestId(const ScopedRequestId&) = delete;
  ScopedRequestId& operator=(const ScopedRequestId&) = delete;

 private:
  std::string previous_;
};

}  // namespace rivet::server
