#include "storage/postgres/postgres_migration.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "storage/postgres/postgres.h"
#include "storage/repository.h"
#include "storage/rows/assignable_cause_queries.h"
#include "storage/rows/device_check_queries.h"
#include "storage/rows/measurement_columns.h"
#include "storage/rows/point_codec.h"
#include "storage/rows/row_digest.h"
#include "storage/sqlite/sqlite.h"

namespace rivet::storage {
namespace {

using Row = std::vector<std::string>;

// A PostgreSQL text[] literal: {"a","b"}, each element quoted with \ and " escaped.
std::string TextArray(const std::vector<std::string>& values) {
  std::string literal = "{";
  for (const std::string& value : values) {
    if (literal.size() > 1) literal += ',';
    literal += '"';
    for (const char c : value) {
      if (c == '"' || c == '\\') literal += '\\';
      literal += c;
    }
    literal += '"';
  }
  return literal + "}";
}

// Every row of a station query, as text.
std::vector<Row> StationRows(Connection& station, const std::string& sql) {
  Statement statement(station.handle(), sql);
  std::vector<Row> rows;
  while (statement.Step()) {
    Row& row = rows.emplace_back();
    for (int i = 0; i < sqlite3_column_count(statement.handle()); ++i) row.push_back(statement.ColumnText(i));
  }
  return rows;
}

// Every row of a central query whose ?1 is the text[] `keys`, as text.
std::vector<Row> CentralRows(PgConnection& central, const std::string& sql,
                             const std::vector<std::string>& keys) {
  PgStatement statement(central, sql);
  statement.Bind(1, std::string_view(TextArray(keys)));
  std::vector<Row> rows;
  while (statement.Step()) {
    Row& row = rows.emplace_back();
    for (int i = 0; i < statement.ColumnCount(); ++i) row.push_back(statement.ColumnText(i));
  }
  return rows;
}

std::int64_t StationCount(Connection& station, const std::string& table) {
  return std::stoll(StationRows(station, "SELECT COUNT(*) FROM " + table).at(0).at(0));
}

std::int64_t CentralCount(PgConnection& central, const std::string& sql,
                          const std::vector<std::string>& keys) {
  return std::stoll(CentralRows(central, sql, keys).at(0).at(0));
}

std::string TextRowsSha256(const std::vector<Row>& rows) {
  RowDigest digest;
  for (const Row& row : rows) {
    for (const std::string& value : row) digest.Bind(0, std::string_view(value));
    digest.EndRow();
  }
  return digest.Hex();
}

// Inserts text rows into `table` (PostgreSQL converts each text to its column's type), skipping
// those whose key is stored; returns how many were inserted.
std::int64_t InsertRows(PgConnection& central, const std::string& table, const std::string& columns,
                        std::size_t column_count, const std::vector<Row>& rows) {
  std::string parameters;
  for (std::size_t i = 1; i <= column_count; ++i) parameters += (i == 1 ? "?" : ", ?") + std::to_string(i);
  PgStatement insert(central, "INSERT INTO " + table + " (" + columns + ") VALUES (" + parameters +
                                  ") ON CONFLICT DO NOTHING RETURNING 1");
  std::int64_t inserted = 0;
  for (const Row& row : rows) {
    const PgStatementReset reset(insert);
    for (std::size_t i = 0; i < row.size(); ++i)
      insert.Bind(static_cast<int>(i + 1), std::string_view(row[i]));
    if (insert.Step()) ++inserted;
  }
  return inserted;
}

std::vector<std::string> FirstColumn(const std::vector<Row>& rows) {
  std::vector<std::string> values;
  values.reserve(rows.size());
  for (const Row& row : rows) values.push_back(row.at(0));
  return values;
}

// A table copied by its keys as text rows, sorted in C++ (the two databases collate text apart).
TableTally CopyKeyedTable(Connection& station, PgConnection& central, const std::string& table,
                          const std::string& columns, std::size_t column_count,
                          const std::vector<std::string>& devices) {
  std::vector<Row> rows = StationRows(station, "SELECT " + columns + " FROM " + table);
  std::sort(rows.begin(), rows.end());
  TableTally tally;
  tally.table = table;
  tally.station_rows = StationCount(station, table);
  tally.copied = InsertRows(central, table, columns, column_count, rows);
  tally.station_sha256 = TextRowsSha256(rows);
  std::vector<Row> stored = CentralRows(
      central, "SELECT " + columns + " FROM " + table + " WHERE device_id = ANY (?1::text[])", devices);
  std::sort(stored.begin(), stored.end());
  tally.central_rows = static_cast<std::int64_t>(stored.size());
  tally.central_sha256 = TextRowsSha256(stored);
  return tally;
}

constexpr const char* kActivationColumns = "device_id, version, activated_at_us, activated_by";

// Each device's activations in activation order (devices sorted, their order kept).
std::vector<Row> ByDevice(std::vector<Row> rows) {
  std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.at(0) < b.at(0); });
  return rows;
}

