// rivetctl migrate's copy (storage/postgres/postgres_migration.h) from a real SQLite file into the
// fixture's throw-away PostgreSQL: everything once, again nothing, each table verified, and a
// history that disagrees with the central one found.
#include "storage/postgres/postgres_migration.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/util/sha256.h"
#include "storage/testing/test_databases.h"
#include "storage/testing/test_records.h"

namespace rivet::storage {
namespace {

using testing::Backend;
using testing::kTestActor;
using testing::MakeCalibration;
using testing::MakeFrame;
using testing::MakeMeasurement;

class MigrationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string skip;
    station_ = testing::MakeTestDatabase(Backend::kSqlite, skip);
    central_ = testing::MakeTestDatabase(Backend::kPostgres, skip);
    if (!central_) GTEST_SKIP() << skip;
  }

  // Two devices, three calibrations activated back and forth, measurements with and without
  // acquisition, request id and archived frame, one of them unverified; check settings changed
  // once and interim checks on both devices, with doubles that no short decimal holds.
  void FillStation() {
    const auto station = station_->Open();
    station->AddCalibration(MakeCalibration("RH-0001"), true, kTestActor);
    station->AddCalibration(MakeCalibration("RH-0001", 7.4), true, "other actor");
    station->ActivateCalibration("RH-0001", 1, kTestActor);
    station->AddCalibration(MakeCalibration("RH-0002"), true, kTestActor);
    auto rng = rivet::testing::MakeRng();
    for (int i = 0; i < 12; ++i) {
      MeasurementRecord record = MakeMeasurement(rng, "res-" + std::to_string(i),
                                                 i % 3 == 2 ? "RH-0002" : "RH-0001", 1, i + 1, 40 + i);
      if (i % 2 == 0) record.acquisition.reset();
      if (i % 4 == 0) record.context.request_id.clear();
      record.unverified = i == 5;
      const std::vector<std::uint8_t> frame = MakeFrame(i + 1);
      station->AddMeasurement(record, i % 3 == 0 ? &frame : nullptr);
    }
    for (const double mpe_um : {5.0, 4.0 + 1.0 / 3.0})
      station->AddDeviceCheckSetting(Setting("RH-0001", mpe_um));
    station->AddDeviceCheckSetting(Setting("RH-0002", 6.0));
    station->AddDeviceCheck(Check("RH-0001", 100.0 + 1.0 / 7.0, true));
    station->AddDeviceCheck(Check("RH-0002", 93.1, false));
    station->AddDeviceCheck(Check("RH-0001", 100.0 - 1.0 / 9.0, true));
    // A flag, its withdrawal, and a flag on the other device.
    for (const auto& [id, flagged] : {std::pair{"res-1", true}, {"res-1", false}, {"res-2", true}}) {
      AssignableCauseRecord flag;
      flag.result_id = id;
      flag.flagged = flagged;
      flag.reason = flagged ? "nozzle clogged" : "nozzle was clean";
      flag.flagged_by = "cn:quality";
      station->AddAssignableCause(flag);
    }
  }

  static DeviceCheckSetting Setting(const std::string& device_id, double mpe_um) {
    DeviceCheckSetting setting;
    setting.device_id = device_id;
    setting.interval_s = 8 * 3600;
    setting.mpe_um = mpe_um;
    setting.artefact_id = "STEP-7";
    setting.certified_height_um = 100.0;
    setting.certified_uncertainty_um = 0.5;
    setting.set_by = "cn:qa-admin";
    return setting;
  }

  static DeviceCheckRecord Check(const std::string& device_id, double measured_um, bool passed) {
    DeviceCheckRecord check;
    check.device_id = device_id;
    check.calibration_version = 1;
    check.artefact_id = "STEP-7";
    check.certified_height_um = 100.0;
    check.certified_uncertainty_um = 0.5;
    check.frame_count = 3;
    check.measured_height_um = measured_um;
    check.bias_um = measured_um - 100.0;
    check.repeatability_um = 0.1 * std::sqrt(2.0);
    check.max_abs_error_um = std::abs(measured_um - 100.0) + 0.1;
    check.mpe_um = 5.0;
    check.passed = passed;
    check.reason = passed ? "within the MPE" : "error exceeds the MPE";
    check.checked_by = "cn:operator-1";
    return check;
  }

  std::unique_ptr<testing::TestDatabase> station_, central_;
};

const TableTally& Table(const MigrationReport& report, const std::string& name) {
  for (const TableTally& tally : report.tables)
    if (tally.table == name) return tally;
  throw std::out_of_range("no table " + name);
}

