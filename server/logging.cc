#include "server/logging.h"

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <stdexcept>
#include <string_view>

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

}  // namespace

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
}

}  // namespace rivet::server
