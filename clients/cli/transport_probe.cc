#include "clients/cli/transport_probe.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/ssl.h>
#include <openssl/x509v3.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <memory>
#include <optional>
#include <string_view>

namespace rivet::client {
namespace {

using Milliseconds = std::chrono::milliseconds;

// The HTTP/2 client connection preface and an empty SETTINGS frame (RFC 9113, 3.4): what a
// plaintext gRPC client sends first, and what a gRPC server answers with a SETTINGS frame.
constexpr std::string_view kHttp2Preface{"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n\0\0\0\x04\0\0\0\0\0", 33};
constexpr int kHttp2FrameHeaderBytes = 9;
constexpr unsigned char kHttp2SettingsFrame = 0x04;

struct HostPort {
  std::string host, port;
};

// "127.0.0.1:50051", "[::1]:50051", "dns:///host:50051"; nullopt for what is no TCP address.
std::optional<HostPort> SplitAddress(std::string text) {
  for (const std::string_view prefix : {"dns:///", "ipv4:", "ipv6:"}) {
    if (text.rfind(prefix, 0) == 0) text.erase(0, prefix.size());
  }
  const std::size_t colon = text.rfind(':');
  if (text.rfind("unix:", 0) == 0 || colon == std::string::npos) return std::nullopt;
  HostPort split{text.substr(0, colon), text.substr(colon + 1)};
  if (split.host.size() > 2 && split.host.front() == '[' && split.host.back() == ']')
    split.host = split.host.substr(1, split.host.size() - 2);
  return split;
}

class Socket {
 public:
  explicit Socket(int fd) : fd_(fd) {}
  ~Socket() {
    if (fd_ >= 0) ::close(fd_);
  }
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;
  int fd() const { return fd_; }

 private:
  int fd_;
};

// A connected TCP socket to `address`, blocking, each send and receive bounded by `limit`;
// -1 when none could be made within `limit`.
int ConnectWithin(const HostPort& address, Milliseconds limit) {
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (::getaddrinfo(address.host.c_str(), address.port.c_str(), &hints, &found) != 0) return -1;
  const std::unique_ptr<addrinfo, decltype(&::freeaddrinfo)> results(found, ::freeaddrinfo);
  for (const addrinfo* candidate = found; candidate != nullptr; candidate = candidate->ai_next) {
    const int fd = ::socket(candidate->ai_family, candidate->ai_socktype | SOCK_NONBLOCK, 0);
    if (fd < 0) continue;
    pollfd writable{fd, POLLOUT, 0};
    int error = 0;
    socklen_t length = sizeof(error);
    const bool connected =
        (::connect(fd, candidate->ai_addr, candidate->ai_addrlen) == 0 ||
         (errno == EINPROGRESS && ::poll(&writable, 1, static_cast<int>(limit.count())) == 1 &&
          ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &length) == 0 && error == 0));
    if (!connected) {
      ::close(fd);
      continue;
    }
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
    const timeval wait{static_cast<time_t>(limit.count() / 1000),
                       static_cast<suseconds_t>(limit.count() % 1000 * 1000)};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &wait, sizeof(wait));
    ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &wait, sizeof(wait));
    return fd;
  }
  return -1;
}

enum class PlainAnswer { kNoConnection, kHttp2, kOther };

// Whether the port answers a plaintext HTTP/2 preface with a SETTINGS frame, as a plaintext
// gRPC server does.
PlainAnswer ProbePlaintext(const HostPort& address, Milliseconds limit) {
  const Socket socket(ConnectWithin(address, limit));
  if (socket.fd() < 0) return PlainAnswer::kNoConnection;
  if (::send(socket.fd(), kHttp2Preface.data(), kHttp2Preface.size(), MSG_NOSIGNAL) !=
      static_cast<ssize_t>(kHttp2Preface.size()))
    return PlainAnswer::kOther;
  std::array<unsigned char, kHttp2FrameHeaderBytes> header{};
  std::size_t got = 0;
  while (got < header.size()) {
    const ssize_t n = ::recv(socket.fd(), header.data() + got, header.size() - got, 0);
    if (n <= 0) return PlainAnswer::kOther;
    got += static_cast<std::size_t>(n);
  }
  return header[3] == kHttp2SettingsFrame ? PlainAnswer::kHttp2 : PlainAnswer::kOther;
}

struct TlsAnswer {
  enum Kind { kNoConnection, kAccepted, kAlert, kVerifyFailed, kNotTls, kClosed, kOther } kind = kOther;
  int alert = 0;                // the TLS alert number, for kAlert
  std::string detail;           // OpenSSL's words
  bool handshake_done = false;  // the client's side of the handshake finished: a TLS server
  // The server asked for a client certificate, naming these CAs (its --tls-client-ca); a gRPC
  // server refusing one closes the connection after the handshake without an alert.
  bool certificate_requested = false;
  std::string accepted_cas;
};

