#include "server/logging.h"

#include <grpc/support/log.h>
#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <mutex>
#include <stdexcept>
#include <string_view>
#include <thread>

#include "core/util/error.h"

namespace rivet::server {
namespace {

// Longest message written, in bytes: a client's oversized field must not make a log line of a
// megabyte per call (values are cut where they are quoted, core::Quoted; this is the backstop).
constexpr std::size_t kMaxMessageBytes = 4096;

// The request id of the call this thread serves (ScopedRequestId); empty outside a call.
thread_local std::string current_request_id;

// Appends `c` to a line, escaped: every control character (and for JSON the quote and the
// backslash, as a JSON string needs).
void AppendEscaped(char c, bool json, spdlog::memory_buf_t& out) {
  const auto byte = static_cast<unsigned char>(c);
  if (json) {
    switch (c) {
      case '"': out.append(std::string_view("\\\"")); return;
      case '\\': out.append(std::string_view("\\\\")); return;
      case '\n': out.append(std::string_view("\\n")); return;
      case '\r': out.append(std::string_view("\\r")); return;
      case '\t': out.append(std::string_view("\\t")); return;
      default: break;
    }
    if (byte < 0x20 || byte == 0x7f) {
      fmt::format_to(std::back_inserter(out), "\\u{:04x}", static_cast<int>(byte));
      return;
    }
  } else if (byte < 0x20 || byte == 0x7f) {
    fmt::format_to(std::back_inserter(out), "\\x{:02x}", static_cast<int>(byte));
    return;
  }
  out.push_back(c);
}

// %* in a pattern: the message with every control character escaped, so that nothing a client
// sent (a CR or LF in a rivet id, an ESC sequence) can forge a line or drive a terminal; for a
// JSON line also the quote and backslash, as a JSON string needs.
class EscapedMessage final : public spdlog::custom_flag_formatter {
 public:
  explicit EscapedMessage(bool json) : json_(json) {}

  void format(const spdlog::details::log_msg& message, const std::tm& /*time*/,
              spdlog::memory_buf_t& out) override {
    const std::string_view payload(message.payload.data(), message.payload.size());
    const std::size_t shown = std::min(payload.size(), kMaxMessageBytes);
    for (const char c : payload.substr(0, shown)) AppendEscaped(c, json_, out);
    if (shown < payload.size()) {
      fmt::format_to(std::back_inserter(out), "... (message of {} bytes cut)", payload.size());
    }
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<EscapedMessage>(json_);
  }

 private:
  bool json_;
};

// %& in a pattern: the call's request id as a field ("request_id=ID " in text,
// "request_id":"ID", in JSON), nothing outside a call. Escaped all the same: the interceptor
// accepts printable ASCII only, but this is the backstop for anything that sets one.
class RequestIdField final : public spdlog::custom_flag_formatter {
 public:
  explicit RequestIdField(bool json) : json_(json) {}

  void format(const spdlog::details::log_msg& /*message*/, const std::tm& /*time*/,
              spdlog::memory_buf_t& out) override {
    if (current_request_id.empty()) return;
    out.append(std::string_view(json_ ? "\"request_id\":\"" : "request_id="));
    for (const char c : current_request_id) AppendEscaped(c, json_, out);
    out.append(std::string_view(json_ ? "\"," : " "));
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<RequestIdField>(json_);
  }

 private:
  bool json_;
};

// Of each gRPC source line, this many lines a window are written, the rest counted: a few show
// what happens, and 200 failed handshakes in 0.1 s write 5 lines and one count.
constexpr int kGrpcLinesPerWindow = 5;
constexpr std::chrono::seconds kGrpcWindow{10};
// Longest gRPC message quoted, bytes: its text may carry what a peer sent.
constexpr std::size_t kMaxGrpcMessageBytes = 512;

spdlog::level::level_enum LevelOf(gpr_log_severity severity) {
  switch (severity) {
    case GPR_LOG_SEVERITY_DEBUG: return spdlog::level::debug;
    case GPR_LOG_SEVERITY_INFO: return spdlog::level::info;
    case GPR_LOG_SEVERITY_ERROR: return spdlog::level::err;
  }
  return spdlog::level::err;
}

// "ssl_transport_security.cc:1501" of gRPC's __FILE__ and __LINE__.
std::string SourceOf(const char* file, int line) {
  const std::string_view path = file != nullptr ? file : "?";
  const std::size_t slash = path.rfind('/');
  return std::string(slash == std::string_view::npos ? path : path.substr(slash + 1)) + ":" +
         std::to_string(line);
}

// " peer=ipv4:1.2.3.4:5 " where gRPC's message names a peer address (gRPC's URI form); empty
// when it names none, as its failed-handshake line in 1.51.
std::string PeerField(std::string_view message) {
  for (const std::string_view scheme : {"ipv4:", "ipv6:", "unix:"}) {
    const std::size_t at = message.find(scheme);
    if (at == std::string_view::npos) continue;
    const std::size_t end = message.find_first_of(" ,;\"'()", at);
    return " peer=" + LogQuoted(message.substr(at, end - at));
  }
  return " ";
}

// gRPC's lines, collapsed (LineCollapser), written through the rivetd logger. One per process,
// never destroyed: gRPC's threads may log while the process exits.
class GrpcLogRouter {
 public:
  static GrpcLogRouter& Instance() {
    static auto* router = new GrpcLogRouter();
    return *router;
  }

