// The rows the quality statistics read (core/stats/quality_statistics.h computes from them): a
// study's measurements by its tag, and the measurements of a control chart's series. Both read
// the summary columns only (no points, no projector rows), through an index: a study by
// measurements_by_study (migration 6), a chart by the part or device index.
#include "storage/rows/measurement_columns.h"
#include "storage/rows/session_queries.h"
#include "storage/sqlite/sqlite_repository.h"

namespace rivet::storage {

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