// What a failed SSL_connect or SSL_read tells: an alert the server sent, the verification of
// its certificate, bytes that are no TLS record, or a connection closed without a word.
TlsAnswer Answer(TlsAnswer::Kind kind, std::string detail = "") {
  TlsAnswer answer;
  answer.kind = kind;
  answer.detail = std::move(detail);
  return answer;
}

TlsAnswer ClassifyTlsFailure(SSL* ssl, int result) {
  const int error = SSL_get_error(ssl, result);
  const unsigned long first = ERR_peek_error();
  const int reason = ERR_GET_REASON(first);
  const char* words = first != 0 ? ERR_reason_error_string(first) : nullptr;
  TlsAnswer answer;
  answer.detail = words != nullptr ? words : "";
  if (reason == SSL_R_CERTIFICATE_VERIFY_FAILED) {
    answer.kind = TlsAnswer::kVerifyFailed;
    answer.detail = X509_verify_cert_error_string(SSL_get_verify_result(ssl));
  } else if (reason >= SSL_AD_REASON_OFFSET && reason < SSL_AD_REASON_OFFSET + 256) {
    answer.kind = TlsAnswer::kAlert;
    answer.alert = reason - SSL_AD_REASON_OFFSET;
  } else if (reason == SSL_R_WRONG_VERSION_NUMBER || reason == SSL_R_PACKET_LENGTH_TOO_LONG ||
             reason == SSL_R_UNEXPECTED_RECORD || reason == SSL_R_HTTP_REQUEST) {
    answer.kind = TlsAnswer::kNotTls;
  } else if (error == SSL_ERROR_ZERO_RETURN || (error == SSL_ERROR_SYSCALL && first == 0)) {
    answer.kind = TlsAnswer::kClosed;
  }
  return answer;
}

using SslContext = std::unique_ptr<SSL_CTX, decltype(&SSL_CTX_free)>;

// OpenSSL calls it on a client when the server asks for a certificate (SSL_CTX_set_cert_cb).
int NoteCertificateRequest(SSL* /*ssl*/, void* requested) {
  *static_cast<bool*>(requested) = true;
  return 1;
}

// "CN = rivet-test-ca; CN = other" of the CAs a server named in its certificate request.
std::string AcceptedCas(const SSL* ssl) {
  const STACK_OF(X509_NAME)* names = SSL_get_client_CA_list(ssl);
  std::string text;
  for (int i = 0; names != nullptr && i < sk_X509_NAME_num(names); ++i) {
    std::array<char, 256> name{};
    X509_NAME_oneline(sk_X509_NAME_value(names, i), name.data(), static_cast<int>(name.size()));
    text += (text.empty() ? "" : "; ") + std::string(name.data());
  }
  return text;
}

// The client's TLS settings as gRPC has them (client.cc MakeCredentials): its CA (or the
// system's), its certificate and key, HTTP/2 by ALPN; `verify` false for a plaintext client's
// probe, which only asks whether the port speaks TLS.
SslContext MakeContext(const ClientOptions& options, bool verify, bool* certificate_requested) {
  SslContext context(SSL_CTX_new(TLS_client_method()), SSL_CTX_free);
  if (!context) return context;
  SSL_CTX_set_cert_cb(context.get(), NoteCertificateRequest, certificate_requested);
  if (verify) {
    if (!options.tls_ca_path.empty()) {
      SSL_CTX_load_verify_locations(context.get(), options.tls_ca_path.c_str(), nullptr);
    } else {
      SSL_CTX_set_default_verify_paths(context.get());
    }
  }
  SSL_CTX_set_verify(context.get(), verify ? SSL_VERIFY_PEER : SSL_VERIFY_NONE, nullptr);
  if (verify && !options.tls_cert_path.empty()) {
    SSL_CTX_use_certificate_chain_file(context.get(), options.tls_cert_path.c_str());
    SSL_CTX_use_PrivateKey_file(context.get(), options.tls_key_path.c_str(), SSL_FILETYPE_PEM);
  }
  static constexpr unsigned char kAlpnH2[] = {2, 'h', '2'};
  SSL_CTX_set_alpn_protos(context.get(), kAlpnH2, sizeof(kAlpnH2));
  return context;
}

// The name gRPC checks the server's certificate against: the address's host.
void ExpectHost(SSL* ssl, const std::string& host) {
  X509_VERIFY_PARAM* param = SSL_get0_param(ssl);
  in6_addr ignored;
  const bool ip =
      ::inet_pton(AF_INET, host.c_str(), &ignored) == 1 || ::inet_pton(AF_INET6, host.c_str(), &ignored) == 1;
  if (ip) {
    X509_VERIFY_PARAM_set1_ip_asc(param, host.c_str());
  } else {
    X509_VERIFY_PARAM_set1_host(param, host.c_str(), 0);
    SSL_set_tlsext_host_name(ssl, host.c_str());
  }
}

