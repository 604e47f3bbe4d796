// Roles over real mutual TLS: the built rivetd on a loopback port with a throw-away CA and client
// certificates made by openssl, a --policy file naming them, called by the client library and
// by the built rivetctl with each certificate. A reader's ActivateCalibration is refused, naming
// the admin role; an admin's is done, and its identity is stored with the calibration and read
// back. Also: rivetd refuses to listen beyond loopback without TLS, and a bad policy file.
// Skipped against an external server (RIVET_TEST_ADDRESS): it needs a rivetd of its own.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <regex>

#include "api/conversion.h"
#include "clients/cli/client.h"
#include "tests/integration/server_process.h"
#include "tests/integration/test_certificates.h"
#include "tests/sim_support.h"

namespace rivet::testing {
namespace {

namespace v1 = rivet::v1;

constexpr const char* kAdminEmail = "qa-lead@plant.example";

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// A CA, a server certificate for 127.0.0.1 and client certificates signed by it, in `dir`:
// NAME.pem and NAME.key each.
// Also (issue 23 item 4) a certificate with two CNs, each listed in the policy with another
// role, and one of another CA.
void MakeTestCertificates(const std::filesystem::path& dir) {
  MakeCa(dir, "ca", "rivet-test-ca");
  MakeCa(dir, "other-ca", "other-ca");
  MakeCertificates(
      dir, {
               LoopbackServerCertificate(),
               {"admin", "/CN=qa-lead-laptop",
                std::string("subjectAltName=email:") + kAdminEmail + "\nextendedKeyUsage=clientAuth\n"},
               {"operator", "/CN=line3-mes", "extendedKeyUsage=clientAuth\n"},
               {"reader", "/CN=quality-dashboard", "extendedKeyUsage=clientAuth\n"},
               {"visitor", "/CN=visitor", "extendedKeyUsage=clientAuth\n"},
               {"two-cns", "/CN=quality-dashboard/CN=line3-mes", "extendedKeyUsage=clientAuth\n"},
               {"stranger", "/CN=line3-mes", "extendedKeyUsage=clientAuth\n", "other-ca"},
           });
}

constexpr const char* kPolicy = R"({
  "version": 1,
  "default_role": "none",
  "identities": [
    {"email": "qa-lead@plant.example", "role": "admin", "comment": "the quality lead"},
    {"cn": "line3-mes", "role": "operator"},
    {"cn": "quality-dashboard", "role": "reader"}
  ]
})";

class AccessControlTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (const char* external = std::getenv("RIVET_TEST_ADDRESS"); external != nullptr && *external != '\0')
      return;
    dir_ = std::make_unique<TempDir>();
    MakeTestCertificates(dir_->path());
    if (HasFailure()) return;
    std::ofstream(Path("policy.json")) << kPolicy;
    server_ = std::make_unique<ServerProcess>(
        std::vector<std::string>{"--tls-cert", Path("server.pem"), "--tls-key", Path("server.key"),
                                 "--tls-client-ca", Path("ca.pem"), "--policy", Path("policy.json")},
        "", Options("reader"));
    frames_ = std::make_unique<CalibrationFrames>(RenderCalibrationFrames({}));
  }

  static void TearDownTestSuite() {
    server_.reset();
    dir_.reset();
  }

  void SetUp() override {
    if (!server_) GTEST_SKIP() << "starts a rivetd of its own, with mutual TLS";
  }

  static std::string Path(const std::string& name) { return (dir_->path() / name).string(); }

  // The client of the certificate `who`.
  static client::ClientOptions Options(const std::string& who) {
    client::ClientOptions options;
    options.address = server_ ? server_->address() : "";
    options.tls_ca_path = Path("ca.pem");
    options.tls_cert_path = Path(who + ".pem");
    options.tls_key_path = Path(who + ".key");
    options.timeout_s = 120.0;
    return options;
  }

  static grpc::Status Calibrate(const std::string& who, const std::string& device, bool activate,
                                v1::CalibrationRecord* record) {
    client::RivetClient client(Options(who));
    v1::CalibrateRequest request;
    request.set_device_id(device);
    request.set_pillars_image(std::string(frames_->pillars_png.begin(), frames_->pillars_png.end()));
    request.set_flat_image(std::string(frames_->flat_png.begin(), frames_->flat_png.end()));
    api::ToProto(frames_->target, request.mutable_target());
    request.set_activate(activate);
    return client.calibrations().Calibrate(client.NewContext().get(), request, record);
  }

  static grpc::Status Activate(const std::string& who, const std::string& device, int version,
                               v1::CalibrationRecord* record) {
    client::RivetClient client(Options(who));
    v1::ActivateCalibrationRequest request;
    request.set_device_id(device);
    request.set_version(version);
    return client.calibrations().ActivateCalibration(client.NewContext().get(), request, record);
  }

  static grpc::Status Get(const std::string& who, const std::string& device, int version,
                          v1::CalibrationRecord* record) {
    client::RivetClient client(Options(who));
    v1::GetCalibrationRequest request;
    request.set_device_id(device);
    request.set_version(version);
    return client.calibrations().GetCalibration(client.NewContext().get(), request, record);
  }

  static CommandResult Rivetctl(const std::string& who, std::vector<std::string> args) {
    const client::ClientOptions options = Options(who);
    args.insert(args.begin(), {(BinaryDir() / "rivetctl").string(), "--address", options.address, "--tls-ca",
                               options.tls_ca_path, "--tls-cert", options.tls_cert_path, "--tls-key",
                               options.tls_key_path});
    return RunCommand(args);
  }

  static std::unique_ptr<TempDir> dir_;
  static std::unique_ptr<ServerProcess> server_;
  static std::unique_ptr<CalibrationFrames> frames_;
};