TEST_F(MigrationTest, CopiesEverythingOnceAndVerifiesEachTable) {
  FillStation();
  const MigrationReport first = MigrateSqliteToPostgres(station_->location(), central_->location());
  EXPECT_TRUE(first.Verified());
  ASSERT_EQ(first.tables.size(), 11u);
  for (const TableTally& tally : first.tables) {
    EXPECT_EQ(tally.copied, tally.station_rows) << tally.table;
    EXPECT_EQ(tally.central_rows, tally.station_rows) << tally.table;
    EXPECT_EQ(tally.central_sha256, tally.station_sha256) << tally.table;
    EXPECT_EQ(tally.central_rows, central_->Count(tally.table)) << tally.table;
  }
  EXPECT_EQ(Table(first, "measurements").station_rows, 12);
  EXPECT_EQ(Table(first, "measurement_acquisitions").station_rows, 6);
  EXPECT_EQ(Table(first, "calibration_activations").station_rows, 4);
  EXPECT_EQ(Table(first, "archived_images").station_rows, 4);
  EXPECT_EQ(Table(first, "device_check_settings").station_rows, 3);
  EXPECT_EQ(Table(first, "device_checks").station_rows, 3);
  EXPECT_EQ(Table(first, "assignable_causes").station_rows, 3);
  // Analysed at the end of the copy: the planner knows the 12 rows (0 or -1 from before the copy,
  // until autovacuum would come by).
  EXPECT_EQ(central_->Row("SELECT reltuples::bigint FROM pg_class WHERE relname = 'measurements'").at(0),
            "12");

  const MigrationReport second = MigrateSqliteToPostgres(station_->location(), central_->location());
  EXPECT_TRUE(second.Verified());
  for (const TableTally& tally : second.tables) {
    EXPECT_EQ(tally.copied, 0) << tally.table;
    EXPECT_EQ(central_->Count(tally.table), tally.station_rows) << tally.table;
  }

  // Read back through the central repository as the station reads them (checked field by field
  // here, independently of the report's digests).
  const auto station = station_->Open();
  const auto central = central_->Open();
  for (int i = 0; i < 12; ++i) {
    const std::string id = "res-" + std::to_string(i);
    const MeasurementRecord a = station->GetMeasurement(id, true);
    const MeasurementRecord b = central->GetMeasurement(id, true);
    EXPECT_EQ(a.created_at_us, b.created_at_us);
    EXPECT_EQ(a.context.request_id, b.context.request_id);
    EXPECT_EQ(a.context.device_id, b.context.device_id);
    EXPECT_EQ(a.image_sha256, b.image_sha256);
    EXPECT_EQ(a.image_archived, b.image_archived);
    EXPECT_EQ(a.unverified, b.unverified) << id;
    EXPECT_EQ(a.result.statistics.mean_height_um, b.result.statistics.mean_height_um);
    EXPECT_EQ(a.result.blue.problem, b.result.blue.problem);
    ASSERT_EQ(a.result.points.size(), b.result.points.size());
    for (std::size_t p = 0; p < a.result.points.size(); ++p) {
      EXPECT_EQ(a.result.points[p].height_um, b.result.points[p].height_um);
    }
    ASSERT_EQ(a.acquisition.has_value(), b.acquisition.has_value()) << id;
    if (a.acquisition) {
      EXPECT_EQ(a.acquisition->camera_serial, b.acquisition->camera_serial);
      EXPECT_EQ(a.acquisition->exposure_us, b.acquisition->exposure_us);
      EXPECT_EQ(a.acquisition->camera_timestamp_ns, b.acquisition->camera_timestamp_ns);
    }
    if (a.image_archived) {
      EXPECT_EQ(*central->GetArchivedImage(b.image_sha256), MakeFrame(i + 1));
    }
  }
  for (const std::string device : {"RH-0001", "RH-0002"}) {
    const std::vector<CalibrationRecord> a = station->ListCalibrations(device);
    const std::vector<CalibrationRecord> b = central->ListCalibrations(device);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t v = 0; v < a.size(); ++v) {
      EXPECT_EQ(a[v].created_at_us, b[v].created_at_us);
      EXPECT_EQ(a[v].created_by, b[v].created_by);
      EXPECT_EQ(a[v].active, b[v].active) << device << " v" << a[v].version;
      EXPECT_EQ(a[v].activated_at_us, b[v].activated_at_us);
    }
  }
  EXPECT_EQ(central->GetActiveCalibration("RH-0001")->version, 1);  // re-activated after v2
  EXPECT_TRUE(central->GetMeasurement("res-5", false).unverified);
  for (const std::string device : {"RH-0001", "RH-0002"}) {
    const DeviceCheckSetting a = *station->GetDeviceCheckSetting(device);
    const DeviceCheckSetting b = *central->GetDeviceCheckSetting(device);
    EXPECT_EQ(a.mpe_um, b.mpe_um) << device;  // exact: 4 + 1/3 for RH-0001
    EXPECT_EQ(a.set_at_us, b.set_at_us) << device;
    const std::vector<DeviceCheckRecord> ca = station->ListDeviceChecks(device, 10);
    const std::vector<DeviceCheckRecord> cb = central->ListDeviceChecks(device, 10);
    ASSERT_EQ(ca.size(), cb.size()) << device;
    for (std::size_t c = 0; c < ca.size(); ++c) {
      EXPECT_EQ(ca[c].measured_height_um, cb[c].measured_height_um) << device;
      EXPECT_EQ(ca[c].repeatability_um, cb[c].repeatability_um) << device;
      EXPECT_EQ(ca[c].passed, cb[c].passed) << device;
      EXPECT_EQ(ca[c].checked_at_us, cb[c].checked_at_us) << device;
    }
  }
  for (const std::string id : {"res-1", "res-2"}) {
    const std::vector<AssignableCauseRecord> a = station->ListAssignableCauses(id);
    const std::vector<AssignableCauseRecord> b = central->ListAssignableCauses(id);
    ASSERT_EQ(a.size(), b.size()) << id;
    for (std::size_t f = 0; f < a.size(); ++f) {
      EXPECT_EQ(a[f].flagged, b[f].flagged) << id;
      EXPECT_EQ(a[f].reason, b[f].reason) << id;
      EXPECT_EQ(a[f].flagged_by, b[f].flagged_by) << id;
      EXPECT_EQ(a[f].flagged_at_us, b[f].flagged_at_us) << id;
      EXPECT_EQ(a[f].device_id, b[f].device_id) << id;
    }
  }
  EXPECT_FALSE(central->AssignableCausesInForce({"res-1"}).at(0).flagged);  // the withdrawal is the latest
}

