#pragma once
// Where each field of a MeasurementRecord lives in the measurements and projector_results
// tables, in one list: the INSERT, the SELECT and the reading of a row are all made from it, so
// a field cannot be written to one column and read from another.
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "storage/page_token.h"
#include "storage/repository.h"
#include "storage/sqlite.h"

namespace rivet::storage {

template <typename Record>
struct TableColumn {
  const char* name;
  void (*bind)(Statement& statement, int index, const Record& record);
  void (*read)(const Statement& statement, int column, Record& record);
};
using MeasurementColumn = TableColumn<MeasurementRecord>;
using ProjectorColumn = TableColumn<core::ProjectorOutcome>;

// The measurements columns but measurement_id; the projector_results columns but the key.
std::span<const MeasurementColumn> MeasurementColumns();
std::span<const ProjectorColumn> ProjectorColumns();

// INSERT INTO measurements: ?1.. in MeasurementColumns() order.
std::string InsertMeasurementSql();
// INSERT INTO projector_results: ?1 measurement_id, ?2 projector, then ProjectorColumns().
std::string InsertProjectorSql();
void BindMeasurement(Statement& statement, const MeasurementRecord& record);
void BindProjector(Statement& statement, std::int64_t measurement_id, int projector,
                   const core::ProjectorOutcome& outcome);

// "SELECT <measurement_id, every column, red's and blue's columns> FROM measurements m JOIN ..."
// without WHERE; ReadMeasurementRow reads its row (points are read separately).
std::string SelectMeasurementSql();
struct MeasurementRow {
  std::int64_t measurement_id = 0;
  MeasurementRecord record;
};
MeasurementRow ReadMeasurementRow(const Statement& statement);

// The gauge-study columns (study_id, appraiser, trial; storage/study_store.cc), NULL when unset,
// appended to MeasurementColumns(); ReadStudyTags reads them from three columns from `first`.
std::span<const MeasurementColumn> StudyColumns();
void ReadStudyTags(const Statement& statement, int first, std::string& study_id, std::string& appraiser,
                   std::optional<int>& trial);

// measurement_acquisitions: INSERT with ?1 measurement_id then the fields, and the SELECT of one
// measurement's row (?1 measurement_id) that ReadAcquisitionRow reads.
std::string InsertAcquisitionSql();
void BindAcquisition(Statement& statement, std::int64_t measurement_id, const core::Acquisition& acquisition);
std::string SelectAcquisitionSql();
core::Acquisition ReadAcquisitionRow(const Statement& statement);

// The one rule of which stored measurements count in statistics (part statistics, studies,
// control charts): not those made unverified (a device whose interim check had failed or was
// overdue, measured because the request asked). An SQL condition on `m`.
inline constexpr const char* kCountsInStatisticsSql = "m.unverified = 0";

// "SELECT <the MeasurementSummary columns> FROM measurements m" without WHERE.
std::string SelectSummarySql();
MeasurementSummary ReadSummaryRow(const Statement& statement);

// Filters. Each combination of set fields is one query shape with its own statement, so that
// SQLite plans each with the index that fits (a catch-all "(?1 IS NULL OR part_number = ?1)"
// is planned once for all bindings and could use no index). Parameters have fixed numbers:
// ?1 part, ?2 serial, ?3 rivet, ?4 device, ?5 calibration version, ?6 verdict, ?7 from, ?8 to,
// ?9 and ?10 the page cursor, ?11 the page size.
inline constexpr int kPageSizeParameter = 11;
unsigned FilterShape(const MeasurementFilter& filter, bool with_cursor);
// " WHERE ..." (or "") for a shape.
std::string FilterWhereSql(unsigned shape);
// The whole query of one shape: a newest-first page of measurements (SelectMeasurementSql), and
// every summary of a part oldest first (SelectSummarySql).
std::string ListMeasurementsSql(unsigned shape);
std::string PartMeasurementsSql(unsigned shape);
void BindFilter(Statement& statement, const MeasurementFilter& filter, const std::optional<PageKey>& cursor);

}  // namespace rivet::storage
