// Two built rivetd processes on one PostgreSQL database (the stations of issue 14, on one
// machine: each on its own loopback port), driven by the built rivetctl: a calibration stored
// through one is served by the other, the same request id sent to both is stored once (the
// second answers "(replayed)"), and history and statistics read through either agree. The
// database is a fresh one on the ctest fixture's throw-away server (storage/testing/test_databases.h);
// without a PostgreSQL server the test skips, saying why.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/sim/calibration_set.h"
#include "storage/testing/test_databases.h"
#include "tests/integration/server_process.h"
#include "tests/sim_support.h"

namespace rivet::testing {
namespace {

void WriteBytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

CommandResult Ctl(const std::string& address, std::vector<std::string> args) {
  args.insert(args.begin(), {(BinaryDir() / "rivetctl").string(), "--address", address});
  return RunCommand(args, false);
}

// The calibration frames, the target and a rivet's frame in `dir`; returns the frame's path.
std::string WriteInputs(const TempDir& dir) {
  const CalibrationFrames calibration = RenderCalibrationFrames({});
  WriteBytes(dir.path() / "pillars.png", calibration.pillars_png);
  WriteBytes(dir.path() / "flat.png", calibration.flat_png);
  std::ofstream(dir.path() / "target.json") << sim::TargetSpecJson(sim::CalibrationSetSpec{}.target).dump();
  const std::string frame = (dir.path() / "nominal.png").string();
  WriteBytes(frame, RenderPresetPng("nominal"));
  return frame;
}

CommandResult Calibrate(const std::string& address, const TempDir& dir) {
  return Ctl(address, {"calibrate", "--pillars", (dir.path() / "pillars.png").string(), "--flat",
                       (dir.path() / "flat.png").string(), "--target", (dir.path() / "target.json").string(),
                       "--device-id", "RH-0001"});
}

CommandResult Measure(const std::string& address, const std::string& frame, const std::string& rivet,
                      const std::string& request) {
  return Ctl(address, {"measure", "--device", "RH-0001", "--serial", "MSN-1", "--part", "P-1", "--rivet",
                       rivet, "--request-id", request, frame});
}

bool ExternalServer() {
  const char* external = std::getenv("RIVET_TEST_ADDRESS");
  return external != nullptr && *external != '\0';
}

TEST(PostgresProcesses, TwoRivetdOnOneDatabaseStoreARequestOnce) {
  if (ExternalServer()) {
    GTEST_SKIP() << "RIVET_TEST_ADDRESS names a server of its own; this test starts two on PostgreSQL";
  }
  std::string skip;
  const auto database = storage::testing::MakeTestDatabase(storage::testing::Backend::kPostgres, skip);
  if (!database) GTEST_SKIP() << skip;
  ServerProcess station_a({}, database->location());
  ServerProcess station_b({}, database->location());

  const TempDir dir;
  const std::string frame = WriteInputs(dir);
  const CommandResult calibrated = Calibrate(station_a.address(), dir);
  ASSERT_EQ(calibrated.exit_code, 0) << calibrated.output;
  const auto measure = [&](const std::string& address, const std::string& rivet, const std::string& request) {
    return Measure(address, frame, rivet, request);
  };
  const CommandResult first = measure(station_a.address(), "R1", "order-1/R1");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_EQ(first.output.find("(replayed)"), std::string::npos) << first.output;
  // The retry reaches the other station: the same measurement, stored once.
  const CommandResult retry = measure(station_b.address(), "R1", "order-1/R1");
  ASSERT_EQ(retry.exit_code, 0) << retry.output;
  EXPECT_NE(retry.output.find("(replayed)"), std::string::npos) << retry.output;
  // The same request id for another rivet is another measurement: refused, nothing stored.
  const CommandResult conflict = measure(station_b.address(), "R9", "order-1/R1");
  EXPECT_NE(conflict.exit_code, 0) << conflict.output;
  const CommandResult second = measure(station_b.address(), "R2", "order-1/R2");
  ASSERT_EQ(second.exit_code, 0) << second.output;

  EXPECT_EQ(database->Count("measurements"), 2);
  EXPECT_EQ(database->Row("SELECT COUNT(DISTINCT request_id) FROM measurements"),
            std::vector<std::string>{"2"});
  for (const ServerProcess* station : {&station_a, &station_b}) {
    const CommandResult stats = Ctl(station->address(), {"stats", "P-1", "--json"});
    ASSERT_EQ(stats.exit_code, 0) << stats.output;
    EXPECT_EQ(nlohmann::json::parse(stats.output)["rivetsMeasured"], 2) << stats.output;
    const CommandResult history = Ctl(station->address(), {"history", "--part", "P-1", "--format", "csv"});
    ASSERT_EQ(history.exit_code, 0) << history.output;
    EXPECT_EQ(std::count(history.output.begin(), history.output.end(), '\n'), 3) << history.output;
  }
}

// A station's history on SQLite moved to PostgreSQL with rivetctl migrate, twice (the second
// run copies nothing), then served from PostgreSQL by a rivetd: the same records, and a retry
// of a migrated request id is answered as a replay.
TEST(PostgresProcesses, MigrateCopiesAStationsHistoryOnce) {
  if (ExternalServer())
    GTEST_SKIP() << "RIVET_TEST_ADDRESS names a server of its own; this test starts its own";
  std::string skip;
  const auto database = storage::testing::MakeTestDatabase(storage::testing::Backend::kPostgres, skip);
  if (!database) GTEST_SKIP() << skip;
  const TempDir dir;
  const std::string frame = WriteInputs(dir);
  ServerProcess station;
  ASSERT_EQ(Calibrate(station.address(), dir).exit_code, 0);
  ASSERT_EQ(Measure(station.address(), frame, "R1", "order-2/R1").exit_code, 0);
  ASSERT_EQ(Measure(station.address(), frame, "R2", "order-2/R2").exit_code, 0);
  const CommandResult station_history =
      Ctl(station.address(), {"history", "--part", "P-1", "--format", "csv"});
  ASSERT_EQ(station_history.exit_code, 0) << station_history.output;
  station.Stop();  // its database stays until `station` goes
  const std::string station_db = station.database_path();
  const auto migrate = [&] {
    return RunCommand(
        {(BinaryDir() / "rivetctl").string(), "migrate", "--from", station_db, "--to", database->location()},
        false);
  };
  const CommandResult first = migrate();
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("measurements"), std::string::npos) << first.output;
  EXPECT_EQ(database->Count("measurements"), 2);
  EXPECT_EQ(database->Count("calibrations"), 1);
  const CommandResult second = migrate();
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_EQ(database->Count("measurements"), 2);
  EXPECT_EQ(database->Count("projector_results"), 4);
  EXPECT_EQ(database->Count("calibration_activations"), 1);

  ServerProcess central({}, database->location());
  const CommandResult history = Ctl(central.address(), {"history", "--part", "P-1", "--format", "csv"});
  ASSERT_EQ(history.exit_code, 0) << history.output;
  EXPECT_EQ(history.output, station_history.output);
  const CommandResult retry = Measure(central.address(), frame, "R1", "order-2/R1");
  ASSERT_EQ(retry.exit_code, 0) << retry.output;
  EXPECT_NE(retry.output.find("(replayed)"), std::string::npos) << retry.output;
  EXPECT_EQ(database->Count("measurements"), 2);
}

}  // namespace
}  // namespace rivet::testing