TEST_F(MigrationTest, ACentralCalibrationThatDiffersIsAConflictAndNothingIsCopied) {
  // The central database already has another RH-0001 v1 (never activated): the station's is not
  // copied over it, nor its activations and measurements, which would name the central one.
  central_->Open();  // the schema
  central_->Execute(
      "INSERT INTO devices (device_id, created_at_us) VALUES ('RH-0001', 1);"
      " INSERT INTO calibrations (device_id, version, created_at_us, calibrated_at, software_version,"
      " pillars_sha256, flat_sha256, calibration_json, created_by)"
      " VALUES ('RH-0001', 1, 1, 'then', 'other', 'p', 'f', '{}', 'someone else')");
  FillStation();
  EXPECT_THROW(MigrateSqliteToPostgres(station_->location(), central_->location()), ConflictError);
  EXPECT_EQ(central_->Count("devices"), 1);
  EXPECT_EQ(central_->Count("calibrations"), 1);
  EXPECT_EQ(central_->Row("SELECT created_by FROM calibrations").at(0), "someone else");
  EXPECT_EQ(central_->Count("calibration_activations"), 0);
  EXPECT_EQ(central_->Count("measurements"), 0);
}

TEST_F(MigrationTest, ActivationsMadeCentrallyAreNotReordered) {
  station_->Open()->AddCalibration(MakeCalibration("RH-0001"), true, kTestActor);
  MigrateSqliteToPostgres(station_->location(), central_->location());
  // Both go on activating: the station's new activation cannot be put before the central one.
  central_->Open()->ActivateCalibration("RH-0001", 1, "central");
  station_->Open()->ActivateCalibration("RH-0001", 1, "station");
  EXPECT_THROW(MigrateSqliteToPostgres(station_->location(), central_->location()), ConflictError);
}

TEST_F(MigrationTest, ChecksMadeCentrallyAreNotReordered) {
  station_->Open()->AddCalibration(MakeCalibration("RH-0001"), true, kTestActor);
  MigrateSqliteToPostgres(station_->location(), central_->location());
  // A check run centrally, then one at the station: the station's cannot become the latest.
  central_->Open()->AddDeviceCheck(Check("RH-0001", 100.2, true));
  station_->Open()->AddDeviceCheck(Check("RH-0001", 112.0, false));
  EXPECT_THROW(MigrateSqliteToPostgres(station_->location(), central_->location()), ConflictError);
  EXPECT_EQ(central_->Count("device_checks"), 1);
}

TEST_F(MigrationTest, NoStationDatabaseIsABadArgument) {
  EXPECT_THROW(MigrateSqliteToPostgres(station_->location() + ".missing", central_->location()),
               std::invalid_argument);
}

}  // namespace
}  // namespace rivet::storage
