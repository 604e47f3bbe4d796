// The rivetd schema on real files: from an empty file, from released version-1, version-2 and
// version-3 databases with data, a database newer than this software, the new columns' CHECKs, and the
// query plans the filters rely on.
#include "storage/sqlite/schema.h"

#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <span>
#include <tuple>

#include "storage/repository.h"
#include "storage/sqlite/session.h"
#include "storage/sqlite/statement_columns.h"
#include "storage/testing/test_records.h"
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
  const CalibrationRecord stored =
      repository->AddCalibration(testing::MakeCalibration("RH-0001"), false, testing::kTestActor);
  EXPECT_EQ(stored.version, 1);
  EXPECT_TRUE(stored.active);
  Connection connection(path);
  EXPECT_EQ(QueryInt(connection, "SELECT COUNT(*) FROM devices"), 1);
  EXPECT_EQ(QueryInt(connection, "SELECT created_at_us FROM devices"), 1700000000000000);
}

// Columns added after version 2, which the released version-2 software did not write: migration
// 3's, migration 5's frame source, migration 6's gauge-study tags, migration 8's unverified flag,
// migration 9's mislocated crossing count, migration 10's head model, coverage and maximum and
// migration 11's rim flag.
bool AddedAfterVersion2(std::string_view column) {
  return column == "grids" || column == "lattice_fitted" || column == "pattern_offset_across_px" ||
         column == "saturated_crossing_count" || column == "frame_source" || column == "study_id" ||
         column == "appraiser" || column == "trial" || column == "unverified" ||
         column == "mislocated_crossing_count" || column == "head_model" || column == "head_coverage" ||
         column == "head_model_max_abs_um" || column == "head_circle_from_rim";
}

// One row into `table` as the version-2 software wrote it: `key` (the leading columns and their
// values), then every column of `columns` that version 2 had, bound from `record`.
template <typename Column, typename Record>
void InsertAsVersion2(Connection& connection, const std::string& table,
                      const std::vector<std::pair<std::string, std::int64_t>>& key,
                      std::span<const Column> columns, const Record& record) {
  std::string names, parameters;
  std::vector<const Column*> written;
  for (const auto& [name, value] : key) {
    names += (names.empty() ? "" : ", ") + name;
    parameters += parameters.empty() ? "?" : ", ?";
  }
  for (const Column& column : columns) {
    if (AddedAfterVersion2(column.name)) continue;
    names += (names.empty() ? "" : ", ") + std::string(column.name);
    parameters += parameters.empty() ? "?" : ", ?";
    written.push_back(&column);
  }
  Statement insert(connection.handle(),
                   "INSERT INTO " + table + " (" + names + ") VALUES (" + parameters + ")");
  int index = 1;
  for (const auto& [name, value] : key) insert.Bind(index++, value);
  for (const Column* column : written) column->bind(insert, index++, record);
  insert.Step();
}

// A measurement with its two projector rows and an empty points blob, as version 2 stored it.
void InsertMeasurementAsVersion2(Connection& connection, const MeasurementRecord& record) {
  InsertAsVersion2(connection, "measurements", {}, MeasurementColumns(), record);
  const std::int64_t id = sqlite3_last_insert_rowid(connection.handle());
  InsertAsVersion2(connection, "projector_results", {{"measurement_id", id}, {"projector", 0}},
                   ProjectorColumns(), record.result.red);
  InsertAsVersion2(connection, "projector_results", {{"measurement_id", id}, {"projector", 1}},
                   ProjectorColumns(), record.result.blue);
  connection.Execute("INSERT INTO measurement_points VALUES (" + std::to_string(id) + ", 1, 0, x'')");
}

// `tables`: an SQL condition on tbl_name, e.g. to leave out tables of later migrations.
// Migrations 7, 8 and 12 add tables with triggers of their own; the older tables' triggers must stay
// as they were.
constexpr const char* kTablesBeforeVersion7 =
    "tbl_name NOT IN ('measurement_acquisitions', 'device_check_settings', 'device_checks', "
    "'assignable_causes')";

