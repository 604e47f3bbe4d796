#pragma once
// The column lists on SQLite's Statement (storage/rows/measurement_columns.h), for the schema
// tests that write rows as older schema versions stored them.
#include <span>

#include "storage/rows/measurement_columns.h"
#include "storage/sqlite/sqlite.h"

namespace rivet::storage {

using MeasurementColumn = TableColumn<MeasurementRecord, Statement>;
using ProjectorColumn = TableColumn<core::ProjectorOutcome, Statement>;

// The measurements columns but measurement_id; the projector_results columns but the key.
std::span<const MeasurementColumn> MeasurementColumns();
std::span<const ProjectorColumn> ProjectorColumns();

}  // namespace rivet::storage
