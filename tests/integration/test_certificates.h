#pragma once
// Throw-away certificates for the tests over real TLS, made by the openssl program (P-256 keys,
// valid two days): a CA, and certificates signed by it. Files NAME.pem and NAME.key in a folder.
#include <filesystem>
#include <string>
#include <vector>

namespace rivet::testing {

struct CertificateSpec {
  std::string name;        // the files' name: NAME.pem, NAME.key
  std::string subject;     // openssl's form, e.g. "/CN=line3-mes" (two CNs: "/CN=a/CN=b")
  std::string extensions;  // x509v3 lines, e.g. "subjectAltName=IP:127.0.0.1\nextendedKeyUsage=serverAuth\n"
  std::string issuer = "ca";  // the CA that signs it (made by MakeCa)
};

// A self-signed CA `name` (NAME.pem, NAME.key) with the subject CN `common_name`.
void MakeCa(const std::filesystem::path& dir, const std::string& name, const std::string& common_name);
// Each certificate, signed by its issuer (which must be made first). Fails the test (gtest
// ASSERT) when openssl does.
void MakeCertificates(const std::filesystem::path& dir, const std::vector<CertificateSpec>& certificates);
// A server certificate for 127.0.0.1 (server.pem, server.key), signed by "ca".
CertificateSpec LoopbackServerCertificate();

}  // namespace rivet::testing
