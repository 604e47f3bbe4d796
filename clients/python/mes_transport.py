"""Why a connection to rivetd failed, as far as the TLS stack lets a client tell.

gRPC reports a refused handshake as "UNAVAILABLE: Socket closed" whichever side gave up. Before an
order is sent, rivet_mes opens one connection of its own to the same address with the same TLS
files (Python's ssl, no gRPC) and looks at what the server answers: an HTTP/2 SETTINGS frame, a
TLS handshake, an alert, a verify error, or a connection closed right after the handshake (what a
gRPC server does with a client certificate it refuses). rivetctl does the same in C++
(clients/cli/transport_probe.h).
"""

import socket
import ssl
from typing import Optional, Tuple

NONE = "none"                          # answered as the client expects
UNREACHABLE = "unreachable"            # no connection at all: retry later
SERVER_SPEAKS_TLS = "server speaks TLS"
SERVER_SPEAKS_PLAINTEXT = "server speaks plaintext"
SERVER_NOT_TRUSTED = "server not trusted"
CLIENT_CERTIFICATE_NEEDED = "client certificate needed"
CLIENT_CERTIFICATE_REFUSED = "client certificate refused"
UNKNOWN = "unknown"

# The HTTP/2 client preface and an empty SETTINGS frame (RFC 9113, 3.4).
HTTP2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + b"\x00\x00\x00\x04\x00\x00\x00\x00\x00"
SETTINGS_FRAME = 0x04
# OpenSSL's reasons for bytes that are no TLS record: a plaintext server answered.
NOT_TLS_REASONS = ("WRONG_VERSION_NUMBER", "PACKET_LENGTH_TOO_LONG", "UNEXPECTED_RECORD", "HTTP_REQUEST")


def split_address(address: str) -> Optional[Tuple[str, int]]:
    for prefix in ("dns:///", "ipv4:", "ipv6:"):
        if address.startswith(prefix):
            address = address[len(prefix):]
    host, sep, port = address.rpartition(":")
    if not sep or address.startswith("unix:") or not port.isdigit():
        return None
    return host.strip("[]"), int(port)


def _connect(target: Tuple[str, int], timeout_s: float) -> Optional[socket.socket]:
    try:
        return socket.create_connection(target, timeout=timeout_s)
    except OSError:
        return None


def _answers_http2(target, timeout_s: float) -> Optional[bool]:
    """True for a plaintext gRPC server; None when nothing could be connected."""
    sock = _connect(target, timeout_s)
    if sock is None:
        return None
    with sock:
        try:
            sock.sendall(HTTP2_PREFACE)
            header = b""
            while len(header) < 9:
                chunk = sock.recv(9 - len(header))
                if not chunk:
                    return False
                header += chunk
        except OSError:
            return False
    return header[3] == SETTINGS_FRAME


def _tls_context(ca: Optional[str], cert: Optional[str], key: Optional[str], verify: bool) -> ssl.SSLContext:
    context = ssl.SSLContext(ssl.PROTOCOL_TLS_CLIENT)
    context.set_alpn_protocols(["h2"])
    if not verify:
        context.check_hostname = False
        context.verify_mode = ssl.CERT_NONE
        return context
    if ca:
        context.load_verify_locations(cafile=ca)
    else:
        context.load_default_certs()
    if cert:
        context.load_cert_chain(cert, key)
    return context


def _handshake(target, context: ssl.SSLContext, timeout_s: float):
    """(outcome, detail): 'accepted', 'closed after handshake', 'verify', 'not tls', 'alert',
    'closed', 'unreachable' or 'other'."""
    sock = _connect(target, timeout_s)
    if sock is None:
        return "unreachable", ""
    try:
        with context.wrap_socket(sock, server_hostname=target[0]) as tls:
            try:
                tls.sendall(HTTP2_PREFACE)
                # TLS 1.3: the server judges the client's certificate after the handshake, so its
                # refusal comes with the first read.
                return ("accepted", "") if tls.recv(9) else ("closed after handshake", "")
            except (ssl.SSLError, OSError) as error:
                reason = getattr(error, "reason", None) or ""
                if "ALERT" in reason:
                    return "alert", reason
                return "closed after handshake", str(error)
    except ssl.SSLCertVerificationError as error:
        return "verify", error.verify_message or str(error)
    except ssl.SSLError as error:
        reason = error.reason or ""
        if reason in NOT_TLS_REASONS:
            return "not tls", reason
        if "ALERT" in reason:
            return "alert", reason
        return "closed" if isinstance(error, ssl.SSLEOFError) else "other", str(error)
    except OSError as error:
        return "closed", str(error)
    finally:
        sock.close()


def probe(address: str, use_tls: bool, ca: Optional[str] = None, cert: Optional[str] = None,
          key: Optional[str] = None, timeout_s: float = 2.0) -> Tuple[str, str]:
    """(problem, detail) of one probe connection to `address` with these TLS settings."""
    target = split_address(address)
    if target is None:
        return UNKNOWN, "not a TCP address"
    if not use_tls:
        answer = _answers_http2(target, timeout_s)
        if answer is None:
            return UNREACHABLE, ""
        if answer:
            return NONE, ""
        outcome, detail = _handshake(target, _tls_context(None, None, None, verify=False), timeout_s)
        if outcome in ("accepted", "closed after handshake", "alert"):
            return SERVER_SPEAKS_TLS, detail
        return UNKNOWN, detail
    outcome, detail = _handshake(target, _tls_context(ca, cert, key, verify=True), timeout_s)
    if outcome == "unreachable":
        return UNREACHABLE, ""
    if outcome == "accepted":
        return NONE, ""
    if outcome == "verify":
        return SERVER_NOT_TRUSTED, detail
    if outcome == "not tls":
        return SERVER_SPEAKS_PLAINTEXT, detail
    if outcome in ("alert", "closed after handshake"):
        # A gRPC server closes without an alert on a certificate it does not get or accept.
        detail = detail or "it closed the connection right after the handshake"
        return (CLIENT_CERTIFICATE_REFUSED if cert else CLIENT_CERTIFICATE_NEEDED), detail
    if _answers_http2(target, timeout_s):  # a plaintext server may close on a ClientHello at once
        return SERVER_SPEAKS_PLAINTEXT, ""
    return UNKNOWN, detail


def explain(problem: str, detail: str) -> str:
    """A sentence saying what is wrong and which flag fixes it; empty for NONE and UNREACHABLE."""
    sentences = {
        SERVER_SPEAKS_TLS: "the server speaks TLS and this client spoke plaintext: pass --tls-ca with the CA "
                           "of rivetd's --tls-cert (and --tls-cert and --tls-key if it requires client "
                           "certificates)",
        SERVER_SPEAKS_PLAINTEXT: "the server speaks plaintext (no TLS) and this client spoke TLS: leave out "
                                 "--tls-ca, --tls-cert, --tls-key and --tls",
        SERVER_NOT_TRUSTED: "the server's certificate does not verify against --tls-ca: pass the CA that "
                            "signed rivetd's --tls-cert, for this address",
        CLIENT_CERTIFICATE_NEEDED: "the server requires a client certificate (mutual TLS): pass --tls-cert "
                                   "and --tls-key of a certificate signed by the CA of rivetd's --tls-client-ca",
        CLIENT_CERTIFICATE_REFUSED: "the server refused this client certificate: it must be signed by the CA "
                                    "of rivetd's --tls-client-ca, be current and allow client authentication",
    }
    sentence = sentences.get(problem, "")
    if not sentence:
        return ""
    return f"{sentence} (TLS: {detail})" if detail else sentence