// One TLS handshake, then the HTTP/2 preface and the first bytes back: with TLS 1.3 a server
// judges the client's certificate after the handshake, so its refusal (an alert) comes with the
// first read.
TlsAnswer ProbeTls(const ClientOptions& options, bool verify, const HostPort& address, Milliseconds limit) {
  const Socket socket(ConnectWithin(address, limit));
  if (socket.fd() < 0) return Answer(TlsAnswer::kNoConnection);
  bool certificate_requested = false;
  const SslContext context = MakeContext(options, verify, &certificate_requested);
  if (!context) return Answer(TlsAnswer::kOther, "OpenSSL cannot make a context");
  const std::unique_ptr<SSL, decltype(&SSL_free)> ssl(SSL_new(context.get()), SSL_free);
  ExpectHost(ssl.get(), address.host);
  SSL_set_fd(ssl.get(), socket.fd());
  ERR_clear_error();
  TlsAnswer answer = Answer(TlsAnswer::kAccepted);
  std::array<char, kHttp2FrameHeaderBytes> first{};
  if (const int result = SSL_connect(ssl.get()); result != 1) {
    answer = ClassifyTlsFailure(ssl.get(), result);
  } else if (const int written =
                 SSL_write(ssl.get(), kHttp2Preface.data(), static_cast<int>(kHttp2Preface.size()));
             written <= 0) {
    answer = ClassifyTlsFailure(ssl.get(), written);
    answer.handshake_done = true;
  } else if (const int read = SSL_read(ssl.get(), first.data(), static_cast<int>(first.size())); read <= 0) {
    answer = ClassifyTlsFailure(ssl.get(), read);
    answer.handshake_done = true;
  } else {
    answer.handshake_done = true;
  }
  answer.certificate_requested = certificate_requested;
  answer.accepted_cas = AcceptedCas(ssl.get());
  return answer;
}

TransportDiagnosis DiagnosePlaintextClient(const ClientOptions& options, const HostPort& address,
                                           Milliseconds limit) {
  switch (ProbePlaintext(address, limit)) {
    case PlainAnswer::kNoConnection: return {TransportProblem::kUnreachable, ""};
    case PlainAnswer::kHttp2: return {TransportProblem::kNone, ""};
    case PlainAnswer::kOther: break;
  }
  const TlsAnswer tls = ProbeTls(options, false, address, limit);
  if (tls.handshake_done || tls.kind == TlsAnswer::kAlert) {
    return {TransportProblem::kServerSpeaksTls,
            tls.certificate_requested ? "it asks for a client certificate" : tls.detail};
  }
  return {TransportProblem::kUnknown, tls.detail};
}

// Alerts a server sends for a client certificate it did not get, or did not accept.
bool IsCertificateAlert(int alert) {
  switch (alert) {
    case SSL_AD_HANDSHAKE_FAILURE:
    case SSL_AD_BAD_CERTIFICATE:
    case SSL_AD_UNSUPPORTED_CERTIFICATE:
    case SSL_AD_CERTIFICATE_REVOKED:
    case SSL_AD_CERTIFICATE_EXPIRED:
    case SSL_AD_CERTIFICATE_UNKNOWN:
    case SSL_AD_UNKNOWN_CA:
    case SSL_AD_ACCESS_DENIED:
    case SSL_AD_CERTIFICATE_REQUIRED: return true;
    default: return false;
  }
}

// What may be wrong with the client's certificate, seen from here: its issuer against the CAs
// the server named, and its validity period.
std::string WhyRefused(const ClientOptions& options, const std::string& accepted_cas) {
  const std::unique_ptr<BIO, decltype(&BIO_free)> file(BIO_new_file(options.tls_cert_path.c_str(), "r"),
                                                       BIO_free);
  const std::unique_ptr<X509, decltype(&X509_free)> certificate(
      file ? PEM_read_bio_X509(file.get(), nullptr, nullptr, nullptr) : nullptr, X509_free);
  if (!certificate) return "the server closed the connection after the handshake";
  std::array<char, 256> issuer{};
  X509_NAME_oneline(X509_get_issuer_name(certificate.get()), issuer.data(), static_cast<int>(issuer.size()));
  if (X509_cmp_current_time(X509_get0_notAfter(certificate.get())) < 0) return "the certificate has expired";
  if (X509_cmp_current_time(X509_get0_notBefore(certificate.get())) > 0)
    return "the certificate is not valid yet";
  if (!accepted_cas.empty() && accepted_cas.find(issuer.data()) == std::string::npos)
    return "it is issued by " + std::string(issuer.data()) + "; the server accepts certificates of " +
           accepted_cas;
  return "the server closed the connection after the handshake; the certificate is issued by " +
         std::string(issuer.data());
}

