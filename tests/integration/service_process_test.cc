// rivetd's services end to end: the built rivetd on a loopback port with a temporary database,
// driven by the built rivetctl over the network, the way a quality engineer or a script would.
// With RIVET_TEST_ADDRESS set (the compose `integration` service) the same tests run against
// that server; every test then works under its own unique device, serial and part.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/sim/calibration_set.h"
#include "tests/integration/server_process.h"
#include "tests/sim_support.h"

namespace rivet::testing {
namespace {

std::string Rivetctl() { return (BinaryDir() / "rivetctl").string(); }

void WriteBytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// Frames rendered once for the whole test binary, written to files as a client would have them.
struct FrameFiles {
  TempDir dir;
  std::string pillars, flat, target, nominal, proud150;
  FrameFiles() {
    const CalibrationFrames calibration = RenderCalibrationFrames({});
    pillars = (dir.path() / "pillars.png").string();
    flat = (dir.path() / "flat.png").string();
    target = (dir.path() / "target.json").string();
    nominal = (dir.path() / "nominal.png").string();
    proud150 = (dir.path() / "proud_150.png").string();
    WriteBytes(pillars, calibration.pillars_png);
    WriteBytes(flat, calibration.flat_png);
    std::ofstream(target) << sim::TargetSpecJson(sim::CalibrationSetSpec{}.target).dump();
    WriteBytes(nominal, RenderPresetPng("nominal"));
    WriteBytes(proud150, RenderPresetPng("proud_150"));
  }
};

const FrameFiles& Files() {
  static const FrameFiles files;
  return files;
}

// Names no other run against the same server uses.
std::string Unique(const std::string& stem) {
  static const std::string run =
      std::to_string(::getpid()) + "-" +
      std::to_string(std::chrono::system_clock::now().time_since_epoch().count() % 1000000007);
  return stem + "-" + run;
}

class ServiceProcessTest : public ::testing::Test {
 protected:
  CommandResult Ctl(const std::string& address, std::vector<std::string> args, bool with_stderr = true) {
    args.insert(args.begin(), {Rivetctl(), "--address", address});
    return RunCommand(args, with_stderr);
  }

  void CalibrateDevice(const std::string& address, const std::string& device) {
    const CommandResult result =
        Ctl(address, {"calibrate", "--pillars", Files().pillars, "--flat", Files().flat, "--target",
                      Files().target, "--device-id", device});
    ASSERT_EQ(result.exit_code, 0) << result.output;
    ASSERT_NE(result.output.find("calibration v1, active"), std::string::npos) << result.output;
  }

  std::vector<std::string> Context(const std::string& device, const std::string& serial,
                                   const std::string& part, const std::string& rivet) {
    return {"--device", device, "--serial", serial, "--part", part, "--rivet", rivet};
  }

