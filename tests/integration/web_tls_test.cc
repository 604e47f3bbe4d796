// rivetweb over TLS, as a plant without a trusted network runs it: HTTPS with browser (client)
// certificates of the plant's CA, and rivetweb itself a client of rivetd's mutual TLS, listed in
// rivetd's policy as a reader and a gateway. Each browser certificate is what rivetd's policy
// says it is: rivetweb forwards its names, rivetd gives them their role. No certificate, or one of
// another CA: no data (the handshake is refused); a reader cannot measure, an operator can.
#include <gtest/gtest.h>

#include <signal.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>

#include "server/auth/forwarded.h"
#include "tests/integration/server_process.h"
#include "tests/integration/test_certificates.h"
#include "tests/integration/web_process.h"
#include "tests/integration/web_records.h"

namespace rivet::testing {
namespace {

using nlohmann::json;

constexpr const char* kPolicy = R"({
  "version": 1,
  "default_role": "none",
  "identities": [
    {"cn": "rivetweb", "role": "reader", "gateway": true, "comment": "the web view"},
    {"cn": "qa-engineer", "role": "reader"},
    {"cn": "line-operator", "role": "operator"},
    {"cn": "qa-lead", "role": "admin"}
  ]
})";

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

class WebTls : public ::testing::Test {
 protected:
  void SetUp() override {
    // A refused handshake closes the socket under the client's TLS write: no SIGPIPE for the test.
    ::signal(SIGPIPE, SIG_IGN);
    MakeCa(dir_.path(), "ca", "rivet-test-ca");
    MakeCa(dir_.path(), "other-ca", "other-ca");
    const std::string client_auth = "extendedKeyUsage=clientAuth\n";
    MakeCertificates(dir_.path(), {LoopbackServerCertificate(),
                                   {"rivetweb", "/CN=rivetweb", client_auth},
                                   {"engineer", "/CN=qa-engineer", client_auth},
                                   {"operator", "/CN=line-operator", client_auth},
                                   {"lead", "/CN=qa-lead", client_auth},
                                   {"visitor", "/CN=visitor", client_auth},
                                   {"stranger", "/CN=qa-engineer", client_auth, "other-ca"}});
    ASSERT_FALSE(HasFailure());
    std::ofstream(Path("policy.json")) << kPolicy;
    server_ = std::make_unique<ServerProcess>(
        std::vector<std::string>{"--tls-cert", Path("server.pem"), "--tls-key", Path("server.key"),
                                 "--tls-client-ca", Path("ca.pem"), "--policy", Path("policy.json"),
                                 "--log-level", "info"},
        "", Identity("rivetweb", ""), Path("rivetd.log"));
    web_ = std::make_unique<WebProcess>(
        server_->address(),
        std::vector<std::string>{"--rivetd-tls-ca", Path("ca.pem"), "--rivetd-tls-cert", Path("rivetweb.pem"),
                                 "--rivetd-tls-key", Path("rivetweb.key"), "--tls-cert", Path("server.pem"),
                                 "--tls-key", Path("server.key"), "--tls-client-ca", Path("ca.pem")});
  }

  std::string Path(const std::string& name) const { return (dir_.path() / name).string(); }

  // A gRPC client of rivetd with the certificate `who` (rivetweb's, the lead's, ...).
  client::ClientOptions Identity(const std::string& who, const std::string& address) const {
    client::ClientOptions options;
    options.address = address;
    options.tls_ca_path = Path("ca.pem");
    options.tls_cert_path = Path(who + ".pem");
    options.tls_key_path = Path(who + ".key");
    options.timeout_s = 120.0;
    return options;
  }

  // An HTTPS client of rivetweb with the certificate `who` ("": none), verifying rivetweb's.
  std::unique_ptr<httplib::SSLClient> Browser(const std::string& who) const {
    std::unique_ptr<httplib::SSLClient> client =
        who.empty() ? std::make_unique<httplib::SSLClient>(web_->host(), web_->port())
                    : std::make_unique<httplib::SSLClient>(web_->host(), web_->port(), Path(who + ".pem"),
                                                           Path(who + ".key"));
    client->set_ca_cert_path(Path("ca.pem").c_str());
    client->enable_server_certificate_verification(true);
    client->set_connection_timeout(10, 0);
    client->set_read_timeout(120, 0);  // a measurement: seconds on a loaded machine
    return client;
  }