std::unique_ptr<TempDir> AccessControlTest::dir_;
std::unique_ptr<ServerProcess> AccessControlTest::server_;
std::unique_ptr<CalibrationFrames> AccessControlTest::frames_;

TEST_F(AccessControlTest, ReadersActivationIsDeniedAndAdminsIsStoredWithItsIdentity) {
  const std::string device = "RH-ACL-1";
  const std::string admin = std::string("email:") + kAdminEmail;
  v1::CalibrationRecord first, second;
  ASSERT_TRUE(Calibrate("admin", device, true, &first).ok());
  EXPECT_EQ(first.created_by(), admin);
  EXPECT_EQ(first.activated_by(), admin);  // the first version is activated with its creation
  EXPECT_TRUE(first.has_activated_at());
  const grpc::Status stored = Calibrate("admin", device, false, &second);
  ASSERT_TRUE(stored.ok()) << stored.error_message();
  EXPECT_EQ(second.version(), 2);
  EXPECT_FALSE(second.active());
  EXPECT_EQ(second.created_by(), admin);
  EXPECT_EQ(second.activated_by(), "");  // never activated
  EXPECT_FALSE(second.has_activated_at());

  // The reader may not; the message names the RPC, the identity and the role required.
  v1::CalibrationRecord ignored;
  const grpc::Status denied = Activate("reader", device, 2, &ignored);
  EXPECT_EQ(denied.error_code(), grpc::StatusCode::PERMISSION_DENIED) << denied.error_message();
  EXPECT_TRUE(Contains(denied.error_message(), "ActivateCalibration requires the admin role"))
      << denied.error_message();
  EXPECT_TRUE(Contains(denied.error_message(), "cn:quality-dashboard has the reader role"))
      << denied.error_message();
  v1::CalibrationRecord active;
  ASSERT_TRUE(Get("reader", device, 0, &active).ok());
  EXPECT_EQ(active.version(), 1) << "a refused activation changed the active version";

  // Nor may the operator, whose certificate measures.
  EXPECT_EQ(Activate("operator", device, 2, &ignored).error_code(), grpc::StatusCode::PERMISSION_DENIED);
  const grpc::Status operator_calibrates = Calibrate("operator", device, true, &ignored);
  EXPECT_EQ(operator_calibrates.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_TRUE(Contains(operator_calibrates.error_message(), "Calibrate requires the admin role"));

  // The admin may, and who did it is stored: the reader reads it back, by version and in the list.
  v1::CalibrationRecord activated;
  const grpc::Status done = Activate("admin", device, 2, &activated);
  ASSERT_TRUE(done.ok()) << done.error_message();
  EXPECT_TRUE(activated.active());
  EXPECT_EQ(activated.activated_by(), admin);
  v1::CalibrationRecord read;
  ASSERT_TRUE(Get("reader", device, 0, &read).ok());
  EXPECT_EQ(read.version(), 2);
  EXPECT_EQ(read.created_by(), admin);
  EXPECT_EQ(read.activated_by(), admin);
  EXPECT_GE(read.activated_at().seconds(), read.created_at().seconds());

  client::RivetClient reader(Options("reader"));
  v1::ListCalibrationsRequest request;
  request.set_device_id(device);
  v1::ListCalibrationsResponse list;
  ASSERT_TRUE(reader.calibrations().ListCalibrations(reader.NewContext().get(), request, &list).ok());
  ASSERT_EQ(list.calibrations_size(), 2);
  for (const v1::CalibrationRecord& record : list.calibrations()) {
    EXPECT_EQ(record.created_by(), admin) << record.version();
    EXPECT_EQ(record.activated_by(), admin) << record.version();  // v1 was active before v2
  }
}

TEST_F(AccessControlTest, OperatorsPassTheCheckToMeasureAndReadersDoNot) {
  // An empty frame: INVALID_ARGUMENT once past the check, so nothing is measured or stored.
  v1::MeasureRequest request;
  v1::MeasurementContext* context = request.mutable_context();
  context->set_aircraft_serial("MSN-ACL");
  context->set_part_number("P-ACL");
  context->set_rivet_id("R1");
  context->set_device_id("RH-ACL-NONE");
  v1::MeasureResponse response;
  client::RivetClient operator_client(Options("operator"));
  const grpc::Status measured =
      operator_client.measurements().Measure(operator_client.NewContext().get(), request, &response);
  EXPECT_EQ(measured.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << measured.error_message();
  client::RivetClient reader(Options("reader"));
  const grpc::Status denied = reader.measurements().Measure(reader.NewContext().get(), request, &response);
  EXPECT_EQ(denied.error_code(), grpc::StatusCode::PERMISSION_DENIED) << denied.error_message();
  EXPECT_TRUE(Contains(denied.error_message(), "Measure requires the operator role"))
      << denied.error_message();
}

// Flagging an assignable cause moves the control limits: a reader's and an operator's flag are
// refused naming the admin role; an admin's passes the check (NOT_FOUND: no such result here).
TEST_F(AccessControlTest, OnlyAnAdminFlagsAnAssignableCause) {
  v1::FlagAssignableCauseRequest request;
  request.set_result_id("res-acl-none");
  request.set_reason("nosepiece worn");
  v1::AssignableCause response;
  for (const std::string who : {"reader", "operator"}) {
    client::RivetClient client(Options(who));
    const grpc::Status denied =
        client.statistics().FlagAssignableCause(client.NewContext().get(), request, &response);
    EXPECT_EQ(denied.error_code(), grpc::StatusCode::PERMISSION_DENIED)
        << who << ": " << denied.error_message();
    EXPECT_TRUE(Contains(denied.error_message(), "FlagAssignableCause requires the admin role"))
        << denied.error_message();
  }
  client::RivetClient admin(Options("admin"));
  const grpc::Status passed =
      admin.statistics().FlagAssignableCause(admin.NewContext().get(), request, &response);
  EXPECT_EQ(passed.error_code(), grpc::StatusCode::NOT_FOUND) << passed.error_message();
  const CommandResult refused = Rivetctl("reader", {"flag", "res-acl-none", "--reason", "x"});
  EXPECT_EQ(refused.exit_code, 5) << refused.output;  // refused by policy
}

TEST_F(AccessControlTest, AnUnlistedCertificateGetsTheDefaultRoleAndHealthStaysOpen) {
  client::RivetClient visitor(Options("visitor"));
  v1::ListPartsResponse parts;
  const grpc::Status denied = visitor.statistics().ListParts(visitor.NewContext().get(), {}, &parts);
  EXPECT_EQ(denied.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_TRUE(
      Contains(denied.error_message(), "ListParts requires the reader role; cn:visitor has the none role"))
      << denied.error_message();
  EXPECT_TRUE(Contains(denied.error_message(), "default_role is none")) << denied.error_message();
  grpc::health::v1::HealthCheckResponse health;
  ASSERT_TRUE(visitor.Health(&health).ok());
  EXPECT_EQ(health.status(), grpc::health::v1::HealthCheckResponse::SERVING);
}

// SIGHUP re-reads the policy file: a role granted in it holds for the next call, a broken file
// changes nothing (the previous policy stays), and the server keeps serving throughout.
TEST_F(AccessControlTest, SighupReloadsThePolicyAndABrokenFileChangesNothing) {
  client::RivetClient visitor(Options("visitor"));
  const auto visitor_may_read = [&] {
    v1::ListPartsResponse parts;
    return visitor.statistics().ListParts(visitor.NewContext().get(), {}, &parts).ok();
  };
  // Waits up to 10 s for the reload to be in force (the signal is handled on rivetd's own thread).
  const auto eventually = [&](bool want) {
    for (int i = 0; i < 100 && visitor_may_read() != want; ++i) ::usleep(100'000);
    return visitor_may_read() == want;
  };
  const auto rewrite_and_signal = [&](const std::string& text) {
    std::ofstream(Path("policy.json")) << text;
    ASSERT_EQ(::kill(server_->pid(), SIGHUP), 0);
  };
  ASSERT_FALSE(visitor_may_read());
  std::string granted = kPolicy;
  granted.replace(granted.find("  ]"), 3, R"(,  {"cn": "visitor", "role": "reader"}
  ])");
  rewrite_and_signal(granted);
  EXPECT_TRUE(eventually(true)) << "the visitor was not made reader by the reloaded policy:\n" << granted;

  rewrite_and_signal("{ this is not a policy");
  ::usleep(500'000);
  EXPECT_TRUE(visitor_may_read()) << "a broken policy file must leave the previous policy in force";

  rewrite_and_signal(kPolicy);  // as the other tests expect it
  EXPECT_TRUE(eventually(false));
  grpc::health::v1::HealthCheckResponse health;
  ASSERT_TRUE(visitor.Health(&health).ok());
  EXPECT_EQ(health.status(), grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST_F(AccessControlTest, OnlyAnAdminIsToldTheDatabasePath) {
  for (const auto& [who, shown] :
       {std::pair{"admin", true}, std::pair{"operator", false}, std::pair{"reader", false}}) {
    client::RivetClient client(Options(who));
    v1::ServerInfo info;
    ASSERT_TRUE(client.GetServerInfo(&info).ok()) << who;
    EXPECT_EQ(info.database_path(), shown ? server_->database_path() : "") << who;
    EXPECT_EQ(info.api_version(), "rivet.v1") << who;
    // Each is told who the server takes them for, and the role it gives them.
    EXPECT_EQ(info.caller_role(), who) << who;
    EXPECT_FALSE(info.caller_identity().empty()) << who;
    EXPECT_NE(info.caller_role_grounds().find(who), std::string::npos) << info.caller_role_grounds();
    EXPECT_EQ(info.caller_gateway(), "") << who;
  }
}

TEST_F(AccessControlTest, RivetctlShowsWhoCalibratedAndReportsARefusal) {
  const std::string device = "RH-ACL-CLI";
  v1::CalibrationRecord record;
  ASSERT_TRUE(Calibrate("admin", device, true, &record).ok());
  const CommandResult list = Rivetctl("reader", {"calibrations", "list", "--device", device});
  EXPECT_EQ(list.exit_code, 0) << list.output;
  EXPECT_TRUE(Contains(list.output, "created_by")) << list.output;
  EXPECT_TRUE(Contains(list.output, std::string("email:") + kAdminEmail)) << list.output;
  const CommandResult refused = Rivetctl("reader", {"calibrations", "activate", device, "1"});
  EXPECT_EQ(refused.exit_code, 5) << refused.output;  // refused by policy
  EXPECT_TRUE(Contains(refused.output, "ActivateCalibration requires the admin role")) << refused.output;
  const CommandResult activated = Rivetctl("admin", {"calibrations", "activate", device, "1"});
  EXPECT_EQ(activated.exit_code, 0) << activated.output;
  EXPECT_TRUE(Contains(activated.output, std::string("by email:") + kAdminEmail)) << activated.output;
}

// Issue 23 item 4: a subject with two CNs is refused before anything is read, naming both,
// although the policy lists each of them (as reader and as operator).
TEST_F(AccessControlTest, ACertificateWithTwoCnsIsRefusedNamingThem) {
  v1::CalibrationRecord ignored;
  const grpc::Status refused = Get("two-cns", "RH-ACL-NONE", 1, &ignored);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::UNAUTHENTICATED) << refused.error_message();
  EXPECT_TRUE(Contains(refused.error_message(), "2 CNs (quality-dashboard, line3-mes)"))
      << refused.error_message();
  const CommandResult cli = Rivetctl("two-cns", {"calibrations", "list"});
  EXPECT_EQ(cli.exit_code, 5) << cli.output;
  EXPECT_TRUE(Contains(cli.output, "issue the certificate with a single CN")) << cli.output;
}

// Issue 23 item 4: what gRPC reports as "UNAVAILABLE: Socket closed" (exit 3, retry later)
// rivetctl explains from a handshake of its own, with the exit code of the cause: 2 for TLS
// flags that do not fit the server, 5 for a certificate the server requires or refuses.
TEST_F(AccessControlTest, RivetctlExplainsEachTlsFailureWithItsExitCode) {
  struct Probe {
    std::string name;
    std::vector<std::string> tls_flags;
    int exit_code;
    std::string words;
  };
  const std::vector<Probe> probes = {
      {"plaintext to the TLS port", {}, 2, "the server speaks TLS and this client spoke plaintext"},
      {"no client certificate", {"--tls-ca", Path("ca.pem")}, 5, "the server requires a client certificate"},
      {"a certificate of another CA",
       {"--tls-ca", Path("ca.pem"), "--tls-cert", Path("stranger.pem"), "--tls-key", Path("stranger.key")},
       5,
       "it is issued by /CN=other-ca; the server accepts certificates of /CN=rivet-test-ca"},
      {"a --tls-ca that did not sign the server's certificate",
       {"--tls-ca", Path("other-ca.pem"), "--tls-cert", Path("reader.pem"), "--tls-key", Path("reader.key")},
       2,
       "the server's certificate does not verify against --tls-ca"},
  };
  // Issue 23: rivetctl's stderr carries its own message alone, none of gRPC core's lines
  // ("E1224 00:12:34.567890123 4711 ssl_transport_security.cc:1420] Handshake failed ...").
  const std::regex grpc_line(R"((^|\n)[EWID][0-9]{4} [0-9:.]+ +[0-9]+ [^ \n]+:[0-9]+\])");
  const auto expect_ours_alone = [&](const std::string& name, const std::string& output) {
    EXPECT_FALSE(std::regex_search(output, grpc_line)) << name << ": a gRPC core line in\n" << output;
    EXPECT_FALSE(Contains(output, "ssl_transport_security")) << name << ": " << output;
  };
  for (const Probe& probe : probes) {
    std::vector<std::string> args = {(BinaryDir() / "rivetctl").string(), "--address", server_->address()};
    args.insert(args.end(), probe.tls_flags.begin(), probe.tls_flags.end());
    args.push_back("health");
    const CommandResult result = RunCommand(args);
    EXPECT_EQ(result.exit_code, probe.exit_code) << probe.name << ": " << result.output;
    EXPECT_TRUE(Contains(result.output, probe.words)) << probe.name << ": " << result.output;
    expect_ours_alone(probe.name, result.output);
  }
  const ServerProcess plaintext;  // TLS to a plaintext port
  const CommandResult result = RunCommand({(BinaryDir() / "rivetctl").string(), "--address",
                                           plaintext.address(), "--tls-ca", Path("ca.pem"), "health"});
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_TRUE(Contains(result.output, "the server speaks plaintext (no TLS) and this client spoke TLS"))
      << result.output;
  expect_ours_alone("TLS to a plaintext port", result.output);
}

// rivetd's own checks of the access settings, before it serves anything.
CommandResult Rivetd(const std::vector<std::string>& args) {
  std::vector<std::string> argv = {(BinaryDir() / "rivetd").string()};
  argv.insert(argv.end(), args.begin(), args.end());
  return RunCommand(argv);
}

TEST(AccessSettings, RivetdRefusesEveryInterfaceWithoutTlsUnlessToldExplicitly) {
  const TempDir dir;
  const std::string database = (dir.path() / "rivet.db").string();
  for (const char* listen : {"0.0.0.0:50051", "[::]:50051", "rivet-head-3:50051"}) {
    const CommandResult result = Rivetd({"--listen", listen, "--database", database});
    EXPECT_EQ(result.exit_code, 2) << result.output;
    EXPECT_TRUE(Contains(result.output, "not a loopback address")) << result.output;
    EXPECT_TRUE(Contains(result.output, "--allow-insecure-remote")) << result.output;
  }
  EXPECT_FALSE(std::filesystem::exists(database)) << "a refused configuration opened the database";
}

TEST(AccessSettings, RivetdRefusesAPolicyWithoutClientCertificatesAndABadPolicy) {
  const TempDir dir;
  const std::string policy = (dir.path() / "policy.json").string();
  std::ofstream(policy)
      << R"({"version": 1, "default_role": "none", "identities": [{"cn": "a", "role": "boss"}]})";
  const CommandResult plaintext = Rivetd({"--listen", "127.0.0.1:0", "--policy", policy});
  EXPECT_EQ(plaintext.exit_code, 2) << plaintext.output;
  EXPECT_TRUE(Contains(plaintext.output, "--policy needs mutual TLS")) << plaintext.output;

  MakeTestCertificates(dir.path());
  ASSERT_FALSE(HasFailure());
  const auto path = [&](const char* name) { return (dir.path() / name).string(); };
  const CommandResult bad =
      Rivetd({"--listen", "127.0.0.1:0", "--database", path("rivet.db"), "--tls-cert", path("server.pem"),
              "--tls-key", path("server.key"), "--tls-client-ca", path("ca.pem"), "--policy", policy});
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_TRUE(Contains(bad.output, "identities[0].role: 'boss' is not a role")) << bad.output;
}

}  // namespace
}  // namespace rivet::testing