std::string TriggersSql(Connection& connection, const std::string& tables = "1") {
  Statement statement(
      connection.handle(),
      "SELECT name, sql FROM sqlite_schema WHERE type = 'trigger' AND (" + tables + ") ORDER BY name");
  std::string text;
  while (statement.Step()) text += statement.ColumnText(0) + ": " + statement.ColumnText(1) + "\n";
  return text;
}

TEST(Schema, VersionTwoMeasurementsGetTheirGridUseFromTheUsableFlags) {
  const rivet::testing::TempDir dir;
  const std::string path = (dir.path() / "rivet.db").string();
  std::mt19937_64 rng = rivet::testing::MakeRng();
  // Red and blue usable, and the grid use the core derives from that.
  const std::vector<std::tuple<bool, bool, core::GridUse>> cases = {{true, true, core::GridUse::kBoth},
                                                                    {true, false, core::GridUse::kRedOnly},
                                                                    {false, true, core::GridUse::kBlueOnly},
                                                                    {false, false, core::GridUse::kNone}};
  std::vector<MeasurementRecord> stored;
  std::string triggers_before;
  {
    Connection connection(path);
    ASSERT_EQ(ApplyMigrations(connection, RivetMigrations().first(2)), 2);
    connection.Execute("INSERT INTO devices VALUES ('RH-0001', 1700000000000000)");
    Statement calibration(
        connection.handle(),
        "INSERT INTO calibrations VALUES ('RH-0001', 1, 1700000000000000, '', '', '', '', ?1)");
    calibration.Bind(1,
                     std::string_view(core::CalibrationToJson(testing::MakeCalibration("RH-0001")).dump()));
    calibration.Step();
    for (std::size_t i = 0; i < cases.size(); ++i) {
      MeasurementRecord record =
          testing::MakeMeasurement(rng, "res-" + std::to_string(i), "RH-0001", 1, static_cast<int>(i), 0);
      record.result.red.usable = std::get<0>(cases[i]);
      record.result.blue.usable = std::get<1>(cases[i]);
      record.result.method = i % 2 == 0 ? core::Method::kDefault : core::Method::kPaper;
      InsertMeasurementAsVersion2(connection, record);
      stored.push_back(record);
    }
    triggers_before = TriggersSql(connection);
  }

  const auto repository = OpenSqliteRepository(path);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const MeasurementRecord read = repository->GetMeasurement(stored[i].result_id, true);
    EXPECT_EQ(read.result.grids, std::get<2>(cases[i])) << i;
    EXPECT_EQ(read.result.red.usable, std::get<0>(cases[i]));
    EXPECT_EQ(read.result.statistics.mean_height_um, stored[i].result.statistics.mean_height_um);
    EXPECT_EQ(read.result.reason, stored[i].result.reason);
    EXPECT_EQ(read.frame_source, FrameSource::kUnknown) << "migration 5 guesses no frame source";
    EXPECT_FALSE(read.unverified) << "migration 8: rows made before interim checks are not unverified";
    EXPECT_TRUE(read.context.study_id.empty());  // migration 6: old rows belong to no study
    // Migration 10: the default method of then fitted a free quadratic wherever it found a head.
    const bool quadratic = read.result.method == core::Method::kDefault && read.result.head_found;
    EXPECT_EQ(read.result.head_model, quadratic ? core::HeadModel::kQuadratic : core::HeadModel::kNone) << i;
    EXPECT_EQ(read.result.head_coverage, 0.0);
    EXPECT_EQ(read.result.head_model_max_abs_um, 0.0);
    EXPECT_FALSE(read.result.head_circle_from_rim) << "migration 11: old circles came from the crossings";
    EXPECT_FALSE(read.context.trial);
    for (const core::ProjectorOutcome* outcome : {&read.result.red, &read.result.blue}) {
      EXPECT_FALSE(outcome->lattice_fitted);
      EXPECT_EQ(outcome->pattern_offset_across_px, 0.0);
      EXPECT_EQ(outcome->saturated_crossing_count, 0);
      EXPECT_EQ(outcome->mislocated_crossing_count, 0) << "migration 9: older rows were not counted";
    }
  }
  MeasurementFilter part;
  part.part_number = stored[0].context.part_number;
  const std::vector<MeasurementSummary> summaries = repository->PartMeasurements(part);
  ASSERT_EQ(summaries.size(), cases.size());
  for (const MeasurementSummary& summary : summaries) {
    const auto i = static_cast<std::size_t>(summary.result_id.back() - '0');
    EXPECT_EQ(summary.grids, std::get<2>(cases[i])) << summary.result_id;
  }

  // The triggers are as they were, and still refuse every change; new records keep new fields.
  Connection connection(path);
  EXPECT_EQ(SchemaVersion(connection), NewestVersion());
  // (Those of version 2's tables, that is: migration 7 adds a table with its own.)
  EXPECT_EQ(TriggersSql(connection, kTablesBeforeVersion7), triggers_before);
  EXPECT_THROW(connection.Execute("UPDATE measurements SET grids = 'both'"), SqliteError);
  EXPECT_THROW(connection.Execute("UPDATE projector_results SET lattice_fitted = 1"), SqliteError);
  EXPECT_EQ(QueryInt(connection, "SELECT COUNT(*) FROM measurements WHERE grids = 'none'"), 1);
  MeasurementRecord fresh = testing::MakeMeasurement(rng, "res-new", "RH-0001", 1, 9, 3);
  repository->AddMeasurement(fresh, nullptr);
  const MeasurementRecord read = repository->GetMeasurement("res-new", false);
  EXPECT_EQ(read.result.grids, core::GridUse::kRedOnly);
  EXPECT_EQ(read.frame_source, FrameSource::kRequest);
  EXPECT_TRUE(read.result.red.lattice_fitted);
  EXPECT_EQ(read.result.red.saturated_crossing_count, 7);
  EXPECT_EQ(read.result.blue.pattern_offset_across_px, fresh.result.blue.pattern_offset_across_px);
}

