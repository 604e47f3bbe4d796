#include "server/request_id.h"

#include <cstdint>
#include <cstdio>
#include <random>

namespace rivet::server {

std::string RequestIdProblem(std::string_view id) {
  if (id.empty()) return "it is empty";
  if (id.size() > kMaxRequestIdBytes) {
    return "it is " + std::to_string(id.size()) + " bytes long; at most " +
           std::to_string(kMaxRequestIdBytes) + " are allowed";
  }
  for (std::size_t i = 0; i < id.size(); ++i) {
    const auto byte = static_cast<unsigned char>(id[i]);
    // Visible ASCII only: no space, so that `request_id=ID` stays one token of a log line.
    if (byte < 0x21 || byte > 0x7e) {
      return "byte " + std::to_string(i) + " is not printable ASCII (a space or a control character)";
    }
  }
  return {};
}

std::string NewUuid() {
  thread_local std::mt19937_64 random([] {
    std::random_device device;
    return (static_cast<std::uint64_t>(device()) << 32) ^ device();
  }());
  std::uint64_t high = random(), low = random();
  high = (high & 0xffffffffffff0fffULL) | 0x0000000000004000ULL;
  low = (low & 0x3fffffffffffffffULL) | 0x8000000000000000ULL;
  char text[37];
  std::snprintf(text, sizeof(text), "%08x-%04x-%04x-%04x-%012llx", static_cast<unsigned>(high >> 32),
                static_cast<unsigned>((high >> 16) & 0xffff), static_cast<unsigned>(high & 0xffff),
                static_cast<unsigned>(low >> 48), static_cast<unsigned long long>(low & 0xffffffffffffULL));
  return text;
}

std::string RequestIdOf(const grpc::ServerContextBase& context) {
  const auto& metadata = context.client_metadata();
  const auto found = metadata.find(kRequestIdMetadataKey);
  if (found == metadata.end()) return {};
  return std::string(found->second.data(), found->second.size());
}

}  // namespace rivet::server