TransportDiagnosis DiagnoseTlsClient(const ClientOptions& options, const HostPort& address,
                                     Milliseconds limit) {
  const TlsAnswer tls = ProbeTls(options, true, address, limit);
  switch (tls.kind) {
    case TlsAnswer::kNoConnection: return {TransportProblem::kUnreachable, ""};
    case TlsAnswer::kAccepted: return {TransportProblem::kNone, ""};
    case TlsAnswer::kVerifyFailed: return {TransportProblem::kServerNotTrusted, tls.detail};
    case TlsAnswer::kNotTls: return {TransportProblem::kServerSpeaksPlaintext, tls.detail};
    case TlsAnswer::kAlert:
      if (!IsCertificateAlert(tls.alert)) return {TransportProblem::kUnknown, tls.detail};
      return {options.tls_cert_path.empty() ? TransportProblem::kClientCertificateNeeded
                                            : TransportProblem::kClientCertificateRefused,
              tls.detail};
    case TlsAnswer::kClosed:
    case TlsAnswer::kOther: break;
  }
  if (tls.handshake_done && tls.certificate_requested) {
    if (options.tls_cert_path.empty())
      return {TransportProblem::kClientCertificateNeeded, "it asked for one and closed the connection"};
    return {TransportProblem::kClientCertificateRefused, WhyRefused(options, tls.accepted_cas)};
  }
  // A plaintext gRPC server may close on a ClientHello without a byte: ask it in plaintext.
  if (ProbePlaintext(address, limit) == PlainAnswer::kHttp2)
    return {TransportProblem::kServerSpeaksPlaintext, ""};
  return {TransportProblem::kUnknown, tls.detail};
}

std::string WithDetail(const std::string& sentence, const std::string& what, const std::string& detail) {
  return detail.empty() ? sentence : sentence + " (" + what + ": " + detail + ")";
}

// SIGPIPE ignored while it lives: OpenSSL writes with write(), and a server that closed the
// connection must end the probe with an error, not end rivetctl.
class IgnoredSigpipe {
 public:
  IgnoredSigpipe() {
    struct sigaction ignore {};
    ignore.sa_handler = SIG_IGN;
    sigaction(SIGPIPE, &ignore, &previous_);
  }
  ~IgnoredSigpipe() { sigaction(SIGPIPE, &previous_, nullptr); }
  IgnoredSigpipe(const IgnoredSigpipe&) = delete;
  IgnoredSigpipe& operator=(const IgnoredSigpipe&) = delete;

 private:
  struct sigaction previous_ {};
};

}  // namespace

TransportDiagnosis ProbeTransport(const ClientOptions& options, Milliseconds limit) {
  const IgnoredSigpipe ignored;
  const std::optional<HostPort> address = SplitAddress(options.address);
  if (!address) return {TransportProblem::kUnknown, "not a TCP address"};
  return UsesTls(options) ? DiagnoseTlsClient(options, *address, limit)
                          : DiagnosePlaintextClient(options, *address, limit);
}

std::string ExplainTransport(const TransportDiagnosis& d) {
  switch (d.problem) {
    case TransportProblem::kNone:
    case TransportProblem::kUnreachable: return {};
    case TransportProblem::kServerSpeaksTls:
      return WithDetail(
          "the server speaks TLS and this client spoke plaintext: pass --tls-ca with the CA of "
          "rivetd's --tls-cert (and --tls-cert and --tls-key if it requires client certificates)",
          "its answer to a TLS handshake", d.detail);
    case TransportProblem::kServerSpeaksPlaintext:
      return "the server speaks plaintext (no TLS) and this client spoke TLS: leave out --tls-ca, "
             "--tls-cert, "
             "--tls-key and --tls";
    case TransportProblem::kServerNotTrusted:
      return WithDetail(
          "the server's certificate does not verify against --tls-ca: pass the CA that signed "
          "rivetd's --tls-cert, for this address",
          "OpenSSL", d.detail);
    case TransportProblem::kClientCertificateNeeded:
      return WithDetail(
          "the server requires a client certificate (mutual TLS): pass --tls-cert and --tls-key "
          "of a certificate signed by the CA of rivetd's --tls-client-ca",
          "TLS", d.detail);
    case TransportProblem::kClientCertificateRefused:
      return WithDetail(
          "the server refused this client certificate: it must be signed by the CA of rivetd's "
          "--tls-client-ca, be current and allow client authentication",
          "TLS", d.detail);
    case TransportProblem::kUnknown: break;
  }
  return WithDetail(
      "the connection failed: if rivetd listens with TLS, pass --tls-ca (and --tls-cert and "
      "--tls-key for mutual TLS); if it does not, leave them out",
      "OpenSSL", d.detail);
}

}  // namespace rivet::client