TEST(Schema, VersionThreeCalibrationsAndActivationsSayTheirActorIsUnknown) {
  const rivet::testing::TempDir dir;
  const std::string path = (dir.path() / "rivet.db").string();
  std::string triggers_before;
  {
    // As the released version-3 software left it: two versions, v1 activated, then v2.
    Connection connection(path);
    ASSERT_EQ(ApplyMigrations(connection, RivetMigrations().first(3)), 3);
    connection.Execute("INSERT INTO devices VALUES ('RH-0001', 1700000000000000)");
    for (int version : {1, 2}) {
      Statement calibration(
          connection.handle(),
          "INSERT INTO calibrations VALUES ('RH-0001', ?1, 1700000000000000, '', '', '', '', ?2)");
      calibration.Bind(1, static_cast<std::int64_t>(version));
      calibration.Bind(2,
                       std::string_view(core::CalibrationToJson(testing::MakeCalibration("RH-0001")).dump()));
      calibration.Step();
    }
    connection.Execute(
        "INSERT INTO calibration_activations (device_id, version, activated_at_us) VALUES"
        " ('RH-0001', 1, 1700000000000001)");
    triggers_before = TriggersSql(connection);
  }

  const auto repository = OpenSqliteRepository(path);
  const CalibrationRecord old_active = repository->GetCalibration("RH-0001", 1);
  EXPECT_TRUE(old_active.active);
  EXPECT_EQ(old_active.created_by, kUnknownActor);
  EXPECT_EQ(old_active.activated_by, kUnknownActor);
  EXPECT_EQ(old_active.activated_at_us, 1700000000000001);
  const CalibrationRecord never_active = repository->GetCalibration("RH-0001", 2);
  EXPECT_EQ(never_active.created_by, kUnknownActor);
  EXPECT_EQ(never_active.activated_by, "");  // never activated: no one to name, known or not
  EXPECT_EQ(never_active.activated_at_us, 0);

  // The old rows were not written (the triggers are as they were and still refuse changes to
  // the new columns); new rows name their actor, and an empty one is refused by the schema too.
  Connection connection(path);
  EXPECT_EQ(SchemaVersion(connection), NewestVersion());
  EXPECT_EQ(TriggersSql(connection, kTablesBeforeVersion7), triggers_before);
  EXPECT_THROW(connection.Execute("UPDATE calibrations SET created_by = 'cn:someone'"), SqliteError);
  EXPECT_THROW(connection.Execute("UPDATE calibration_activations SET activated_by = 'cn:someone'"),
               SqliteError);
  EXPECT_THROW(
      connection.Execute("INSERT INTO calibrations (device_id, version, created_at_us, calibrated_at,"
                         " software_version, pillars_sha256, flat_sha256, calibration_json, created_by)"
                         " SELECT device_id, 9, created_at_us, calibrated_at, software_version,"
                         " pillars_sha256, flat_sha256, calibration_json, '' FROM calibrations"
                         " WHERE version = 1"),
      SqliteError);
  const CalibrationRecord activated = repository->ActivateCalibration("RH-0001", 2, "cn:qa-lead");
  EXPECT_EQ(activated.created_by, kUnknownActor);
  EXPECT_EQ(activated.activated_by, "cn:qa-lead");
  const CalibrationRecord fresh =
      repository->AddCalibration(testing::MakeCalibration("RH-0001"), false, "cn:qa-lead");
  EXPECT_EQ(repository->GetCalibration("RH-0001", fresh.version).created_by, "cn:qa-lead");
  EXPECT_EQ(
      QueryInt(connection, "SELECT COUNT(*) FROM calibration_activations WHERE activated_by = 'unknown'"), 1);
}