TableTally CopyActivations(Connection& station, PgConnection& central,
                           const std::vector<std::string>& devices) {
  const std::string select = std::string("SELECT ") + kActivationColumns + " FROM calibration_activations";
  const std::vector<Row> rows = StationRows(station, select + " ORDER BY activation_id");
  TableTally tally;
  tally.table = "calibration_activations";
  tally.station_rows = StationCount(station, "calibration_activations");
  {
    PgTransaction transaction(central);
    // The devices' rows locked, as rivetd locks them to activate: no activation appears meanwhile.
    CentralRows(central, "SELECT 1 FROM devices WHERE device_id = ANY (?1::text[]) FOR UPDATE", devices);
    std::map<Row, int> central_left;
    for (const Row& row : CentralRows(central, select + " WHERE device_id = ANY (?1::text[])", devices))
      ++central_left[row];
    std::vector<Row> missing;
    for (const Row& row : rows) {
      if (int& left = central_left[row]; left > 0) {
        --left;
      } else {
        missing.push_back(row);
      }
    }
    for (const Row& row : missing) {
      for (const auto& [other, left] : central_left) {
        if (left > 0 && other.at(0) == row.at(0)) {
          throw ConflictError("device '" + row.at(0) +
                              "' has activations in the central database that the station's lacks (version " +
                              other.at(1) + " at " + other.at(2) +
                              " us); appending the station's would change its active version: migrate a "
                              "station before pointing its rivetd at the central database");
        }
      }
    }
    PgStatement insert(central, std::string("INSERT INTO calibration_activations (") + kActivationColumns +
                                    ") VALUES (?1, ?2, ?3, ?4)");
    for (const Row& row : missing) {
      const PgStatementReset reset(insert);
      for (int i = 0; i < 4; ++i) insert.Bind(i + 1, std::string_view(row[static_cast<std::size_t>(i)]));
      insert.Step();
    }
    transaction.Commit();
    tally.copied = static_cast<std::int64_t>(missing.size());
  }
  tally.station_sha256 = TextRowsSha256(ByDevice(rows));
  const std::vector<Row> stored = ByDevice(
      CentralRows(central, select + " WHERE device_id = ANY (?1::text[]) ORDER BY activation_id", devices));
  tally.central_rows = static_cast<std::int64_t>(stored.size());
  tally.central_sha256 = TextRowsSha256(stored);
  return tally;
}

// The interim-check tables (settings, checks): append-only per device, ordered by their ids, so
// copied like the activations: the rows the central database lacks are appended in the station's
// order, and a device with rows centrally that the station lacks is refused (appending would
// change which setting is in force or which check is the latest). Rows are read as typed records
// (their doubles exact), compared and digested through the INSERT's own Bind function.
template <typename Record>
struct AppendOnlyTable {
  const char* table;
  std::string select_sql;  // "SELECT id, <columns> FROM table"
  const char* id_column;
  std::string insert_sql;
  Record (*read_sqlite)(const Statement&);
  Record (*read_postgres)(const PgStatement&);
  void (*digest)(RowDigest&, const Record&);
  void (*bind_postgres)(PgStatement&, const Record&);
  const std::string& (*device_of)(const Record&);
};

