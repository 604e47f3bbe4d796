#pragma once
// rivetctl's exit codes, documented in `rivetctl --help` and the README.
namespace rivet::client {
inline constexpr int kExitOk = 0;      // done (a measurement was produced, whatever its verdict)
inline constexpr int kExitFailed = 1;  // the work ran but its answer is negative (not serving, FAIL)
// Bad flags or input files, TLS flags that do not fit the server included (plaintext to a TLS
// port, TLS to a plaintext one, a --tls-ca that did not sign the server's certificate); the
// message says what to fix.
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitUnavailable = 3;  // not reached, timed out, or at capacity: retry later
inline constexpr int kExitServerError = 4;  // the server refused or failed the call (status in the message)
// Refused by policy: the caller's role does not allow the call (PERMISSION_DENIED), the server
// does not accept its identity (UNAUTHENTICATED), or the TLS handshake refused its certificate
// (none given where the server requires one, another CA, expired). Retrying will not help; the
// message says what the certificate or the --policy file needs.
inline constexpr int kExitRefused = 5;
}  // namespace rivet::client