// "INSERT INTO table (keys, columns) SELECT key values, columns FROM table WHERE where": a copy
// of stored rows under new keys, with `changes` (column -> SQL value) in place of some values.
template <typename Column>
std::string CopyRowsSql(const std::string& table, const std::string& keys, const std::string& key_values,
                        std::span<const Column> columns, const std::map<std::string, std::string>& changes,
                        const std::string& where) {
  std::string names = keys, values = key_values;
  for (const Column& column : columns) {
    const auto change = changes.find(column.name);
    names += (names.empty() ? "" : ", ") + std::string(column.name);
    values += (values.empty() ? "" : ", ") + (change != changes.end() ? change->second : column.name);
  }
  return "INSERT INTO " + table + " (" + names + ") SELECT " + values + " FROM " + table + " WHERE " + where;
}

TEST(Schema, NewColumnsRefuseValuesOutsideTheirDomain) {
  const rivet::testing::TempDir dir;
  const std::string path = (dir.path() / "rivet.db").string();
  const auto repository = OpenSqliteRepository(path);
  repository->AddCalibration(testing::MakeCalibration("RH-0001"), true, testing::kTestActor);
  std::mt19937_64 rng = rivet::testing::MakeRng();
  repository->AddMeasurement(testing::MakeMeasurement(rng, "res-1", "RH-0001", 1, 1, 0), nullptr);
  Connection connection(path);
  const auto copy_measurement = [](const std::string& grids) {
    return CopyRowsSql("measurements", "", "", MeasurementColumns(),
                       {{"result_id", "'res-2'"}, {"request_id", "NULL"}, {"grids", grids}},
                       "result_id = 'res-1'");
  };
  const auto copy_projectors = [](const std::map<std::string, std::string>& changes) {
    return CopyRowsSql("projector_results", "measurement_id, projector", "2, projector", ProjectorColumns(),
                       changes, "measurement_id = 1");
  };
  const auto expect_refused = [&](const std::string& sql, const char* constraint) {
    try {
      connection.Execute(sql);
      ADD_FAILURE() << "allowed: " << sql;
    } catch (const SqliteError& error) {
      EXPECT_NE(std::string(error.what()).find(constraint), std::string::npos) << error.what();
    }
  };
  expect_refused(copy_measurement("'red'"), "CHECK constraint failed");
  expect_refused(copy_measurement("'BOTH'"), "CHECK constraint failed");
  expect_refused(copy_measurement("NULL"), "NOT NULL constraint failed: measurements.grids");
  // The unchanged copies are stored: what was refused above and below is the new columns' doing.
  connection.Execute(copy_measurement("'both'"));
  expect_refused(copy_projectors({{"lattice_fitted", "2"}}), "CHECK constraint failed");
  expect_refused(copy_projectors({{"saturated_crossing_count", "-1"}}), "CHECK constraint failed");
  expect_refused(copy_projectors({{"pattern_offset_across_px", "NULL"}}),
                 "NOT NULL constraint failed: projector_results.pattern_offset_across_px");
  connection.Execute(copy_projectors({}));
  EXPECT_EQ(QueryInt(connection, "SELECT COUNT(*) FROM projector_results"), 4);

  // Through the repository a refused value stores nothing, not even the measurement's own row.
  MeasurementRecord negative = testing::MakeMeasurement(rng, "res-3", "RH-0001", 1, 3, 0);
  negative.result.blue.saturated_crossing_count = -1;
  EXPECT_THROW(repository->AddMeasurement(negative, nullptr), SqliteError);
  EXPECT_EQ(QueryInt(connection, "SELECT COUNT(*) FROM measurements"), 2);
}

