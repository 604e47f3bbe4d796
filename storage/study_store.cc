// The rows the quality statistics read (storage/quality_statistics.h computes from them): a
// study's measurements by its tag, and the measurements of a control chart's series. Both read
// the summary columns only (no points, no projector rows), through an index: a study by
// measurements_by_study (migration 6), a chart by the part or device index.
#include "storage/measurement_columns.h"
#include "storage/sqlite_repository.h"

namespace rivet::storage {
namespace {

// NULL, not '', when a tag is not set: the schema's CHECKs say a stored tag is never empty.
void BindText(Statement& s, int i, const std::string& text) {
  if (text.empty()) {
    s.BindNull(i);
  } else {
    s.Bind(i, std::string_view(text));
  }
}

const std::vector<MeasurementColumn>& AllStudyColumns() {
  static const std::vector<MeasurementColumn> columns = {
      {"study_id",
       [](Statement& s, int i, const MeasurementRecord& r) { BindText(s, i, r.context.study_id); },
       [](const Statement& s, int c, MeasurementRecord& r) { r.context.study_id = s.ColumnText(c); }},
      {"appraiser",
       [](Statement& s, int i, const MeasurementRecord& r) { BindText(s, i, r.context.appraiser); },
       [](const Statement& s, int c, MeasurementRecord& r) { r.context.appraiser = s.ColumnText(c); }},
      {"trial",
       [](Statement& s, int i, const MeasurementRecord& r) {
         if (r.context.trial) {
           s.Bind(i, static_cast<std::int64_t>(*r.context.trial));
         } else {
           s.BindNull(i);
         }
       },
       [](const Statement& s, int c, MeasurementRecord& r) {
         r.context.trial =
             s.ColumnIsNull(c) ? std::nullopt : std::optional<int>(static_cast<int>(s.ColumnInt64(c)));
       }},
  };
  return columns;
}

std::vector<MeasurementSummary> ReadSummaries(Statement& statement) {
  std::vector<MeasurementSummary> summaries;
  while (statement.Step()) summaries.push_back(ReadSummaryRow(statement));
  return summaries;
}

}  // namespace

std::span<const MeasurementColumn> StudyColumns() { return AllStudyColumns(); }

void ReadStudyTags(const Statement& statement, int first, std::string& study_id, std::string& appraiser,
                   std::optional<int>& trial) {
  study_id = statement.ColumnText(first);
  appraiser = statement.ColumnText(first + 1);
  trial = statement.ColumnIsNull(first + 2)
              ? std::nullopt
              : std::optional<int>(static_cast<int>(statement.ColumnInt64(first + 2)));
}

std::vector<MeasurementSummary> SqliteRepository::Summaries(const MeasurementFilter& filter) {
  if (filter.part_number.empty() && filter.device_id.empty()) {
    throw std::invalid_argument("a series of measurements needs a part number or a device id");
  }
  SessionPool::Lease session = pool_.Acquire();
  Statement& statement = session->PartStatement(FilterShape(filter, false));
  const StatementReset reset(statement);
  BindFilter(statement, filter, std::nullopt);
  return ReadSummaries(statement);
}

std::vector<MeasurementSummary> SqliteRepository::StudyMeasurements(const std::string& study_id) {
  if (study_id.empty()) throw std::invalid_argument("a study needs its study id");
  SessionPool::Lease session = pool_.Acquire();
  Statement& statement =
      session->Prepared(SelectSummarySql() + " WHERE m.study_id = ?1 AND " + kCountsInStatisticsSql +
                        " ORDER BY m.created_at_us, m.measurement_id");
  const StatementReset reset(statement);
  statement.Bind(1, std::string_view(study_id));
  return ReadSummaries(statement);
}

}  // namespace rivet::storage
