#pragma once
// Why a connection to rivetd failed, as far as the TLS stack lets a client tell: gRPC reports a
// refused handshake as "UNAVAILABLE: Socket closed" whichever side gave up, so after a call
// failed UNAVAILABLE, rivetctl opens one connection of its own to the same address with the same
// TLS files (OpenSSL directly) and looks at what the server answers: a ServerHello or an HTTP/2
// SETTINGS frame, a TLS alert (certificate required, unknown CA, ...), or a verify error.
#include <chrono>
#include <string>

#include "clients/cli/client.h"

namespace rivet::client {

enum class TransportProblem {
  kNone,                      // the server answered as the client expects: not a TLS problem
  kUnreachable,               // no connection at all (nothing listens, or no route)
  kServerSpeaksTls,           // a plaintext client, a TLS port
  kServerSpeaksPlaintext,     // a TLS client, a plaintext port
  kServerNotTrusted,          // the server's certificate does not verify against --tls-ca
  kClientCertificateNeeded,   // the server requires a client certificate, and none was given
  kClientCertificateRefused,  // the server refused the client's certificate (alert in detail)
  kUnknown,                   // the connection failed in a way not told apart here
};

struct TransportDiagnosis {
  TransportProblem problem = TransportProblem::kUnknown;
  std::string detail;  // what the TLS stack said (an alert, a verify error), may be empty
};

// One probe connection to options.address, each step bounded by `limit`.
TransportDiagnosis ProbeTransport(const ClientOptions& options, std::chrono::milliseconds limit);
// A sentence saying what is wrong and which flag fixes it; empty for kNone, kUnreachable.
std::string ExplainTransport(const TransportDiagnosis& diagnosis);

}  // namespace rivet::client
