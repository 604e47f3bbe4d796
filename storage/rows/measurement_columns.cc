#include "storage/rows/measurement_columns.h"

#include <array>
#include <stdexcept>

#include "storage/rows/column_lists.h"
#include "storage/rows/point_codec.h"
#include "storage/rows/row_digest.h"

namespace rivet::storage {
namespace {

// The column names, the same whatever the statement type: read off the lists this library
// instantiates (RowDigest's).
std::span<const TableColumn<MeasurementRecord, RowDigest>> MeasurementNames() {
  return detail::AllMeasurementColumns<RowDigest>();
}
std::span<const TableColumn<core::ProjectorOutcome, RowDigest>> ProjectorNames() {
  return detail::AllProjectorColumns<RowDigest>();
}
std::span<const TableColumn<core::Acquisition, RowDigest>> AcquisitionNames() {
  return detail::AllAcquisitionColumns<RowDigest>();
}

std::string ParameterList(int first, std::size_t count) {
  std::string list;
  for (std::size_t i = 0; i < count; ++i) {
    list += (i == 0 ? "?" : ", ?") + std::to_string(first + static_cast<int>(i));
  }
  return list;
}

template <typename Column>
std::string NameList(std::span<const Column> columns, const char* prefix) {
  std::string list;
  for (const Column& column : columns) {
    list += (list.empty() ? "" : ", ") + std::string(prefix) + column.name;
  }
  return list;
}

enum FilterBit : unsigned {
  kPartNumber = 1u << 0,
  kAircraftSerial = 1u << 1,
  kRivetId = 1u << 2,
  kDeviceId = 1u << 3,
  kCalibrationVersion = 1u << 4,
  kVerdict = 1u << 5,
  kCreatedFrom = 1u << 6,
  kCreatedTo = 1u << 7,
  kCursor = 1u << 8,
  kWithPoints = 1u << 9,  // not a filter: the page's points come joined in its rows
};

struct FilterTerm {
  FilterBit bit;
  const char* sql;
};

constexpr std::array kFilterTerms = {
    FilterTerm{kPartNumber, "m.part_number = ?1"},
    FilterTerm{kAircraftSerial, "m.aircraft_serial = ?2"},
    FilterTerm{kRivetId, "m.rivet_id = ?3"},
    FilterTerm{kDeviceId, "m.device_id = ?4"},
    FilterTerm{kCalibrationVersion, "m.calibration_version = ?5"},
    FilterTerm{kVerdict, "m.verdict = ?6"},
    FilterTerm{kCreatedFrom, "m.created_at_us >= ?7"},
    FilterTerm{kCreatedTo, "m.created_at_us <= ?8"},
    // Strictly after the cursor in newest-first order. The first term is a plain range an
    // index on created_at_us can seek to; the second only sorts out rows of the same time.
    FilterTerm{kCursor, "m.created_at_us <= ?9 AND (m.created_at_us < ?9 OR m.measurement_id < ?10)"},
};

}  // namespace

std::string InsertMeasurementSql() {
  return "INSERT INTO measurements (" + NameList(MeasurementNames(), "") + ") VALUES (" +
         ParameterList(1, MeasurementNames().size()) + ")";
}

std::string InsertProjectorSql() {
  return "INSERT INTO projector_results (measurement_id, projector, " + NameList(ProjectorNames(), "") +
         ") VALUES (" + ParameterList(1, ProjectorNames().size() + 2) + ")";
}

std::string InsertMeasurementWithRowsSql() {
  const std::size_t measurement = MeasurementNames().size();
  const std::size_t projector = ProjectorNames().size();
  const auto projector_insert = [&](const char* name, int number, std::size_t first) {
    return std::string(name) + " AS (INSERT INTO projector_results (measurement_id, projector, " +
           NameList(ProjectorNames(), "") + ") SELECT measurement_id, " + std::to_string(number) + ", " +
           ParameterList(static_cast<int>(first), projector) + " FROM m)";
  };
  const int points = static_cast<int>(measurement + 2 * projector + 1);
  // The acquisition row only when ?has_acquisition is true; its parameters are NULL otherwise.
  const int has_acquisition = points + 3;
  return "WITH m AS (" + InsertMeasurementSql() +
         " ON CONFLICT (request_id) DO NOTHING RETURNING measurement_id), " +
         projector_insert("red", 0, measurement + 1) + ", " +
         projector_insert("blue", 1, measurement + projector + 1) +
         ", points AS (INSERT INTO measurement_points (measurement_id, encoding, point_count, points)"
         " SELECT measurement_id, " +
         ParameterList(points, 3) +
         " FROM m), acquisition AS (INSERT INTO measurement_acquisitions (measurement_id, " +
         NameList(AcquisitionNames(), "") + ") SELECT measurement_id, " +
         ParameterList(has_acquisition + 1, AcquisitionNames().size()) + " FROM m WHERE ?" +
         std::to_string(has_acquisition) + "::boolean) SELECT measurement_id FROM m";
}

// The acquisition comes in the same row (NULL columns for a frame no camera of ours took): one
// query a page, not one more per record, which on PostgreSQL was a round trip each (a page of 500
// of one part took 31 ms instead of 7.5).
std::string SelectMeasurementSql(bool with_points) {
  return "SELECT m.measurement_id, " + NameList(MeasurementNames(), "m.") + ", " +
         NameList(ProjectorNames(), "red.") + ", " + NameList(ProjectorNames(), "blue.") +
         ", a.measurement_id, " + NameList(AcquisitionNames(), "a.") +
         (with_points ? ", p.encoding, p.points" : "") +
         " FROM measurements m"
         " JOIN projector_results red ON red.measurement_id = m.measurement_id AND red.projector = 0"
         " JOIN projector_results blue ON blue.measurement_id = m.measurement_id AND blue.projector = 1"
         " LEFT JOIN measurement_acquisitions a ON a.measurement_id = m.measurement_id" +
         (with_points ? " LEFT JOIN measurement_points p ON p.measurement_id = m.measurement_id" : "");
}

std::string InsertAcquisitionSql() {
  return "INSERT INTO measurement_acquisitions (measurement_id, " + NameList(AcquisitionNames(), "") +
         ") VALUES (" + ParameterList(1, AcquisitionNames().size() + 1) + ")";
}

std::vector<core::MeasuredPoint> DecodeStoredPoints(std::int64_t measurement_id, int encoding,
                                                    std::span<const std::uint8_t> blob) {
  return ReadStored("points of measurement " + std::to_string(measurement_id),
                    [&] { return DecodePoints(encoding, blob); });
}

std::string SelectSummarySql() {
  return "SELECT m.result_id, m.created_at_us, m.aircraft_serial, m.rivet_id, m.device_id, "
         "m.calibration_version, m.part_x_mm, m.part_y_mm, m.verdict, m.reason, m.tolerance_um, "
         "m.mean_height_um, m.max_abs_height_um, m.mean_uncertainty_um, m.out_of_tolerance_pct, "
         "m.rivet_point_count, m.grids, m.part_number, m.study_id, m.appraiser, m.trial, m.unverified, "
         "m.max_uncertainty_um, m.decision_rule "
         "FROM measurements m";
}

unsigned FilterShape(const MeasurementFilter& filter, bool with_cursor, bool with_points) {
  unsigned shape = with_points ? kWithPoints : 0u;
  if (!filter.part_number.empty()) shape |= kPartNumber;
  if (!filter.aircraft_serial.empty()) shape |= kAircraftSerial;
  if (!filter.rivet_id.empty()) shape |= kRivetId;
  if (!filter.device_id.empty()) shape |= kDeviceId;
  if (filter.calibration_version) shape |= kCalibrationVersion;
  if (filter.verdict) shape |= kVerdict;
  if (filter.created_from_us) shape |= kCreatedFrom;
  if (filter.created_to_us) shape |= kCreatedTo;
  if (with_cursor) shape |= kCursor;
  return shape;
}

std::string FilterWhereSql(unsigned shape) {
  std::string where;
  for (const FilterTerm& term : kFilterTerms) {
    if ((shape & term.bit) != 0) where += (where.empty() ? " WHERE " : " AND ") + std::string(term.sql);
  }
  return where;
}

std::string ListMeasurementsSql(unsigned shape) {
  return SelectMeasurementSql((shape & kWithPoints) != 0) + FilterWhereSql(shape) +
         " ORDER BY m.created_at_us DESC, m.measurement_id DESC LIMIT ?" + std::to_string(kPageSizeParameter);
}

std::string PartMeasurementsSql(unsigned shape) {
  const std::string where = FilterWhereSql(shape);
  return SelectSummarySql() + where + (where.empty() ? " WHERE " : " AND ") + kCountsInStatisticsSql +
         " ORDER BY m.created_at_us, m.measurement_id";
}

// Every result of the study, unverified ones too: a study lists them as excluded, and why
// (core/stats/quality_statistics.h, QualityExclusion), so that the engineer sees what to measure again.
std::string StudyMeasurementsSql() {
  return SelectSummarySql() + " WHERE m.study_id = ?1 ORDER BY m.created_at_us, m.measurement_id";
}

// The checksum of a copy (storage/rows/row_digest.h): the binding half only.
template std::span<const TableColumn<MeasurementRecord, RowDigest>> StudyColumnsOf<RowDigest>();
template void BindMeasurement<RowDigest>(RowDigest&, const MeasurementRecord&);
template void BindProjector<RowDigest>(RowDigest&, std::int64_t, int, const core::ProjectorOutcome&);
template void BindAcquisition<RowDigest>(RowDigest&, std::int64_t, const core::Acquisition&);

}  // namespace rivet::storage