template <typename Record>
std::string RecordDigest(const AppendOnlyTable<Record>& spec, const Record& record) {
  RowDigest digest;
  spec.digest(digest, record);
  digest.EndRow();
  return digest.Hex();
}

template <typename Record>
std::string RecordsSha256(const AppendOnlyTable<Record>& spec, std::vector<Record> records) {
  std::stable_sort(records.begin(), records.end(),
                   [&](const Record& a, const Record& b) { return spec.device_of(a) < spec.device_of(b); });
  RowDigest digest;
  for (const Record& record : records) {
    spec.digest(digest, record);
    digest.EndRow();
  }
  return digest.Hex();
}

template <typename Record>
std::vector<Record> CentralRecords(PgConnection& central, const AppendOnlyTable<Record>& spec,
                                   const std::vector<std::string>& devices) {
  PgStatement statement(central,
                        spec.select_sql + " WHERE device_id = ANY (?1::text[]) ORDER BY " + spec.id_column);
  statement.Bind(1, std::string_view(TextArray(devices)));
  std::vector<Record> records;
  while (statement.Step()) records.push_back(spec.read_postgres(statement));
  return records;
}

template <typename Record>
TableTally CopyAppendOnly(Connection& station, PgConnection& central, const AppendOnlyTable<Record>& spec,
                          const std::vector<std::string>& devices) {
  std::vector<Record> rows;
  {
    Statement statement(station.handle(), spec.select_sql + " ORDER BY " + spec.id_column);
    while (statement.Step()) rows.push_back(spec.read_sqlite(statement));
  }
  TableTally tally;
  tally.table = spec.table;
  tally.station_rows = static_cast<std::int64_t>(rows.size());
  {
    PgTransaction transaction(central);
    // The devices' rows locked, as rivetd locks them to add a setting or a check: none appears meanwhile.
    CentralRows(central, "SELECT 1 FROM devices WHERE device_id = ANY (?1::text[]) FOR UPDATE", devices);
    std::map<std::string, int> central_left;  // row digest -> how many not yet matched
    std::map<std::string, std::string> device_of_digest;
    for (const Record& record : CentralRecords(central, spec, devices)) {
      const std::string digest = RecordDigest(spec, record);
      ++central_left[digest];
      device_of_digest[digest] = spec.device_of(record);
    }
    std::vector<const Record*> missing;
    for (const Record& record : rows) {
      if (int& left = central_left[RecordDigest(spec, record)]; left > 0) {
        --left;
      } else {
        missing.push_back(&record);
      }
    }
    for (const Record* record : missing) {
      for (const auto& [digest, left] : central_left) {
        if (left > 0 && device_of_digest[digest] == spec.device_of(*record)) {
          throw ConflictError("device '" + spec.device_of(*record) + "' has rows in the central " +
                              spec.table +
                              " that the station's lacks; appending the station's would change which is "
                              "the latest: migrate a station before pointing its rivetd at the central "
                              "database");
        }
      }
    }
    PgStatement insert(central, spec.insert_sql);
    for (const Record* record : missing) {
      const PgStatementReset reset(insert);
      spec.bind_postgres(insert, *record);
      insert.Step();
    }
    transaction.Commit();
    tally.copied = static_cast<std::int64_t>(missing.size());
  }
  const std::vector<Record> stored = CentralRecords(central, spec, devices);
  tally.central_rows = static_cast<std::int64_t>(stored.size());
  tally.station_sha256 = RecordsSha256(spec, rows);
  tally.central_sha256 = RecordsSha256(spec, stored);
  return tally;
}

