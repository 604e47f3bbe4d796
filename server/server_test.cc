#include "server/server.h"

#include <gtest/gtest.h>

#include "grpc/health/v1/health.grpc.pb.h"
#include "rivet/v1/system.grpc.pb.h"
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
