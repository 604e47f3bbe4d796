// The rivetd schema on real files: from an empty file, from a released version-1 database with
// data, a database newer than this software, and the query plans the filters rely on.
#include "storage/schema.h"

#include <gtest/gtest.h>

#include "storage/measurement_columns.h"
#include "storage/repository.h"
#include "storage/test_records.h"
#include "tests/test_util.h"

namespace rivet::storage {
namespace {

int NewestVersion() { return RivetMigrations().back().version; }

std::int64_t QueryInt(Connection& connection, const std::string& sql) {
  Statement statement(connection.handle(), sql);
  EXPECT_TRUE(statement.Step()) << sql;
  return statement.ColumnInt64(0);
}

TEST(Schema, MigrationsAreNumberedFromOneWithoutGaps) {
  int expected = 1;
  for (const Migration& migration : RivetMigrations()) EXPECT_EQ(migration.version, expected++);
  EXPECT_GE(NewestVersion(), 2);
}

TEST(Schema, EmptyFileIsBroughtToTheNewestVersionWithStrictTables) {
  const rivet::testing::TempDir dir;
  const std::string path = (dir.path() / "rivet.db").string();
  OpenSqliteRepository(path);
  Connection connection(path);
  EXPECT_EQ(SchemaVersion(connection), NewestVersion());
  for (const char* table : {"devices", "calibrations", "calibration_activations", "archived_images",
                            "measurements", "projector_results", "measurement_points"}) {
    EXPECT_EQ(QueryInt(connection,
                       std::string("SELECT strict FROM pragma_table_list WHERE name = '") + table + "'"),
              1)
        << table;
  }
}

TEST(Schema, VersionOneDatabaseKeepsItsDevicesAndIsMigrated) {
  const rivet::testing::TempDir dir;
  const std::string path = (dir.path() / "rivet.db").string();
  {
    // As the released software left it: migration 1 only, with a device.
    Connection connection(path);
    ASSERT_EQ(ApplyMigrations(connection, RivetMigrations().first(1)), 1);
    connection.Execute("INSERT INTO devices (device_id, created_at_us) VALUES ('RH-0001', 1700000000000000)");
  }
  const auto repository = OpenSqliteRepository(path);
  {
    Connection connection(path);
    EXPECT_EQ(SchemaVersion(connection), NewestVersion());
    EXPECT_EQ(QueryInt(connection, "SELECT created_at_us FROM devices WHERE device_id = 'RH-0001'"),
              1700000000000000);
  }
  // The kept device takes calibrations like a new one, and keeps its first-seen time.
  const CalibrationRecord stored = repository->AddCalibration(testing::MakeCalibration("RH-0001"), false);
  EXPECT_EQ(stored.version, 1);
  EXPECT_TRUE(stored.active);
  Connection connection(path);
  EXPECT_EQ(QueryInt(connection, "SELECT COUNT(*) FROM devices"), 1);
  EXPECT_EQ(QueryInt(connection, "SELECT created_at_us FROM devices"), 1700000000000000);
}

TEST(Schema, OpeningTwiceAppliesNothingAgain) {
  const rivet::testing::TempDir dir;
  const std::string path = (dir.path() / "rivet.db").string();
  OpenSqliteRepository(path)->AddCalibration(testing::MakeCalibration("RH-0001"), true);
  const auto reopened = OpenSqliteRepository(path);
  EXPECT_EQ(reopened->ListCalibrations("").size(), 1u);
}

TEST(Schema, DatabaseNewerThanThisSoftwareIsRefused) {
  const rivet::testing::TempDir dir;
  const std::string path = (dir.path() / "rivet.db").string();
  {
    Connection connection(path);
    connection.Execute("PRAGMA user_version=" + std::to_string(NewestVersion() + 1));
  }
  try {
    OpenSqliteRepository(path);
    FAIL() << "a newer database was opened";
  } catch (const SqliteError& error) {
    EXPECT_NE(std::string(error.what()).find("newer than this software"), std::string::npos) << error.what();
  }
}

// The plan SQLite chooses for one filter shape, all its lines together.
std::string QueryPlan(Connection& connection, const std::string& sql) {
  Statement plan(connection.handle(), "EXPLAIN QUERY PLAN " + sql);
  std::string lines;
  while (plan.Step()) lines += plan.ColumnText(3) + "\n";
  return lines;
}

TEST(Schema, FiltersUseTheirIndexes) {
  const rivet::testing::TempDir dir;
  const std::string path = (dir.path() / "rivet.db").string();
  OpenSqliteRepository(path);
  Connection connection(path);
  MeasurementFilter part;
  part.part_number = "P-1";
  const std::string part_plan = QueryPlan(connection, PartMeasurementsSql(FilterShape(part, false)));
  EXPECT_NE(part_plan.find("USING INDEX measurements_by_part"), std::string::npos) << part_plan;
  EXPECT_EQ(part_plan.find("TEMP B-TREE"), std::string::npos) << part_plan;  // no sort: the index's order

  const std::string page_plan = QueryPlan(connection, ListMeasurementsSql(FilterShape(part, true)));
  EXPECT_NE(page_plan.find("USING INDEX measurements_by_part (part_number=? AND created_at_us<?)"),
            std::string::npos)
      << page_plan;
  EXPECT_EQ(page_plan.find("TEMP B-TREE"), std::string::npos) << page_plan;

  const std::string all_plan = QueryPlan(connection, ListMeasurementsSql(FilterShape({}, true)));
  EXPECT_NE(all_plan.find("USING INDEX measurements_by_time"), std::string::npos) << all_plan;
  EXPECT_EQ(all_plan.find("TEMP B-TREE"), std::string::npos) << all_plan;

  MeasurementFilter device;
  device.device_id = "RH-0001";
  device.calibration_version = 2;
  const std::string device_plan = QueryPlan(connection, ListMeasurementsSql(FilterShape(device, true)));
  EXPECT_NE(device_plan.find("USING INDEX measurements_by_device"), std::string::npos) << device_plan;
  EXPECT_EQ(device_plan.find("TEMP B-TREE"), std::string::npos) << device_plan;

  MeasurementFilter rivet;
  rivet.aircraft_serial = "MSN-1";
  rivet.rivet_id = "R-1";
  const std::string rivet_plan = QueryPlan(connection, ListMeasurementsSql(FilterShape(rivet, false)));
  EXPECT_NE(rivet_plan.find("USING INDEX measurements_by_rivet"), std::string::npos) << rivet_plan;

  const std::string request_plan = QueryPlan(connection, "SELECT 1 FROM measurements WHERE request_id = 'x'");
  EXPECT_NE(request_plan.find("(request_id=?)"), std::string::npos) << request_plan;
}

}  // namespace
}  // namespace rivet::storage