const AppendOnlyTable<DeviceCheckSetting> kCheckSettingsTable{
    "device_check_settings",
    SelectDeviceCheckSettingsSql(),
    "setting_id",
    InsertDeviceCheckSettingSql(),
    &ReadDeviceCheckSetting<Statement>,
    &ReadDeviceCheckSetting<PgStatement>,
    &BindDeviceCheckSetting<RowDigest>,
    &BindDeviceCheckSetting<PgStatement>,
    [](const DeviceCheckSetting& s) -> const std::string& { return s.device_id; }};

const AppendOnlyTable<DeviceCheckRecord> kChecksTable{
    "device_checks",
    SelectDeviceChecksSql(),
    "check_id",
    InsertDeviceCheckSql(),
    &ReadDeviceCheck<Statement>,
    &ReadDeviceCheck<PgStatement>,
    &BindDeviceCheck<RowDigest>,
    &BindDeviceCheck<PgStatement>,
    [](const DeviceCheckRecord& c) -> const std::string& { return c.device_id; }};

// After the measurements (a flag refers to one by its result id, the same in both databases).
const AppendOnlyTable<AssignableCauseRecord> kAssignableCausesTable{
    "assignable_causes",
    SelectAssignableCausesSql(),
    "flag_id",
    InsertAssignableCauseSql(),
    &ReadAssignableCause<Statement>,
    &ReadAssignableCause<PgStatement>,
    &BindAssignableCause<RowDigest>,
    &BindAssignableCause<PgStatement>,
    [](const AssignableCauseRecord& r) -> const std::string& { return r.device_id; }};

// The four tables of measurements, digested from records read back through a repository.
struct MeasurementDigests {
  RowDigest measurements, projectors, points, acquisitions;
  void Add(const MeasurementRecord& record) {
    BindMeasurement(measurements, record);
    measurements.EndRow();
    // The measurement_id of each database is its own; 0 stands for it in both.
    BindProjector(projectors, 0, 0, record.result.red);
    projectors.EndRow();
    BindProjector(projectors, 0, 1, record.result.blue);
    projectors.EndRow();
    points.Bind(0, static_cast<std::int64_t>(kPointEncoding));
    points.Bind(0, static_cast<std::int64_t>(record.result.points.size()));
    points.BindBlob(0, EncodePoints(record.result.points));
    points.EndRow();
    if (record.acquisition) {
      BindAcquisition(acquisitions, 0, *record.acquisition);
      acquisitions.EndRow();
    }
  }
};

// The station's result ids, oldest first (the order they are copied in).
std::vector<std::string> StationResultIds(Repository& station) {
  std::vector<std::string> ids;
  station.ExportMeasurements({}, false, [&](const MeasurementRecord& record) {
    ids.push_back(record.result_id);
    return true;
  });
  std::reverse(ids.begin(), ids.end());  // the export is newest first
  return ids;
}

