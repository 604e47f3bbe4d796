#include "server/status.h"

#include <spdlog/spdlog.h>
#include <unicode/uchar.h>
#include <unicode/utf8.h>

#include <algorithm>
#include <cstdio>

#include "core/util/error.h"
#include "server/auth/auth.h"
#include "server/logging.h"
#include "server/request_id.h"
#include "storage/errors.h"

namespace rivet::server {
namespace {

// Longest status message sent, in bytes: a client reads about 8 KB of it at most, and a value it
// sent is quoted cut (core::Quoted) already; this is the backstop for everything else.
constexpr std::size_t kMaxStatusMessageBytes = 2048;

grpc::Status Logged(const char* rpc, grpc::StatusCode code, std::string message) {
  if (message.empty()) message = "(the error gave no message)";  // empty INTERNAL: interceptors.h
  if (message.size() > kMaxStatusMessageBytes) {
    message =
        message.substr(0, kMaxStatusMessageBytes) + "... (" + std::to_string(message.size()) + " bytes cut)";
  }
  if (code == grpc::StatusCode::INTERNAL || code == grpc::StatusCode::UNAVAILABLE ||
      code == grpc::StatusCode::DATA_LOSS) {
    spdlog::error("rpc={} code={} error={}", rpc, static_cast<int>(code),
                  LogQuoted(message, kMaxStatusMessageBytes + 32));
  } else {
    spdlog::info("rpc={} code={} rejected={}", rpc, static_cast<int>(code),
                 LogQuoted(message, kMaxStatusMessageBytes + 32));
  }
  return {code, message};
}

}  // namespace

grpc::Status GuardedCall(const char* rpc, grpc::ServerContextBase* context, const AccessControl& access,
                         const std::function<void(const Caller&)>& body) {
  // Every line logged for this call, here and in the body, carries its request id.
  const ScopedRequestId request_id(RequestIdOf(*context));
  return Mapped(rpc, [&] { body(access.Authorize(rpc, *context)); });
}

grpc::Status Mapped(const char* rpc, const std::function<void()>& body) {
  try {
    body();
    return grpc::Status::OK;
  } catch (const StatusError& error) {
    return Logged(rpc, error.code(), error.what());
  } catch (const core::InvalidInputError& error) {
    return Logged(rpc, grpc::StatusCode::INVALID_ARGUMENT, error.what());
  } catch (const std::invalid_argument& error) {
    return Logged(rpc, grpc::StatusCode::INVALID_ARGUMENT, error.what());
  } catch (const storage::NotFoundError& error) {
    return Logged(rpc, grpc::StatusCode::NOT_FOUND, error.what());
  } catch (const storage::ConflictError& error) {
    return Logged(rpc, grpc::StatusCode::ALREADY_EXISTS, error.what());
  } catch (const storage::BusyError& error) {
    return Logged(rpc, grpc::StatusCode::UNAVAILABLE,
                  std::string("the database is busy (another writer holds it); retry: ") + error.what());
  } catch (const storage::CorruptRecordError& error) {
    return Logged(rpc, grpc::StatusCode::DATA_LOSS, error.what());
  } catch (const std::bad_alloc&) {
    return Logged(rpc, grpc::StatusCode::RESOURCE_EXHAUSTED, "out of memory while serving the request");
  } catch (const std::exception& error) {
    return Logged(rpc, grpc::StatusCode::INTERNAL, error.what());
  }
}

void LimitText(const std::string& value, const char* field, std::size_t max_length) {
  if (value.size() > max_length) {
    throw StatusError(grpc::StatusCode::INVALID_ARGUMENT,
                      std::string(field) + " is " + std::to_string(value.size()) + " bytes long; at most " +
                          std::to_string(max_length) + " are allowed");
  }
  // Identifiers end up in log lines, file names of reports and CSV cells: a control character
  // in one is never meant, and a CR or LF could forge a log line.
  const auto control = std::find_if(value.begin(), value.end(),
                                    [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7f; });
  if (control != value.end()) {
    throw StatusError(grpc::StatusCode::INVALID_ARGUMENT,
                      std::string(field) + " " + core::Quoted(value) + " contains the control character " +
                          core::Quoted(std::string_view(&*control, 1)) + " at byte " +
                          std::to_string(control - value.begin()) + "; identifiers are printable text");
  }
  // Beyond ASCII, the characters that split or disguise a line in the readers that honour them:
  // Unicode's controls (Cc: NEL U+0085 among the C1 ones), formats (Cf: the bidi overrides such as
  // U+202E, zero-width characters) and line and paragraph separators (Zl U+2028, Zp U+2029). The
  // protobuf runtime has refused invalid UTF-8 in every string field before this is reached.
  const auto size = static_cast<std::int32_t>(value.size());
  for (std::int32_t next = 0; next < size;) {
    const std::int32_t at = next;
    UChar32 c = 0;
    U8_NEXT(value.data(), next, size, c);
    if (c < 0) {
      throw StatusError(grpc::StatusCode::INVALID_ARGUMENT, std::string(field) + " " + core::Quoted(value) +
                                                                " is not valid UTF-8 at byte " +
                                                                std::to_string(at));
    }
    const auto type = static_cast<UCharCategory>(u_charType(c));
    const char* what = type == U_CONTROL_CHAR          ? "a control character, Unicode class Cc"
                       : type == U_FORMAT_CHAR         ? "a format character, Unicode class Cf"
                       : type == U_LINE_SEPARATOR      ? "a line separator, Unicode class Zl"
                       : type == U_PARAGRAPH_SEPARATOR ? "a paragraph separator, Unicode class Zp"
                                                       : nullptr;
    if (what != nullptr) {
      char code[16];
      std::snprintf(code, sizeof(code), "U+%04X", static_cast<unsigned>(c));
      throw StatusError(grpc::StatusCode::INVALID_ARGUMENT,
                        std::string(field) + " " + core::Quoted(value) + " contains " + code + " (" + what +
                            ") at byte " + std::to_string(at) + "; identifiers are printable text");
    }
  }
}

void RequireText(const std::string& value, const char* field, std::size_t max_length) {
  if (value.empty()) {
    throw StatusError(grpc::StatusCode::INVALID_ARGUMENT, std::string(field) + " is required");
  }
  LimitText(value, field, max_length);
}

void ThrowIfCallEnded(grpc::ServerContext* context, const char* stage) {
  if (context == nullptr) {
    return;
  }
  if (context->deadline() < std::chrono::system_clock::now()) {
    throw StatusError(grpc::StatusCode::DEADLINE_EXCEEDED,
                      std::string("the call's deadline passed ") + stage + "; nothing was stored");
  }
  if (context->IsCancelled()) {
    throw StatusError(grpc::StatusCode::CANCELLED,
                      std::string("the client cancelled the call ") + stage + "; nothing was stored");
  }
}

}  // namespace rivet::server
