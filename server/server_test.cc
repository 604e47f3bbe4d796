#include "server/server.h"

#include <grpcpp/generic/generic_stub.h>
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <condition_variable>
#include <cstdlib>
#include <mutex>

#include "grpc/health/v1/health.grpc.pb.h"
#include "rivet/v1/system.grpc.pb.h"
#include "server/logging.h"
#include "server/version.h"
#include "tests/test_util.h"

namespace rivet::server {
namespace {

ServerConfig TestConfig(const rivet::testing::TempDir& dir) {
  ServerConfig config;
  config.listen_address = "127.0.0.1:0";
  config.database_path = (dir.path() / "db" / "rivet.db").string();
  return config;
}

TEST(ServerConfig, DefaultsAreValidAndLoopback) {
  const ServerConfig config;
  EXPECT_EQ(config.Check(), "");
  EXPECT_EQ(config.listen_address.rfind("127.0.0.1:", 0), 0u);
}

TEST(ServerConfig, ChecksNameTheSetting) {
  ServerConfig config;
  config.listen_address = "nowhere";
  EXPECT_NE(config.Check().find("--listen"), std::string::npos);
  config = ServerConfig{};
  config.tls_cert_path = "/nonexistent/cert.pem";
  EXPECT_NE(config.Check().find("--tls-key"), std::string::npos);
  config.tls_key_path = "/nonexistent/key.pem";
  EXPECT_NE(config.Check().find("does not exist"), std::string::npos);
  config = ServerConfig{};
  config.max_message_mib = 0;
  EXPECT_NE(config.Check().find("--max-message-mib"), std::string::npos);
  config = ServerConfig{};
  config.log_format = "xml";
  EXPECT_NE(config.Check().find("--log-format"), std::string::npos);
}

TEST(ServerConfig, TheDefaultToleranceFollowsTheCoresRule) {
  ServerConfig config;
  config.default_tolerance_um = 5000.0;  // accepted before, while every Measure refused it
  const std::string problem = config.Check();
  EXPECT_NE(problem.find("--default-tolerance-um"), std::string::npos) << problem;
  EXPECT_NE(problem.find("1000"), std::string::npos) << problem;
  config.default_tolerance_um = 1000.0;
  EXPECT_EQ(config.Check(), "");
}

TEST(Logging, ControlCharactersAreEscapedAndLongMessagesCut) {
  for (const char* format : {"text", "json"}) {
    ConfigureLogging("info", format);
    ::testing::internal::CaptureStderr();
    spdlog::info("rivet={} token={}", "R1\r\n2026-01-01T00:00:00Z INFO forged\x1b[2J",
                 std::string(10000, 'f'));
    const std::string line = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(std::count(line.begin(), line.end(), '\n'), 1) << format << ": " << line;
    EXPECT_EQ(line.find('\r'), std::string::npos) << format;
    EXPECT_EQ(line.find('\x1b'), std::string::npos) << format;
    EXPECT_NE(line.find("bytes cut"), std::string::npos) << format;
    EXPECT_LT(line.size(), 4500u) << format;
  }
  ConfigureLogging("info", "text");
}

// Issue 23 item 3: of each source, 5 lines a window are written, the rest counted; a window
// ends with one summary of what it left out, and the next one writes again.
TEST(LineCollapser, WritesTheFirstLinesOfASourceAndCountsTheRest) {
  using Clock = LineCollapser::Clock;
  LineCollapser collapser(5, std::chrono::seconds(10));
  const Clock::time_point start{};
  int written = 0;
  for (int i = 0; i < 200; ++i)
    written += collapser.Admit("tls.cc:1", "failed " + std::to_string(i), start) ? 1 : 0;
  EXPECT_EQ(written, 5);
  EXPECT_TRUE(collapser.Admit("other.cc:2", "another source", start));        // counted apart
  EXPECT_TRUE(collapser.TakeEnded(start + std::chrono::seconds(9)).empty());  // the window runs on
  const std::vector<LineCollapser::Summary> ended = collapser.TakeEnded(start + std::chrono::seconds(10));
  ASSERT_EQ(ended.size(), 1u);  // other.cc:2 left nothing out
  EXPECT_EQ(ended[0].source, "tls.cc:1");
  EXPECT_EQ(ended[0].left_out, 195);
  EXPECT_EQ(ended[0].last_message, "failed 199");
  EXPECT_TRUE(collapser.Admit("tls.cc:1", "a new window", start + std::chrono::seconds(11)));
  EXPECT_TRUE(collapser.TakeEnded(Clock::time_point::max()).empty());  // nothing left out since
}

TEST(RivetServer, AMalformedRequestIsInvalidArgumentNamingTheMethod) {
  const rivet::testing::TempDir dir;
  RivetServer server(TestConfig(dir));
  grpc::GenericStub stub(server.InProcessChannel());
  grpc::ClientContext context;
  const std::string garbage = "\xff\xff\xff\xff\x0f not a protobuf";
  grpc::Slice slice(garbage);
  const grpc::ByteBuffer request(&slice, 1);
  grpc::ByteBuffer response;
  std::mutex mutex;
  std::condition_variable done_cv;
  bool done = false;
  grpc::Status status;
  stub.UnaryCall(&context, "/rivet.v1.MeasurementService/Measure", grpc::StubOptions(), &request, &response,
                 [&](grpc::Status s) {
                   const std::lock_guard lock(mutex);
                   status = std::move(s);
                   done = true;
                   done_cv.notify_all();
                 });
  std::unique_lock lock(mutex);
  done_cv.wait(lock, [&] { return done; });
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
  EXPECT_NE(status.error_message().find("MeasurementService/Measure"), std::string::npos)
      << status.error_message();
}

TEST(RivetServer, ABadTlsKeyIsNamedNotTakenForAnAddressInUse) {
  const rivet::testing::TempDir dir;
  const std::string cert = (dir.path() / "server.pem").string();
  const std::string key = (dir.path() / "server.key").string();
  const std::string other_key = (dir.path() / "other.key").string();
  const std::string openssl =
      "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=localhost -keyout " + key + " -out " +
      cert + " 2>/dev/null && openssl genrsa -out " + other_key + " 2048 2>/dev/null";
  ASSERT_EQ(std::system(openssl.c_str()), 0) << "openssl (docker/packages.txt) is needed";
  ServerConfig config = TestConfig(dir);
  config.tls_cert_path = cert;
  config.tls_key_path = other_key;
  try {
    RivetServer server(config);
    ADD_FAILURE() << "a key of another certificate was accepted";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("is not the key of the certificate"), std::string::npos)
        << error.what();
  }
  config.tls_key_path = cert;  // a certificate where the key should be
  try {
    RivetServer server(config);
    ADD_FAILURE() << "a file without a key was accepted";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("holds no PEM private key"), std::string::npos) << error.what();
  }
  config.tls_key_path = key;
  RivetServer server(config);  // the matching pair serves
  EXPECT_GT(server.port(), 0);
}

