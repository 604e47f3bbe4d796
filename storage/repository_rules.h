#pragma once
// What every Repository implementation checks and answers alike, whatever the database behind
// it (storage/sqlite/sqlite_repository.h, storage/postgres/postgres_repository.h): the checks on a record
// before it is stored, the messages of the errors, and the preparation of what is stored, written once.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/util/clock.h"
#include "storage/repository.h"
#include "storage/rows/page_token.h"

namespace rivet::storage {

inline constexpr int kMaxPageSize = 1000;
inline constexpr int kExportPageSize = 256;  // records held in memory at once while exporting

// Microseconds since the Unix epoch, UTC, now.
using core::NowUs;

// std::invalid_argument when an actor is empty: a change to a calibration is never anonymous.
void RequireActor(const std::string& actor, const char* what);

// A calibration as it will be stored: its record (version and activation still to be filled in)
// and its JSON text, read back before storing so that a calibration the reader would refuse never
// gets into the database (throws core::InvalidInputError naming the field).
struct CalibrationToStore {
  CalibrationRecord record;
  std::string json_text;
};
CalibrationToStore PrepareCalibration(const core::Calibration& calibration, const std::string& actor);

// The calibration columns every calibration query returns, then whether it is the active one
// (the version of the device's latest activation), who stored it, and who asked for the
// version's latest activation and when (NULL when it was never activated). SQL that SQLite and
// PostgreSQL both read; ReadCalibrationRow reads its row from either's statement.
inline constexpr const char* kSelectCalibrationSql =
    "SELECT c.device_id, c.version, c.created_at_us, c.calibration_json,"
    " c.version IS NOT DISTINCT FROM (SELECT a.version FROM calibration_activations a"
    "   WHERE a.device_id = c.device_id ORDER BY a.activation_id DESC LIMIT 1),"
    " c.created_by, last.activated_by, last.activated_at_us"
    " FROM calibrations c"
    " LEFT JOIN calibration_activations last ON last.activation_id ="
    "   (SELECT MAX(a.activation_id) FROM calibration_activations a"
    "    WHERE a.device_id = c.device_id AND a.version = c.version)";

template <typename S>
CalibrationRecord ReadCalibrationRow(const S& statement) {
  CalibrationRecord record;
  record.device_id = statement.ColumnText(0);
  record.version = static_cast<int>(statement.ColumnInt64(1));
  record.created_at_us = statement.ColumnInt64(2);
  record.calibration =
      ReadStored("calibration " + std::to_string(record.version) + " of device '" + record.device_id + "'",
                 [&] { return core::CalibrationFromJson(nlohmann::json::parse(statement.ColumnText(3))); });
  record.active = statement.ColumnInt64(4) != 0;
  record.created_by = statement.ColumnText(5);
  record.activated_by = statement.ColumnText(6);  // NULL (never activated): empty
  record.activated_at_us = statement.ColumnInt64(7);
  return record;
}

NotFoundError NoCalibration(const std::string& device_id);
NotFoundError NoCalibrationVersion(const std::string& device_id, int version);

// A measurement as it will be stored: checked (std::invalid_argument saying what is wrong), its
// points encoded, and the record as it will read back (points to float precision).
struct MeasurementToStore {
  MeasurementRecord record;
  std::vector<std::uint8_t> points_blob;
};
MeasurementToStore PrepareMeasurement(const MeasurementRecord& input,
                                      const std::vector<std::uint8_t>* archived_image);

// The answer to a retry under a stored request id: the stored record (replayed), or the
// ConflictError that ReplayMismatch calls for.
InsertOutcome AnswerRetry(MeasurementRecord stored, const MeasurementRecord& retry);
ConflictError ResultIdTaken(const std::string& result_id);

// Summaries: filter.part_number or filter.device_id is required, so that no call scans every
// row; StudyMeasurements: a study id. std::invalid_argument otherwise.
void CheckSeriesFilter(const MeasurementFilter& filter);
void CheckStudyId(const std::string& study_id);

// std::invalid_argument unless 1..kMaxPageSize.
void CheckPageSize(int page_size);

// One page of a newest-first listing, and the key of its last record when it is full.
struct RecordPage {
  std::vector<MeasurementRecord> records;
  std::optional<PageKey> last;  // set when the page is full: there may be more
};
using PageReader = std::function<RecordPage(const std::optional<PageKey>& after)>;
// ListMeasurements over any page reader: checks the page size, decodes the token (std::invalid_argument
// for a malformed one) and encodes the next.
MeasurementPage ListInPages(
    int page_size, const std::string& page_token,
    const std::function<RecordPage(int page_size, const std::optional<PageKey>& after)>& read_page);
// ExportMeasurements over any page reader: pages of kExportPageSize, each read before `sink`
// sees its records (so that a sink may call the repository), until `sink` returns false.
void ExportInPages(const std::function<RecordPage(const std::optional<PageKey>& after)>& read_page,
                   const std::function<bool(const MeasurementRecord&)>& sink);

// HealthProblem's answer for a database at schema `version` when this software serves `known`:
// empty when they agree.
std::string SchemaVersionProblem(int version, int known);

}  // namespace rivet::storage
