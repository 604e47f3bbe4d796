#pragma once
// Where each field of a MeasurementRecord lives in the measurements and projector_results
// tables, in one list: the INSERT, the SELECT and the reading of a row are all made from it, so
// a field cannot be written to one column and read from another.
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "storage/repository.h"
#include "storage/rows/page_token.h"

namespace rivet::storage {

// `S` is the statement type of the database: SQLite's Statement (storage/sqlite/sqlite.h) or
// PgStatement (storage/postgres/postgres.h), which take the same calls; the functions below that
// bind or read are defined once (storage/rows/column_lists.h) and instantiated by each backend's
// library for its own, so the two databases store a field in the same column.
template <typename Record, typename S>
struct TableColumn {
  const char* name;
  void (*bind)(S& statement, int index, const Record& record);
  void (*read)(const S& statement, int column, Record& record);
};

// INSERT INTO measurements: ?1.. in the order of the measurements columns (but measurement_id).
std::string InsertMeasurementSql();
// INSERT INTO projector_results: ?1 measurement_id, ?2 projector, then the projector columns.
std::string InsertProjectorSql();
template <typename S>
void BindMeasurement(S& statement, const MeasurementRecord& record);
template <typename S>
void BindProjector(S& statement, std::int64_t measurement_id, int projector,
                   const core::ProjectorOutcome& outcome);

// PostgreSQL's one-statement insert of a measurement, its two projector rows and its points
// and its acquisition row when it has one (data-modifying WITH: one round trip and one implicit
// transaction instead of seven), returning the new measurement_id, or no row when the request id
// is already stored (ON CONFLICT DO NOTHING). Parameters: the measurement columns, red's and
// blue's projector columns, the points' encoding, count and blob, whether there is an
// acquisition, then its columns (NULL when there is none), bound by BindMeasurementWithRows.
std::string InsertMeasurementWithRowsSql();
template <typename S>
void BindMeasurementWithRows(S& statement, const MeasurementRecord& record, int point_encoding,
                             std::span<const std::uint8_t> points_blob);

// "SELECT <measurement_id, every column, red's and blue's columns, the acquisition's[, the points']>
// FROM measurements m JOIN ..." without WHERE; ReadMeasurementRow reads its row, with the same
// `with_points`. Joined, so that a page is one query, not one more per record (a round trip
// each on PostgreSQL).
std::string SelectMeasurementSql(bool with_points = false);
struct MeasurementRow {
  std::int64_t measurement_id = 0;
  MeasurementRecord record;
};
template <typename S>
MeasurementRow ReadMeasurementRow(const S& statement, bool with_points = false);
// A stored points blob (measurement_points.encoding, .points) decoded; a blob that does not
// decode is a stored row gone bad (ReadStored's error), naming the measurement.
std::vector<core::MeasuredPoint> DecodeStoredPoints(std::int64_t measurement_id, int encoding,
                                                    std::span<const std::uint8_t> blob);

// The gauge-study columns (study_id, appraiser, trial; storage/rows/column_lists.h), NULL when unset,
// appended to the measurements columns; ReadStudyTags reads them from three columns from `first`.
// Both for SQLite's Statement and PgStatement.
template <typename S>
std::span<const TableColumn<MeasurementRecord, S>> StudyColumnsOf();
template <typename S>
void ReadStudyTags(const S& statement, int first, std::string& study_id, std::string& appraiser,
                   std::optional<int>& trial);

// measurement_acquisitions: INSERT with ?1 measurement_id then the fields (SelectMeasurementSql
// reads them back, joined).
// Both for SQLite's Statement and PgStatement, from the one list of its columns.
std::string InsertAcquisitionSql();
template <typename S>
void BindAcquisition(S& statement, std::int64_t measurement_id, const core::Acquisition& acquisition);

// The one rule of which stored measurements count in statistics (part statistics, control
// charts): not those made unverified (a device whose interim check had failed or was overdue,
// measured because the request asked). An SQL condition on `m`. A study reads all its results
// and leaves these out by the same flag, listing them as excluded (QualityExclusion).
// (NOT: SQLite's 0/1 INTEGER and PostgreSQL's boolean read it alike.)
inline constexpr const char* kCountsInStatisticsSql = "NOT m.unverified";

// "SELECT <the MeasurementSummary columns> FROM measurements m" without WHERE.
std::string SelectSummarySql();
template <typename S>
MeasurementSummary ReadSummaryRow(const S& statement);

// Filters. Each combination of set fields is one query shape with its own statement, so that
// SQLite plans each with the index that fits (a catch-all "(?1 IS NULL OR part_number = ?1)"
// is planned once for all bindings and could use no index). Parameters have fixed numbers:
// ?1 part, ?2 serial, ?3 rivet, ?4 device, ?5 calibration version, ?6 verdict, ?7 from, ?8 to,
// ?9 and ?10 the page cursor, ?11 the page size.
inline constexpr int kPageSizeParameter = 11;
// `with_points`: the page's rows carry their points (ListMeasurementsSql joins them).
unsigned FilterShape(const MeasurementFilter& filter, bool with_cursor, bool with_points = false);
// " WHERE ..." (or "") for a shape.
std::string FilterWhereSql(unsigned shape);
// The whole query of one shape: a newest-first page of measurements (SelectMeasurementSql), and
// every summary of a part oldest first (SelectSummarySql).
std::string ListMeasurementsSql(unsigned shape);
std::string PartMeasurementsSql(unsigned shape);
// Every summary of one study (?1), oldest first.
std::string StudyMeasurementsSql();
template <typename S>
void BindFilter(S& statement, const MeasurementFilter& filter, const std::optional<PageKey>& cursor);

}  // namespace rivet::storage
