#pragma once
// Process-wide logging for rivetd: spdlog to stderr, as text or as one JSON object per line
// (for log collectors on the line). Log with spdlog::info("event key={}", value).
#include <chrono>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "core/util/error.h"

namespace rivet::server {

// A value from outside (a client's field, a status message that quotes one, gRPC's text) for a
// log line: core::Quoted (control characters, backslashes and bytes beyond ASCII as \xNN, cut to
// `max_chars`), and its quote character written \x27 too: core::Quoted leaves a ' as it is, so a
// serial "MSN' verdict=PASS x='" closed its quotes and gave the line a second verdict key.
inline std::string LogQuoted(std::string_view text, std::size_t max_chars = 64) {
  const std::string quoted = core::Quoted(text, max_chars);
  const std::size_t close = quoted.rfind('\'');  // what follows it ("... (N bytes)") has none
  std::string out = "'";
  for (std::size_t i = 1; i < close; ++i) {
    if (quoted[i] == '\'') {
      out += "\\x27";
    } else {
      out += quoted[i];
    }
  }
  out += quoted.substr(close);
  return out;
}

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

// gRPC core's own lines (gpr_log) through this logger, in its format (JSON under --log-format
// json), as `grpc source=FILE:LINE [peer=ADDRESS] message='...'`, collapsed per source line by a
// LineCollapser: any client that opens a socket makes gRPC write a line (one per failed TLS
// handshake, without the peer's address in gRPC 1.51), so a flood of handshakes must not become
// a flood of lines. Called by ConfigureLogging; gRPC calls the routed function on any of its
// threads, at once, so everything it touches is locked or thread-safe (spdlog's _mt logger).
void RouteGrpcLogs();
// Writes the counts of the gRPC lines collapsed so far (rivetd calls it as it stops, so that no
// count is lost; a thread of the router writes them each window otherwise).
void FlushGrpcLogSummaries();

// Repeated log lines collapsed with a count: of each source (gRPC's file:line), the first
// `lines_per_window` lines of a window are written, the rest only counted; once the window has
// ended, one summary line says how many were left out and the last of them. Not thread-safe
// (the gRPC router locks it); time is passed in, so the rule is tested without a clock.
class LineCollapser {
 public:
  using Clock = std::chrono::steady_clock;
  struct Summary {
    std::string source;
    int left_out = 0;          // lines counted, not written
    std::string last_message;  // the last of them
  };

  LineCollapser(int lines_per_window, Clock::duration window)
      : lines_per_window_(lines_per_window), window_(window) {}
  // Whether to write this line of `source` now; otherwise it is counted.
  bool Admit(const std::string& source, std::string_view message, Clock::time_point now);
  // The summaries of the windows ended by `now` (all when `now` is Clock::time_point::max()),
  // forgotten once taken.
  std::vector<Summary> TakeEnded(Clock::time_point now);
  Clock::duration window() const { return window_; }

 private:
  struct Window {
    Clock::time_point start;
    int written = 0;
    Summary summary;
  };
  int lines_per_window_;
  Clock::duration window_;
  std::map<std::string, Window> windows_;
};

}  // namespace rivet::server