  httplib::Result Get(const std::string& who, const std::string& path) const {
    return Browser(who)->Get(path.c_str());
  }

  // POST /api/v1/measurements?`query` with the frame as the body, as `who`.
  httplib::Result Measure(const std::string& who, const std::string& query,
                          const std::vector<std::uint8_t>& png) {
    const std::string path = "/api/v1/measurements?" + query;
    return Browser(who)->Post(path.c_str(), std::string(png.begin(), png.end()), "image/png");
  }

  // The results of `part` as rivetd holds them, read directly with the lead's certificate.
  int StoredCount(const std::string& part) const {
    client::RivetClient lead(Identity("lead", server_->address()));
    rivet::v1::ListMeasurementsRequest request;
    request.mutable_filter()->set_part_number(part);
    rivet::v1::ListMeasurementsResponse response;
    const grpc::Status status =
        lead.measurements().ListMeasurements(lead.NewContext().get(), request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response.records_size();
  }

  TempDir dir_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<WebProcess> web_;
};

std::string ErrorMessage(const httplib::Result& result) {
  return json::parse(result->body).at("error").at("message").get<std::string>();
}

TEST_F(WebTls, EachBrowserCertificateGetsItsRoleAndNoCertificateGetsNothing) {
  EXPECT_EQ(web_->url().rfind("https://", 0), 0u) << web_->url();
  const httplib::Result engineer = Get("engineer", "/api/v1/parts");
  ASSERT_TRUE(engineer) << httplib::to_string(engineer.error());
  EXPECT_EQ(engineer->status, 200) << engineer->body;  // a reader of the policy reads
  EXPECT_EQ(engineer->body, R"({"parts":[]})");
  const httplib::Result page = Get("engineer", "/");
  ASSERT_TRUE(page);
  EXPECT_NE(page->body.find("/static/app.js"), std::string::npos);

  // A certificate of the CA that the policy does not list: default_role none, no data.
  const httplib::Result visitor = Get("visitor", "/api/v1/parts");
  ASSERT_TRUE(visitor) << httplib::to_string(visitor.error());
  EXPECT_EQ(visitor->status, 403) << visitor->body;
  EXPECT_TRUE(Contains(ErrorMessage(visitor),
                       "ListParts requires the reader role; cn:visitor via cn:rivetweb has "
                       "the none role"))
      << visitor->body;

  // No identity, no data: the handshake itself is refused.
  const httplib::Result anonymous = Get("", "/api/v1/parts");
  EXPECT_FALSE(anonymous) << anonymous->status << " " << anonymous->body;
  const httplib::Result stranger = Get("stranger", "/api/v1/parts");
  EXPECT_FALSE(stranger) << stranger->status << " " << stranger->body;
  httplib::Client plaintext(web_->host(), web_->port());
  const httplib::Result plain = plaintext.Get("/api/v1/parts");
  EXPECT_TRUE(!plain || plain->status != 200);
}

// GET /api/v1/server tells each browser whom rivetd takes it for and the role rivetd gives it
// (the pages show it): the lead, an admin of the policy, holds operator through the gateway.
TEST_F(WebTls, EachBrowserIsToldWhomRivetdTakesItForAndItsRole) {
  for (const auto& [who, name, role] : {std::tuple{"engineer", "cn:qa-engineer", "reader"},
                                        {"operator", "cn:line-operator", "operator"},
                                        {"lead", "cn:qa-lead", "operator"}}) {
    const httplib::Result result = Get(who, "/api/v1/server");
    ASSERT_TRUE(result) << httplib::to_string(result.error());
    ASSERT_EQ(result->status, 200) << result->body;
    const json info = json::parse(result->body);
    EXPECT_EQ(info.at("callerIdentity"), std::string(name) + " via cn:rivetweb") << who;
    EXPECT_EQ(info.at("callerRole"), role) << who;
    EXPECT_EQ(info.at("callerGateway"), "cn:rivetweb") << who;
    EXPECT_TRUE(
        Contains(info.at("callerRoleGrounds").get<std::string>(), "forwarded by the gateway cn:rivetweb"))
        << result->body;
    EXPECT_EQ(info.value("databasePath", ""), "") << who;  // an admin's only
  }
  const json lead = json::parse(Get("lead", "/api/v1/server")->body);
  EXPECT_TRUE(Contains(lead.at("callerRoleGrounds").get<std::string>(), "at most the operator role"))
      << lead.dump();
}

TEST_F(WebTls, AReaderCannotMeasureAnOperatorCanAndABadRequestStoresNothing) {
  const std::string device = "SIM-WEB-TLS";
  {
    client::RivetClient lead(Identity("lead", server_->address()));
    ASSERT_NO_FATAL_FAILURE(CalibrateWebDevice(lead, device));
  }
  const std::vector<std::uint8_t> frame = FlushFramePng();
  const std::string part = "P-WEB-TLS";
  const std::string fields = "part=" + part + "&serial=MSN0421&device=" + device +
                             "&station=ST1&part_x_mm=12.5&part_y_mm=40&tolerance_um=100&simulated=true";

  const httplib::Result reader = Measure("engineer", fields + "&rivet=R01", frame);
  ASSERT_TRUE(reader) << httplib::to_string(reader.error());
  EXPECT_EQ(reader->status, 403) << reader->body;
  EXPECT_TRUE(Contains(ErrorMessage(reader),
                       "Measure requires the operator role; cn:qa-engineer via cn:rivetweb "
                       "has the reader role"))
      << reader->body;
  EXPECT_EQ(StoredCount(part), 0);

  // rivetd's own messages for what is wrong, and nothing stored.
  const httplib::Result no_rivet = Measure("operator", fields, frame);
  ASSERT_TRUE(no_rivet);
  EXPECT_EQ(no_rivet->status, 400) << no_rivet->body;
  EXPECT_TRUE(Contains(ErrorMessage(no_rivet), "context.rivet_id is required")) << no_rivet->body;
  const httplib::Result not_png = Measure("operator", fields + "&rivet=R01", {'n', 'o', 't'});
  ASSERT_TRUE(not_png);
  EXPECT_EQ(not_png->status, 400) << not_png->body;
  EXPECT_EQ(StoredCount(part), 0);

  const httplib::Result measured = Measure("operator", fields + "&rivet=R01&request_id=web-tls-1", frame);
  ASSERT_TRUE(measured);
  ASSERT_EQ(measured->status, 201) << measured->body;
  const json response = json::parse(measured->body);
  const std::string id = response.at("record").at("resultId");
  EXPECT_EQ(measured->get_header_value("Location"), "/api/v1/measurements/" + id);
  EXPECT_EQ(response.at("replayed"), false);
  EXPECT_EQ(response.at("record").at("context").at("partXMm"), 12.5);
  EXPECT_EQ(StoredCount(part), 1);
  // rivetd's log says who measured, and through which gateway.
  std::stringstream log;
  log << std::ifstream(Path("rivetd.log")).rdbuf();
  EXPECT_TRUE(Contains(log.str(),
                       "access rpc=Measure by='cn:line-operator via cn:rivetweb' gateway='cn:rivetweb' "
                       "role=operator"))
      << log.str().substr(0, 4000);
  // The stored result, through the JSON reads, for the reader.
  const httplib::Result read = Get("engineer", "/api/v1/measurements/" + id + "?points=true");
  ASSERT_TRUE(read);
  ASSERT_EQ(read->status, 200) << read->body.substr(0, 2000);
  EXPECT_TRUE(json::parse(read->body) == response.at("record"));  // the record is too long to print
  const httplib::Result listed = Get("engineer", "/api/v1/measurements?part=" + part);
  ASSERT_TRUE(listed);
  EXPECT_EQ(json::parse(listed->body).at("records").at(0).at("resultId"), id) << listed->body;
  // The same request_id again: the stored result, nothing stored twice.
  const httplib::Result replay = Measure("operator", fields + "&rivet=R01&request_id=web-tls-1", frame);
  ASSERT_TRUE(replay);
  EXPECT_EQ(replay->status, 200) << replay->body;
  EXPECT_EQ(json::parse(replay->body).at("replayed"), true);
  EXPECT_EQ(StoredCount(part), 1);
}

TEST_F(WebTls, AForwardedIdentityFromANonGatewayIsRefusedByRivetd) {
  // The engineer's own certificate (a reader, no gateway) claiming to speak for the quality lead.
  client::RivetClient engineer(Identity("engineer", server_->address()));
  std::unique_ptr<grpc::ClientContext> context = engineer.NewContext();
  context->AddMetadata(server::kForwardedNameKey, "cn:qa-lead");
  rivet::v1::ListPartsResponse parts;
  const grpc::Status forged = engineer.statistics().ListParts(context.get(), {}, &parts);
  EXPECT_EQ(forged.error_code(), grpc::StatusCode::PERMISSION_DENIED) << forged.error_message();
  EXPECT_TRUE(Contains(forged.error_message(), "cn:qa-lead (forwarded by cn:qa-engineer)"))
      << forged.error_message();
  EXPECT_TRUE(Contains(forged.error_message(), "\"gateway\": true")) << forged.error_message();
  // Without the claim the same certificate reads, as itself.
  EXPECT_TRUE(engineer.statistics().ListParts(engineer.NewContext().get(), {}, &parts).ok());

  // The gateway itself may forward the lead, but not as admin: nothing that changes calibrations.
  client::RivetClient gateway(Identity("rivetweb", server_->address()));
  context = gateway.NewContext();
  context->AddMetadata(server::kForwardedNameKey, "cn:qa-lead");
  rivet::v1::ActivateCalibrationRequest activate;
  activate.set_device_id("RH-0001");
  activate.set_version(1);
  rivet::v1::CalibrationRecord record;
  const grpc::Status capped = gateway.calibrations().ActivateCalibration(context.get(), activate, &record);
  EXPECT_EQ(capped.error_code(), grpc::StatusCode::PERMISSION_DENIED) << capped.error_message();
  EXPECT_TRUE(Contains(capped.error_message(), "at most the operator role")) << capped.error_message();
  // And a value that is no name is refused as such.
  context = gateway.NewContext();
  context->AddMetadata(server::kForwardedNameKey, "qa-lead");
  const grpc::Status malformed = gateway.statistics().ListParts(context.get(), {}, &parts);
  EXPECT_EQ(malformed.error_code(), grpc::StatusCode::UNAUTHENTICATED) << malformed.error_message();
}

TEST_F(WebTls, RivetwebHoldsTheReaderRoleOnly) {
  // rivetweb's own certificate, as rivetd sees it: it reads, and it may not measure.
  client::RivetClient client(Identity("rivetweb", server_->address()));
  rivet::v1::ListPartsResponse parts;
  EXPECT_TRUE(client.statistics().ListParts(client.NewContext().get(), {}, &parts).ok());
  rivet::v1::MeasureRequest request;
  request.mutable_context()->set_device_id("RH-0001");
  rivet::v1::MeasureResponse response;
  const grpc::Status measure = client.measurements().Measure(client.NewContext().get(), request, &response);
  EXPECT_EQ(measure.error_code(), grpc::StatusCode::PERMISSION_DENIED) << measure.error_message();
  // Nothing but Measure writes through rivetweb.
  const httplib::Result put = Browser("operator")->Put("/api/v1/measurements", "frame", "image/png");
  ASSERT_TRUE(put) << httplib::to_string(put.error());
  EXPECT_EQ(put->status, 405);
}

}  // namespace
}  // namespace rivet::testing
