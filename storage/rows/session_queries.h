#pragma once
// The queries both repositories run the same way, on a session of either database: SQLite's
// Session (storage/sqlite/session.h) and PostgresSession (storage/postgres/postgres_repository.h) name their
// prepared statements alike, and their statements take the same calls, so each read or small
// write is written once here, for both. What differs between the two (transactions, locks,
// how a measurement is inserted) stays in each repository.
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "storage/repository_rules.h"
#include "storage/rows/measurement_columns.h"

namespace rivet::storage {

// The scope guard that resets a statement of the type (Statement::ResetScope, PgStatement::ResetScope).
template <typename S>
using ResetGuard = typename std::remove_reference_t<S>::ResetScope;

template <typename Session>
std::vector<core::MeasuredPoint> ReadPoints(Session& session, std::int64_t measurement_id) {
  auto& statement = session.select_points;
  const ResetGuard<decltype(statement)> reset(statement);
  statement.Bind(1, measurement_id);
  if (!statement.Step()) return {};
  return DecodeStoredPoints(measurement_id, static_cast<int>(statement.ColumnInt64(0)),
                            statement.ColumnBlob(1));
}

// By request id or result id (`statement` is one of the session's two lookups).
template <typename Session, typename S>
std::optional<MeasurementRecord> FindMeasurement(Session& session, S& statement, const std::string& key,
                                                 bool with_points) {
  std::optional<MeasurementRow> row;
  {
    const ResetGuard<S> reset(statement);
    statement.Bind(1, std::string_view(key));
    if (statement.Step()) row = ReadMeasurementRow(statement);
  }
  if (!row) return std::nullopt;
  if (with_points) row->record.result.points = ReadPoints(session, row->measurement_id);
  return std::move(row->record);
}

template <typename S>
bool Exists(S& statement, const std::string& text, std::optional<int> number = std::nullopt) {
  const ResetGuard<S> reset(statement);
  statement.Bind(1, std::string_view(text));
  if (number) statement.Bind(2, static_cast<std::int64_t>(*number));
  return statement.Step();
}

// A newest-first page of matches after `after`, inside the caller's snapshot.
template <typename Session>
RecordPage ReadPageRows(Session& session, const MeasurementFilter& filter, int page_size,
                        const std::optional<PageKey>& after, bool with_points) {
  std::vector<MeasurementRow> rows;
  {
    auto& statement = session.ListStatement(FilterShape(filter, after.has_value(), with_points));
    const ResetGuard<decltype(statement)> reset(statement);
    BindFilter(statement, filter, after);
    // One row more than asked: whether it exists says whether there is a next page.
    statement.Bind(kPageSizeParameter, static_cast<std::int64_t>(page_size) + 1);
    while (statement.Step()) rows.push_back(ReadMeasurementRow(statement, with_points));
  }
  RecordPage page;
  if (rows.size() > static_cast<std::size_t>(page_size)) {
    rows.pop_back();
    page.last = PageKey{rows.back().record.created_at_us, rows.back().measurement_id};
  }
  page.records.reserve(rows.size());
  for (MeasurementRow& row : rows) {
    page.records.push_back(std::move(row.record));
  }
  return page;
}

template <typename S>
std::vector<MeasurementSummary> ReadSummaries(S& statement) {
  std::vector<MeasurementSummary> summaries;
  while (statement.Step()) summaries.push_back(ReadSummaryRow(statement));
  return summaries;
}

// Summaries of a filter (part or device), oldest first.
template <typename Session>
std::vector<MeasurementSummary> ReadSeries(Session& session, const MeasurementFilter& filter) {
  auto& statement = session.PartStatement(FilterShape(filter, false));
  const ResetGuard<decltype(statement)> reset(statement);
  BindFilter(statement, filter, std::nullopt);
  return ReadSummaries(statement);
}

template <typename Session>
std::vector<MeasurementSummary> ReadStudy(Session& session, const std::string& study_id) {
  auto& statement = session.Prepared(StudyMeasurementsSql());
  const ResetGuard<decltype(statement)> reset(statement);
  statement.Bind(1, std::string_view(study_id));
  return ReadSummaries(statement);
}

template <typename Session>
std::vector<PartListing> ReadPartListings(Session& session) {
  auto& statement = session.list_parts;
  const ResetGuard<decltype(statement)> reset(statement);
  std::vector<PartListing> parts;
  while (statement.Step()) {
    PartListing& part = parts.emplace_back();
    part.part_number = statement.ColumnText(0);
    part.aircraft_count = static_cast<int>(statement.ColumnInt64(1));
    part.rivet_count = static_cast<int>(statement.ColumnInt64(2));
    part.measurement_count = static_cast<int>(statement.ColumnInt64(3));
    part.last_measured_at_us = statement.ColumnInt64(4);
  }
  return parts;
}

template <typename Session>
std::optional<std::vector<std::uint8_t>> ReadArchivedImage(Session& session, const std::string& sha256) {
  auto& statement = session.select_image;
  const ResetGuard<decltype(statement)> reset(statement);
  statement.Bind(1, std::string_view(sha256));
  if (!statement.Step()) return std::nullopt;
  return statement.ColumnBlob(0);
}

// --- calibrations ---

template <typename Session>
std::optional<int> ActiveVersion(Session& session, const std::string& device_id) {
  auto& statement = session.active_calibration_version;
  const ResetGuard<decltype(statement)> reset(statement);
  statement.Bind(1, std::string_view(device_id));
  if (!statement.Step()) return std::nullopt;
  return static_cast<int>(statement.ColumnInt64(0));
}

template <typename Session>
std::optional<CalibrationRecord> FindCalibration(Session& session, const std::string& device_id,
                                                 int version) {
  auto& statement = session.select_calibration;
  const ResetGuard<decltype(statement)> reset(statement);
  statement.Bind(1, std::string_view(device_id));
  statement.Bind(2, static_cast<std::int64_t>(version));
  if (!statement.Step()) return std::nullopt;
  return ReadCalibrationRow(statement);
}

template <typename Session>
NotFoundError CalibrationNotFound(Session& session, const std::string& device_id, int version) {
  if (!Exists(session.device_exists, device_id)) return NoCalibration(device_id);
  return NoCalibrationVersion(device_id, version);
}

// All versions of one device (every device when empty), oldest first.
template <typename Session>
std::vector<CalibrationRecord> ReadCalibrations(Session& session, const std::string& device_id) {
  auto& statement = session.list_calibrations;
  const ResetGuard<decltype(statement)> reset(statement);
  if (!device_id.empty()) statement.Bind(1, std::string_view(device_id));
  std::vector<CalibrationRecord> records;
  while (statement.Step()) records.push_back(ReadCalibrationRow(statement));
  return records;
}

// The device row and the version's row; the caller numbers `record.version` under its lock.
template <typename Session>
void InsertDevice(Session& session, const CalibrationRecord& record) {
  auto& statement = session.insert_device;
  const ResetGuard<decltype(statement)> reset(statement);
  statement.Bind(1, std::string_view(record.device_id));
  statement.Bind(2, record.created_at_us);
  statement.Step();
}

template <typename Session>
int NextCalibrationVersion(Session& session, const std::string& device_id) {
  auto& statement = session.next_calibration_version;
  const ResetGuard<decltype(statement)> reset(statement);
  statement.Bind(1, std::string_view(device_id));
  statement.Step();
  return static_cast<int>(statement.ColumnInt64(0));
}

template <typename Session>
void InsertCalibration(Session& session, const core::Calibration& calibration,
                       const CalibrationToStore& stored) {
  auto& statement = session.insert_calibration;
  const ResetGuard<decltype(statement)> reset(statement);
  statement.Bind(1, std::string_view(stored.record.device_id));
  statement.Bind(2, static_cast<std::int64_t>(stored.record.version));
  statement.Bind(3, stored.record.created_at_us);
  statement.Bind(4, std::string_view(calibration.created_at));
  statement.Bind(5, std::string_view(calibration.software_version));
  statement.Bind(6, std::string_view(calibration.pillars_sha256));
  statement.Bind(7, std::string_view(calibration.flat_sha256));
  statement.Bind(8, std::string_view(stored.json_text));
  statement.Bind(9, std::string_view(stored.record.created_by));
  statement.Step();
}

// Appends an activation; fills the record's activated_by and activated_at_us with it.
template <typename Session>
void InsertActivation(Session& session, CalibrationRecord& record, const std::string& actor) {
  record.activated_by = actor;
  record.activated_at_us = NowUs();
  auto& statement = session.insert_activation;
  const ResetGuard<decltype(statement)> reset(statement);
  statement.Bind(1, std::string_view(record.device_id));
  statement.Bind(2, static_cast<std::int64_t>(record.version));
  statement.Bind(3, record.activated_at_us);
  statement.Bind(4, std::string_view(actor));
  statement.Step();
}

template <typename Session>
void InsertImage(Session& session, const std::string& sha256, const std::vector<std::uint8_t>& image) {
  auto& statement = session.insert_image;
  const ResetGuard<decltype(statement)> reset(statement);
  statement.Bind(1, std::string_view(sha256));
  statement.Bind(2, static_cast<std::int64_t>(image.size()));
  statement.Bind(3, NowUs());
  statement.BindBlob(4, image);
  statement.Step();  // does nothing when the frame is already archived
}

}  // namespace rivet::storage
