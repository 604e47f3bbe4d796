// The shared column lists (storage/rows/column_lists.h) on SQLite's Statement.
#include "storage/sqlite/statement_columns.h"

#include "storage/rows/column_lists.h"

namespace rivet::storage {

std::span<const MeasurementColumn> MeasurementColumns() { return detail::AllMeasurementColumns<Statement>(); }
std::span<const ProjectorColumn> ProjectorColumns() { return detail::AllProjectorColumns<Statement>(); }

RIVET_MEASUREMENT_COLUMNS_FOR(Statement)

}  // namespace rivet::storage