  void Write(const gpr_log_func_args& args) {
    const std::string source = SourceOf(args.file, args.line);
    const std::string_view message = args.message != nullptr ? args.message : "";
    const std::lock_guard lock(mutex_);
    const LineCollapser::Clock::time_point now = LineCollapser::Clock::now();
    WriteSummaries(collapser_.TakeEnded(now));
    if (!collapser_.Admit(source, message, now)) return;
    spdlog::log(LevelOf(args.severity), "grpc source={}{}message={}", source, PeerField(message),
                LogQuoted(message, kMaxGrpcMessageBytes));
  }

  void Flush(LineCollapser::Clock::time_point now) {
    const std::lock_guard lock(mutex_);
    WriteSummaries(collapser_.TakeEnded(now));
  }

 private:
  // The summaries are written by a thread of their own once a window ends: a flood that stops
  // writes no further line of its own to carry them. It starts with every signal blocked, as
  // it may start before rivetd blocks SIGTERM for its signal thread (main.cc), and a SIGTERM
  // delivered to it would end the process without its shutdown.
  GrpcLogRouter() {
    sigset_t all, previous;
    sigfillset(&all);
    pthread_sigmask(SIG_SETMASK, &all, &previous);
    std::thread([this] {
      for (;;) {
        std::this_thread::sleep_for(kGrpcWindow / 2);
        Flush(LineCollapser::Clock::now());
      }
    }).detach();
    pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  }

  void WriteSummaries(const std::vector<LineCollapser::Summary>& summaries) {
    for (const LineCollapser::Summary& summary : summaries) {
      spdlog::warn(
          "grpc source={} repeated={} window_s={} last_message={} (of each gRPC source line, "
          "{} lines a window are written, the others counted)",
          summary.source, summary.left_out, kGrpcWindow.count(),
          LogQuoted(summary.last_message, kMaxGrpcMessageBytes), kGrpcLinesPerWindow);
    }
  }

  std::mutex mutex_;
  LineCollapser collapser_{kGrpcLinesPerWindow, kGrpcWindow};
};

void ForwardGrpcLine(gpr_log_func_args* args) {
  if (args != nullptr) GrpcLogRouter::Instance().Write(*args);
}

}  // namespace

bool LineCollapser::Admit(const std::string& source, std::string_view message, Clock::time_point now) {
  Window& window = windows_.try_emplace(source, Window{now, 0, Summary{source, 0, {}}}).first->second;
  if (now - window.start >= window_ && window.summary.left_out == 0) window = Window{now, 0, {source, 0, {}}};
  if (window.written < lines_per_window_) {
    ++window.written;
    return true;
  }
  ++window.summary.left_out;
  window.summary.last_message = message;
  return false;
}

std::vector<LineCollapser::Summary> LineCollapser::TakeEnded(Clock::time_point now) {
  std::vector<Summary> ended;
  for (auto it = windows_.begin(); it != windows_.end();) {
    const bool over = now == Clock::time_point::max() || now - it->second.start >= window_;
    if (!over) {
      ++it;
      continue;
    }
    if (it->second.summary.left_out > 0) ended.push_back(std::move(it->second.summary));
    it = windows_.erase(it);
  }
  return ended;
}

void RouteGrpcLogs() {
  GrpcLogRouter::Instance();
  // Stored atomically by gRPC and called without a lock, from any of its threads.
  gpr_set_log_function(ForwardGrpcLine);
}

void FlushGrpcLogSummaries() { GrpcLogRouter::Instance().Flush(LineCollapser::Clock::time_point::max()); }

ScopedRequestId::ScopedRequestId(std::string_view request_id) : previous_(std::move(current_request_id)) {
  current_request_id = request_id;
}

ScopedRequestId::~ScopedRequestId() { current_request_id = std::move(previous_); }

void ConfigureLogging(const std::string& level, const std::string& format) {
  const spdlog::level::level_enum parsed = spdlog::level::from_str(level);
  if (parsed == spdlog::level::off && level != "off") {
    throw std::invalid_argument("unknown log level '" + level + "' (trace, debug, info, warn, error, off)");
  }
  auto formatter = std::make_unique<spdlog::pattern_formatter>(spdlog::pattern_time_type::utc);
  if (format == "json") {
    formatter->add_flag<EscapedMessage>('*', true).add_flag<RequestIdField>('&', true).set_pattern(
        R"({"time":"%Y-%m-%dT%H:%M:%S.%fZ","level":"%l","pid":%P,"thread":%t,%&"msg":"%*"})");
  } else if (format == "text") {
    formatter->add_flag<EscapedMessage>('*', false)
        .add_flag<RequestIdField>('&', false)
        .set_pattern("%Y-%m-%dT%H:%M:%S.%eZ %-5l [%P] %&%*");
  } else {
    throw std::invalid_argument("unknown log format '" + format + "' (text or json)");
  }
  auto logger = spdlog::get("rivetd");
  if (!logger) {
    logger = spdlog::stderr_logger_mt("rivetd");
  }
  logger->set_formatter(std::move(formatter));
  logger->set_level(parsed);
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
  RouteGrpcLogs();
}

}  // namespace rivet::server