TEST(RivetServer, ServesInfoAndHealthInProcess) {
  const rivet::testing::TempDir dir;
  RivetServer server(TestConfig(dir));
  EXPECT_GT(server.port(), 0);
  auto channel = server.InProcessChannel();

  auto system = rivet::v1::SystemService::NewStub(channel);
  grpc::ClientContext info_context;
  rivet::v1::ServerInfo info;
  ASSERT_TRUE(system->GetServerInfo(&info_context, {}, &info).ok());
  EXPECT_EQ(info.software_version(), kSoftwareVersion);
  EXPECT_EQ(info.api_version(), "rivet.v1");
  EXPECT_EQ(info.database_path(), TestConfig(dir).database_path);

  auto health = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext health_context;
  grpc::health::v1::HealthCheckResponse response;
  ASSERT_TRUE(health->Check(&health_context, {}, &response).ok());
  EXPECT_EQ(response.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_TRUE(std::filesystem::exists(TestConfig(dir).database_path));
}

TEST(RivetServer, RefusesAnAddressInUse) {
  const rivet::testing::TempDir dir;
  RivetServer first(TestConfig(dir));
  ServerConfig second_config = TestConfig(dir);
  second_config.listen_address = "127.0.0.1:" + std::to_string(first.port());
  EXPECT_THROW(RivetServer second(second_config), std::runtime_error);
}

}  // namespace
}  // namespace rivet::server
