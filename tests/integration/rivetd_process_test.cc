// The built rivetd binary on a loopback port, called over the network by the built rivetctl.
#include <gtest/gtest.h>

#include "tests/integration/server_process.h"

namespace rivet::testing {
namespace {

std::string Rivetctl() { return (BinaryDir() / "rivetctl").string(); }

TEST(RivetdProcess, HealthAndInfoOverLoopback) {
  ServerProcess server;
  const CommandResult health = RunCommand({Rivetctl(), "--address", server.address(), "health"});
  EXPECT_EQ(health.exit_code, 0) << health.output;
  EXPECT_NE(health.output.find("SERVING"), std::string::npos) << health.output;

  const CommandResult info = RunCommand({Rivetctl(), "--address", server.address(), "info"});
  EXPECT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find("api_version      rivet.v1"), std::string::npos) << info.output;
  EXPECT_NE(
      info.output.find("caller           anonymous@127.0.0.1\ncaller_role      admin (a caller on this host"),
      std::string::npos)
      << info.output;
  if (!server.external()) {
    EXPECT_EQ(server.Stop(), 0) << "rivetd did not stop cleanly on SIGTERM";
  }
}

TEST(RivetdProcess, UnreachableServerGivesExitCode3) {
  const std::string address = "127.0.0.1:" + std::to_string(FreeLoopbackPort());
  const CommandResult health = RunCommand({Rivetctl(), "--address", address, "--timeout", "1", "health"});
  EXPECT_EQ(health.exit_code, 3) << health.output;
}

TEST(RivetdProcess, BadConfigurationExitsWithMessage) {
  const CommandResult result = RunCommand({(BinaryDir() / "rivetd").string(), "--listen", "nowhere"});
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("--listen"), std::string::npos) << result.output;
}

}  // namespace
}  // namespace rivet::testing