  CommandResult MeasureFile(const std::string& address, const std::vector<std::string>& context,
                            const std::string& file, const std::string& request_id = "") {
    std::vector<std::string> args = {"measure"};
    args.insert(args.end(), context.begin(), context.end());
    if (!request_id.empty()) args.insert(args.end(), {"--request-id", request_id});
    args.push_back(file);
    return Ctl(address, args);
  }
};

TEST_F(ServiceProcessTest, CalibrateMeasureRetryHistoryAndStatistics) {
  ServerProcess server;
  const std::string device = Unique("RH"), serial = Unique("MSN"), part = Unique("P");
  CalibrateDevice(server.address(), device);

  const CommandResult pass =
      MeasureFile(server.address(), Context(device, serial, part, "R1"), Files().nominal, Unique("job/R1"));
  ASSERT_EQ(pass.exit_code, 0) << pass.output;
  EXPECT_NE(pass.output.find(": PASS mean"), std::string::npos) << pass.output;
  EXPECT_NE(pass.output.find("; grids both; pattern offset across: red "), std::string::npos) << pass.output;
  EXPECT_EQ(pass.output.find("DEGRADED"), std::string::npos) << pass.output;
  const CommandResult retry =
      MeasureFile(server.address(), Context(device, serial, part, "R1"), Files().nominal, Unique("job/R1"));
  ASSERT_EQ(retry.exit_code, 0) << retry.output;
  EXPECT_NE(retry.output.find("(replayed)"), std::string::npos) << retry.output;
  const CommandResult fail =
      MeasureFile(server.address(), Context(device, serial, part, "R2"), Files().proud150);
  ASSERT_EQ(fail.exit_code, 0) << "a FAIL is a result, not an error: " << fail.output;
  EXPECT_NE(fail.output.find(": FAIL mean"), std::string::npos) << fail.output;

  const CommandResult csv = Ctl(server.address(), {"history", "--part", part, "--format", "csv"}, false);
  ASSERT_EQ(csv.exit_code, 0) << csv.output;
  EXPECT_EQ(std::count(csv.output.begin(), csv.output.end(), '\n'), 3) << "header and two measurements:\n"
                                                                       << csv.output;
  EXPECT_EQ(csv.output.rfind("created_at,serial,part,rivet,verdict", 0), 0u) << csv.output;

  const CommandResult json_lines =
      Ctl(server.address(), {"history", "--part", part, "--verdict", "FAIL", "--format", "json"}, false);
  ASSERT_EQ(json_lines.exit_code, 0) << json_lines.output;
  const nlohmann::json failed = nlohmann::json::parse(json_lines.output);
  EXPECT_EQ(failed["context"]["rivetId"], "R2");
  EXPECT_EQ(failed["result"]["verdict"], "FAIL");

  const CommandResult stats = Ctl(server.address(), {"stats", part, "--json"}, false);
  ASSERT_EQ(stats.exit_code, 0) << stats.output;
  const nlohmann::json statistics = nlohmann::json::parse(stats.output);
  EXPECT_EQ(statistics["rivetsMeasured"], 2);
  EXPECT_EQ(statistics["current"]["pass"], 1);
  EXPECT_EQ(statistics["current"]["fail"], 1);
  EXPECT_EQ(statistics["worstRivets"][0]["rivetId"], "R2");
  EXPECT_EQ(statistics["degradedMeasurements"], 0);
  EXPECT_EQ(statistics["worstRivets"][0]["grids"], "BOTH_GRIDS");

  const CommandResult table = Ctl(server.address(), {"stats", part});
  ASSERT_EQ(table.exit_code, 0) << table.output;
  EXPECT_NE(table.output.find("PASS 1  FAIL 1"), std::string::npos) << table.output;

  const CommandResult calibrations = Ctl(server.address(), {"calibrations", "list", "--device", device});
  ASSERT_EQ(calibrations.exit_code, 0) << calibrations.output;
  EXPECT_NE(calibrations.output.find(device + "        1  *"), std::string::npos) << calibrations.output;
}

TEST_F(ServiceProcessTest, BadInputGetsExitCode2AndStoresNothing) {
  ServerProcess server;
  const std::string device = Unique("RH-bad"), part = Unique("P-bad");
  const CommandResult uncalibrated =
      MeasureFile(server.address(), Context(device, "MSN1", part, "R1"), Files().nominal);
  EXPECT_EQ(uncalibrated.exit_code, 4) << uncalibrated.output;
  EXPECT_NE(uncalibrated.output.find("no active calibration"), std::string::npos) << uncalibrated.output;

  CalibrateDevice(server.address(), device);
  const CommandResult garbage =
      MeasureFile(server.address(), Context(device, "MSN1", part, "R1"), Files().target);
  EXPECT_EQ(garbage.exit_code, 2) << garbage.output;
  const CommandResult missing =
      Ctl(server.address(), {"measure", "--device", device, "--part", part, Files().nominal});
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_NE(missing.output.find("aircraft_serial is required"), std::string::npos) << missing.output;

  const CommandResult history = Ctl(server.address(), {"history", "--part", part, "--format", "csv"}, false);
  EXPECT_EQ(history.exit_code, 0) << history.output;
  EXPECT_EQ(std::count(history.output.begin(), history.output.end(), '\n'), 1) << "header only:\n"
                                                                               << history.output;
  EXPECT_EQ(Ctl(server.address(), {"health"}).exit_code, 0) << "the server stays up";
}

TEST_F(ServiceProcessTest, TwoProcessesShareOneDatabase) {
  ServerProcess first;
  if (first.external()) GTEST_SKIP() << "needs two local rivetd processes";
  ServerProcess second({}, first.database_path());
  const std::string device = Unique("RH-two"), part = Unique("P-two");
  CalibrateDevice(first.address(), device);
  // The second process sees the calibration the first stored: no state lives in a process.
  const CommandResult measured =
      MeasureFile(second.address(), Context(device, "MSN2", part, "R1"), Files().nominal);
  ASSERT_EQ(measured.exit_code, 0) << measured.output;

  // The same job sent to both at once is stored once.
  CommandResult results[2];
  std::thread a([&] {
    results[0] =
        MeasureFile(first.address(), Context(device, "MSN2", part, "R2"), Files().nominal, Unique("two/R2"));
  });
  std::thread b([&] {
    results[1] =
        MeasureFile(second.address(), Context(device, "MSN2", part, "R2"), Files().nominal, Unique("two/R2"));
  });
  a.join();
  b.join();
  ASSERT_EQ(results[0].exit_code, 0) << results[0].output;
  ASSERT_EQ(results[1].exit_code, 0) << results[1].output;
  const CommandResult history = Ctl(first.address(), {"history", "--part", part, "--format", "csv"}, false);
  EXPECT_EQ(std::count(history.output.begin(), history.output.end(), '\n'), 3) << history.output;
}

}  // namespace
}  // namespace rivet::testing
