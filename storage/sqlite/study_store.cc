// The rows the quality statistics read (core/stats/quality_statistics.h computes from them): a
// study's measurements by its tag, and the measurements of a control chart's series. Both read
// the summary columns only (no points, no projector rows), through an index: a study by
// measurements_by_study (migration 6), a chart by the part or device index.
#include "storage/postgres/postgres.h"
#include "storage/rows/measurement_columns.h"
#include "storage/rows/row_digest.h"
#include "storage/rows/session_queries.h"
#include "storage/sqlite/sqlite_repository.h"

namespace rivet::storage {
namespace {

// NULL, not '', when a tag is not set: the schema's CHECKs say a stored tag is never empty.
template <typename S>
void BindText(S& s, int i, const std::string& text) {
  if (text.empty()) {
    s.BindNull(i);
  } else {
    s.Bind(i, std::string_view(text));
  }
}

template <typename S>
const std::vector<TableColumn<MeasurementRecord, S>>& AllStudyColumns() {
  static const std::vector<TableColumn<MeasurementRecord, S>> columns = {
      {"study_id", [](S& s, int i, const MeasurementRecord& r) { BindText(s, i, r.context.study_id); },
       [](const S& s, int c, MeasurementRecord& r) { r.context.study_id = s.ColumnText(c); }},
      {"appraiser", [](S& s, int i, const MeasurementRecord& r) { BindText(s, i, r.context.appraiser); },
       [](const S& s, int c, MeasurementRecord& r) { r.context.appraiser = s.ColumnText(c); }},
      {"trial",
       [](S& s, int i, const MeasurementRecord& r) {
         if (r.context.trial) {
           s.Bind(i, static_cast<std::int64_t>(*r.context.trial));
         } else {
           s.BindNull(i);
         }
       },
       [](const S& s, int c, MeasurementRecord& r) {
         r.context.trial =
             s.ColumnIsNull(c) ? std::nullopt : std::optional<int>(static_cast<int>(s.ColumnInt64(c)));
       }},
  };
  return columns;
}

}  // namespace

template <typename S>
std::span<const TableColumn<MeasurementRecord, S>> StudyColumnsOf() {
  return AllStudyColumns<S>();
}

template <typename S>
void ReadStudyTags(const S& statement, int first, std::string& study_id, std::string& appraiser,
                   std::optional<int>& trial) {
  study_id = statement.ColumnText(first);
  appraiser = statement.ColumnText(first + 1);
  trial = statement.ColumnIsNull(first + 2)
              ? std::nullopt
              : std::optional<int>(static_cast<int>(statement.ColumnInt64(first + 2)));
}

template std::span<const TableColumn<MeasurementRecord, Statement>> StudyColumnsOf<Statement>();
template std::span<const TableColumn<MeasurementRecord, PgStatement>> StudyColumnsOf<PgStatement>();
// The checksum of a copy (storage/rows/row_digest.h) binds the study columns too.
template std::span<const TableColumn<MeasurementRecord, RowDigest>> StudyColumnsOf<RowDigest>();
template void ReadStudyTags<Statement>(const Statement&, int, std::string&, std::string&,
                                       std::optional<int>&);
template void ReadStudyTags<PgStatement>(const PgStatement&, int, std::string&, std::string&,
                                         std::optional<int>&);

std::vector<MeasurementSummary> SqliteRepository::Summaries(const MeasurementFilter& filter) {
  CheckSeriesFilter(filter);
  SessionPool::Lease session = pool_.Acquire();
  return ReadSeries(*session, filter);
}

std::vector<MeasurementSummary> SqliteRepository::StudyMeasurements(const std::string& study_id) {
  CheckStudyId(study_id);
  SessionPool::Lease session = pool_.Acquire();
  return ReadStudy(*session, study_id);
}

}  // namespace rivet::storage