std::vector<TableTally> CopyMeasurements(Connection& station_db, Repository& station,
                                         PgConnection& central_db, Repository& central,
                                         const std::function<void(const std::string&)>& progress) {
  const std::vector<std::string> ids = StationResultIds(station);
  const std::vector<std::string> stored_ids = FirstColumn(
      CentralRows(central_db, "SELECT result_id FROM measurements WHERE result_id = ANY (?1::text[])", ids));
  const std::set<std::string> stored(stored_ids.begin(), stored_ids.end());
  std::int64_t copied = 0, copied_acquisitions = 0;
  for (const std::string& id : ids) {
    if (stored.count(id) != 0) continue;
    const MeasurementRecord record = station.GetMeasurement(id, true);
    std::optional<std::vector<std::uint8_t>> image;
    if (record.image_archived) image = station.GetArchivedImage(record.image_sha256);
    const InsertOutcome outcome = central.AddMeasurement(record, image ? &*image : nullptr);
    if (outcome.replayed) {
      throw ConflictError("request id '" + record.context.request_id + "' of the station's measurement " +
                          id + " is stored centrally as measurement " + outcome.record.result_id);
    }
    ++copied;
    if (record.acquisition) ++copied_acquisitions;
    if (progress && copied % 1000 == 0) progress("copied " + std::to_string(copied) + " measurements");
  }
  MeasurementDigests station_digest, central_digest;
  for (const std::string& id : ids) {
    station_digest.Add(station.GetMeasurement(id, true));
    try {
      central_digest.Add(central.GetMeasurement(id, true));
    } catch (const NotFoundError&) {  // counted as missing below
    }
  }
  const std::string by_result =
      " JOIN measurements m USING (measurement_id) WHERE m.result_id = ANY (?1::text[])";
  const auto tally = [&](const char* table, std::int64_t copied_rows, const RowDigest& from,
                         const RowDigest& to, const std::string& central_count_sql) {
    TableTally t{table,
                 StationCount(station_db, table),
                 CentralCount(central_db, central_count_sql, ids),
                 copied_rows,
                 from.Hex(),
                 to.Hex()};
    return t;
  };
  return {
      tally("measurements", copied, station_digest.measurements, central_digest.measurements,
            "SELECT COUNT(*) FROM measurements WHERE result_id = ANY (?1::text[])"),
      tally("projector_results", 2 * copied, station_digest.projectors, central_digest.projectors,
            "SELECT COUNT(*) FROM projector_results" + by_result),
      tally("measurement_points", copied, station_digest.points, central_digest.points,
            "SELECT COUNT(*) FROM measurement_points" + by_result),
      tally("measurement_acquisitions", copied_acquisitions, station_digest.acquisitions,
            central_digest.acquisitions, "SELECT COUNT(*) FROM measurement_acquisitions" + by_result),
  };
}

std::vector<std::string> StationImageHashes(Connection& station_db) {
  std::vector<std::string> hashes =
      FirstColumn(StationRows(station_db, "SELECT sha256 FROM archived_images"));
  std::sort(hashes.begin(), hashes.end());
  return hashes;
}

// Which of the station's frames the central database has.
std::set<std::string> CentralImageHashes(Connection& station_db, PgConnection& central_db) {
  const std::vector<std::string> present = FirstColumn(
      CentralRows(central_db, "SELECT sha256 FROM archived_images WHERE sha256 = ANY (?1::text[])",
                  StationImageHashes(station_db)));
  return {present.begin(), present.end()};
}

// Frames by content hash: those the measurements did not bring (none refers to them) copied
// with their stored time; every one compared byte for byte through its digest. `before`: the
// station's frames the central database had before this run (copied counts the rest).
TableTally CopyImages(Connection& station_db, Repository& station, PgConnection& central_db,
                      Repository& central, const std::set<std::string>& before) {
  const std::vector<std::string> hashes = StationImageHashes(station_db);
  const std::set<std::string> stored = CentralImageHashes(station_db, central_db);
  TableTally tally;
  tally.table = "archived_images";
  tally.station_rows = static_cast<std::int64_t>(hashes.size());
  tally.copied = static_cast<std::int64_t>(stored.size() - before.size());
  {
    Statement stored_at(station_db.handle(), "SELECT stored_at_us FROM archived_images WHERE sha256 = ?1");
    PgStatement insert(
        central_db,
        "INSERT INTO archived_images (sha256, size_bytes, stored_at_us, data) VALUES (?1, ?2, ?3, ?4)"
        " ON CONFLICT (sha256) DO NOTHING RETURNING 1");
    for (const std::string& sha256 : hashes) {
      if (stored.count(sha256) != 0) continue;
      const std::optional<std::vector<std::uint8_t>> data = station.GetArchivedImage(sha256);
      const StatementReset reset_time(stored_at);
      stored_at.Bind(1, std::string_view(sha256));
      if (!data || !stored_at.Step()) continue;  // cannot happen: the station's own list
      const PgStatementReset reset(insert);
      insert.Bind(1, std::string_view(sha256));
      insert.Bind(2, static_cast<std::int64_t>(data->size()));
      insert.Bind(3, stored_at.ColumnInt64(0));
      insert.BindBlob(4, *data);
      if (insert.Step() && before.count(sha256) == 0) ++tally.copied;
    }
  }
  RowDigest from, to;
  for (const std::string& sha256 : hashes) {
    for (auto& [repository, digest] :
         {std::pair<Repository*, RowDigest*>{&station, &from}, {&central, &to}}) {
      const std::optional<std::vector<std::uint8_t>> data = repository->GetArchivedImage(sha256);
      if (!data) continue;
      digest->Bind(0, std::string_view(sha256));
      digest->BindBlob(0, *data);
      digest->EndRow();
    }
  }
  tally.central_rows = to.rows();
  tally.station_sha256 = from.Hex();
  tally.central_sha256 = to.Hex();
  return tally;
}

}  // namespace