TEST(Schema, OpeningTwiceAppliesNothingAgain) {
  const rivet::testing::TempDir dir;
  const std::string path = (dir.path() / "rivet.db").string();
  OpenSqliteRepository(path)->AddCalibration(testing::MakeCalibration("RH-0001"), true, testing::kTestActor);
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
  // Covering (migration 13): a part's summaries are read from the index alone, no row of the table.
  EXPECT_NE(part_plan.find("USING COVERING INDEX measurements_by_part (part_number=?)"), std::string::npos)
      << part_plan;
  EXPECT_EQ(part_plan.find("TEMP B-TREE"), std::string::npos) << part_plan;  // no sort: the index's order
  // And so for every other filter of a part's statistics (the web view's and rivetctl's).
  MeasurementFilter part_filtered = part;
  part_filtered.device_id = "RH-0001";
  part_filtered.calibration_version = 2;
  part_filtered.created_from_us = 1;
  part_filtered.created_to_us = 2;
  const std::string filtered_plan =
      QueryPlan(connection, PartMeasurementsSql(FilterShape(part_filtered, false)));
  EXPECT_NE(filtered_plan.find("USING COVERING INDEX measurements_by_part"), std::string::npos)
      << filtered_plan;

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

  // ListParts from its covering index alone, in the index's order.
  const std::string parts_plan = QueryPlan(connection, kListPartsSql);
  EXPECT_NE(parts_plan.find("SCAN m USING COVERING INDEX measurements_by_part_rivet"), std::string::npos)
      << parts_plan;
  EXPECT_NE(parts_plan.find("SEARCH r USING COVERING INDEX measurements_by_part_rivet (part_number=?)"),
            std::string::npos)
      << parts_plan;

  const std::string request_plan = QueryPlan(connection, "SELECT 1 FROM measurements WHERE request_id = 'x'");
  EXPECT_NE(request_plan.find("(request_id=?)"), std::string::npos) << request_plan;
}

}  // namespace
}  // namespace rivet::storage
