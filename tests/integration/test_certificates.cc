#include "tests/integration/test_certificates.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>

#include "tests/integration/server_process.h"

namespace rivet::testing {
namespace {

// The openssl program, found on PATH (RunCommand runs a path, not a shell).
std::string OpenSslPath() {
  const char* path = std::getenv("PATH");
  std::string folders = path != nullptr ? path : "/usr/bin:/bin";
  for (std::size_t start = 0; start <= folders.size();) {
    const std::size_t end = std::min(folders.find(':', start), folders.size());
    const std::filesystem::path candidate =
        std::filesystem::path(folders.substr(start, end - start)) / "openssl";
    if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
    start = end + 1;
  }
  return "openssl";
}

void OpenSsl(std::vector<std::string> args) {
  args.insert(args.begin(), OpenSslPath());
  const CommandResult result = RunCommand(args);
  ASSERT_EQ(result.exit_code, 0) << result.output;
}

const std::vector<std::string> kNewKey = {"-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
                                          "-nodes"};

}  // namespace

void MakeCa(const std::filesystem::path& dir, const std::string& name, const std::string& common_name) {
  std::vector<std::string> ca = {"req", "-x509"};
  ca.insert(ca.end(), kNewKey.begin(), kNewKey.end());
  ca.insert(ca.end(), {"-keyout", (dir / (name + ".key")).string(), "-out", (dir / (name + ".pem")).string(),
                       "-days", "2", "-subj", "/CN=" + common_name});
  OpenSsl(ca);
}

void MakeCertificates(const std::filesystem::path& dir, const std::vector<CertificateSpec>& certificates) {
  const auto path = [&](const std::string& name) { return (dir / name).string(); };
  for (const CertificateSpec& c : certificates) {
    std::ofstream(path(c.name + ".ext")) << c.extensions;
    std::vector<std::string> request = {"req"};
    request.insert(request.end(), kNewKey.begin(), kNewKey.end());
    request.insert(request.end(),
                   {"-keyout", path(c.name + ".key"), "-out", path(c.name + ".csr"), "-subj", c.subject});
    OpenSsl(request);
    OpenSsl({"x509", "-req", "-in", path(c.name + ".csr"), "-CA", path(c.issuer + ".pem"), "-CAkey",
             path(c.issuer + ".key"), "-CAcreateserial", "-out", path(c.name + ".pem"), "-days", "2",
             "-extfile", path(c.name + ".ext")});
  }
}

CertificateSpec LoopbackServerCertificate() {
  return {"server", "/CN=rivetd", "subjectAltName=IP:127.0.0.1\nextendedKeyUsage=serverAuth\n"};
}

}  // namespace rivet::testing