bool MigrationReport::Verified() const {
  return std::all_of(tables.begin(), tables.end(), [](const TableTally& t) { return t.Matches(); });
}

MigrationReport MigrateSqliteToPostgres(const std::string& sqlite_path, const std::string& postgres_uri,
                                        const std::function<void(const std::string&)>& progress) {
  if (!std::filesystem::is_regular_file(sqlite_path)) {
    throw std::invalid_argument("no rivet database at '" + sqlite_path + "' (give the station's rivet.db)");
  }
  if (!IsPostgresUri(postgres_uri)) {
    throw std::invalid_argument("'" + postgres_uri + "' is not a postgresql:// URI");
  }
  // The repositories first: each brings its database to the newest schema.
  const std::unique_ptr<Repository> station = OpenRepository(sqlite_path);
  const std::unique_ptr<Repository> central = OpenRepository(postgres_uri);
  Connection station_db(sqlite_path);
  PgConnection central_db(postgres_uri);

  const std::vector<std::string> devices =
      FirstColumn(StationRows(station_db, "SELECT device_id FROM devices ORDER BY device_id"));
  MigrationReport report;
  {
    PgTransaction transaction(central_db);
    report.tables.push_back(
        CopyKeyedTable(station_db, central_db, "devices", "device_id, created_at_us", 2, devices));
    report.tables.push_back(
        CopyKeyedTable(station_db, central_db, "calibrations",
                       "device_id, version, created_at_us, calibrated_at, software_version,"
                       " pillars_sha256, flat_sha256, calibration_json, created_by",
                       9, devices));
    // Another calibration under a station's device and version (or versions the station lacks):
    // the station's activations and measurements would then name calibrations they were not
    // made with. Nothing is copied (the transaction rolls back).
    if (const TableTally& calibrations = report.tables.back(); !calibrations.Matches()) {
      throw ConflictError(
          "the central database holds calibrations of the station's devices that differ from "
          "the station's (station " +
          std::to_string(calibrations.station_rows) + " rows, central " +
          std::to_string(calibrations.central_rows) +
          " rows, their digests differ): the two histories disagree; nothing was copied");
    }
    transaction.Commit();
  }
  if (progress) progress("calibrations copied");
  report.tables.push_back(CopyActivations(station_db, central_db, devices));
  report.tables.push_back(CopyAppendOnly(station_db, central_db, kCheckSettingsTable, devices));
  report.tables.push_back(CopyAppendOnly(station_db, central_db, kChecksTable, devices));
  const std::set<std::string> images_before = CentralImageHashes(station_db, central_db);
  for (TableTally& tally : CopyMeasurements(station_db, *station, central_db, *central, progress))
    report.tables.push_back(std::move(tally));
  report.tables.push_back(CopyImages(station_db, *station, central_db, *central, images_before));
  report.tables.push_back(CopyAppendOnly(station_db, central_db, kAssignableCausesTable, devices));
  // The planner's statistics now, not when autovacuum next looks (about a minute): a central
  // database filled by this copy had none, and then planned the newest-first page of 50 of 10,000
  // results as a scan and sort of every row (47 ms instead of 1.5; storage_bench, docs/service.md).
  central_db.Execute("ANALYZE");
  if (progress) progress("statistics updated");
  return report;
}

}  // namespace rivet::storage
