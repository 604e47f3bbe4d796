#include "storage/rows/measurement_columns.h"

#include <array>
#include <stdexcept>

#include "storage/postgres/postgres.h"
#include "storage/rows/point_codec.h"
#include "storage/rows/row_digest.h"

namespace rivet::storage {
namespace {

// Column kinds. `Access` is a captureless lambda returning a reference to the field, for a const
// record when binding and a mutable one when reading.
template <typename Record, typename Access, typename S>
struct Codec {
  using Bind = void (*)(S&, int, const Record&);
  using Read = void (*)(const S&, int, Record&);
  static constexpr Bind BindText = [](S& s, int i, const Record& r) {
    s.Bind(i, std::string_view(Access{}(r)));
  };
  static constexpr Read ReadText = [](const S& s, int c, Record& r) { Access{}(r) = s.ColumnText(c); };
  static constexpr Bind BindReal = [](S& s, int i, const Record& r) {
    s.Bind(i, static_cast<double>(Access{}(r)));
  };
  static constexpr Read ReadReal = [](const S& s, int c, Record& r) { Access{}(r) = s.ColumnDouble(c); };
  static constexpr Bind BindInteger = [](S& s, int i, const Record& r) {
    s.Bind(i, static_cast<std::int64_t>(Access{}(r)));
  };
  static constexpr Read ReadInteger = [](const S& s, int c, Record& r) {
    using Field = std::remove_reference_t<decltype(Access{}(r))>;
    Access{}(r) = static_cast<Field>(s.ColumnInt64(c));
  };
  static constexpr Read ReadBool = [](const S& s, int c, Record& r) { Access{}(r) = s.ColumnInt64(c) != 0; };
  static constexpr Bind BindOptionalReal = [](S& s, int i, const Record& r) {
    if (const auto& value = Access{}(r)) {
      s.Bind(i, *value);
    } else {
      s.BindNull(i);
    }
  };
  static constexpr Read ReadOptionalReal = [](const S& s, int c, Record& r) {
    Access{}(r) = s.ColumnIsNull(c) ? std::nullopt : std::optional<double>(s.ColumnDouble(c));
  };
};

// One helper a kind, for either table: Text<Record>("name", RIVET_FIELD(field)).
template <typename Record, typename S, typename Access>
TableColumn<Record, S> Text(const char* name, Access) {
  return {name, Codec<Record, Access, S>::BindText, Codec<Record, Access, S>::ReadText};
}
template <typename Record, typename S, typename Access>
TableColumn<Record, S> Real(const char* name, Access) {
  return {name, Codec<Record, Access, S>::BindReal, Codec<Record, Access, S>::ReadReal};
}
template <typename Record, typename S, typename Access>
TableColumn<Record, S> Integer(const char* name, Access) {
  return {name, Codec<Record, Access, S>::BindInteger, Codec<Record, Access, S>::ReadInteger};
}
template <typename Record, typename S, typename Access>
TableColumn<Record, S> Bool(const char* name, Access) {
  return {name, Codec<Record, Access, S>::BindInteger, Codec<Record, Access, S>::ReadBool};
}
template <typename Record, typename S, typename Access>
TableColumn<Record, S> OptionalReal(const char* name, Access) {
  return {name, Codec<Record, Access, S>::BindOptionalReal, Codec<Record, Access, S>::ReadOptionalReal};
}
// A field stored as its name: bound as Name(value), read back by Parse (which refuses a name it
// does not know).
template <typename Record, typename S, auto Name, auto Parse, typename Access>
TableColumn<Record, S> Named(const char* name, Access) {
  return {name, [](S& s, int i, const Record& r) { s.Bind(i, std::string_view(Name(Access{}(r)))); },
          [](const S& s, int c, Record& r) { Access{}(r) = Parse(s.ColumnText(c)); }};
}

core::Verdict ParseVerdict(const std::string& text) {
  if (text == "PASS") return core::Verdict::kPass;
  if (text == "FAIL") return core::Verdict::kFail;
  if (text == "INCONCLUSIVE") return core::Verdict::kInconclusive;
  throw std::runtime_error("stored verdict '" + text + "' is unknown");
}

// The columns whose encoding is not a plain copy of the field.
template <typename S>
TableColumn<MeasurementRecord, S> RequestIdColumn() {
  return {"request_id",
          [](S& s, int i, const MeasurementRecord& r) {
            // NULL, not '', when there is none: UNIQUE then allows any number of them.
            if (r.context.request_id.empty()) {
              s.BindNull(i);
            } else {
              s.Bind(i, std::string_view(r.context.request_id));
            }
          },
          [](const S& s, int c, MeasurementRecord& r) { r.context.request_id = s.ColumnText(c); }};
}

template <typename S>
TableColumn<MeasurementRecord, S> ArchivedImageColumn() {
  return {"archived_image_sha256",
          [](S& s, int i, const MeasurementRecord& r) {
            if (r.image_archived) {
              s.Bind(i, std::string_view(r.image_sha256));
            } else {
              s.BindNull(i);
            }
          },
          [](const S& s, int c, MeasurementRecord& r) { r.image_archived = !s.ColumnIsNull(c); }};
}

// A field's accessor, for a const record when binding and a mutable one when reading.
#define RIVET_FIELD(path) ([](auto& r) -> auto& { return r.path; })  // NOLINT(bugprone-macro-parentheses)

template <typename S>
const std::vector<TableColumn<MeasurementRecord, S>>& AllMeasurementColumns() {
  using M = MeasurementRecord;
  static const std::vector<TableColumn<MeasurementRecord, S>> columns = {
      Text<M, S>("result_id", RIVET_FIELD(result_id)),
      RequestIdColumn<S>(),
      Integer<M, S>("created_at_us", RIVET_FIELD(created_at_us)),
      Text<M, S>("aircraft_program", RIVET_FIELD(context.aircraft_program)),
      Text<M, S>("aircraft_serial", RIVET_FIELD(context.aircraft_serial)),
      Text<M, S>("part_number", RIVET_FIELD(context.part_number)),
      Text<M, S>("rivet_id", RIVET_FIELD(context.rivet_id)),
      Text<M, S>("device_id", RIVET_FIELD(context.device_id)),
      Text<M, S>("station", RIVET_FIELD(context.station)),
      Text<M, S>("operator_id", RIVET_FIELD(context.operator_id)),
      OptionalReal<M, S>("part_x_mm", RIVET_FIELD(context.part_x_mm)),
      OptionalReal<M, S>("part_y_mm", RIVET_FIELD(context.part_y_mm)),
      Integer<M, S>("calibration_version", RIVET_FIELD(calibration_version)),
      Text<M, S>("software_version", RIVET_FIELD(software_version)),
      Text<M, S>("image_sha256", RIVET_FIELD(image_sha256)),
      Integer<M, S>("image_width_px", RIVET_FIELD(image_width_px)),
      Integer<M, S>("image_height_px", RIVET_FIELD(image_height_px)),
      Bool<M, S>("simulated", RIVET_FIELD(simulated)),
      ArchivedImageColumn<S>(),
      Real<M, S>("acquisition_ms", RIVET_FIELD(acquisition_ms)),
      Real<M, S>("processing_ms", RIVET_FIELD(processing_ms)),
      Named<M, S, core::VerdictName, ParseVerdict>("verdict", RIVET_FIELD(result.verdict)),
      Text<M, S>("reason", RIVET_FIELD(result.reason)),
      Named<M, S, core::MethodName, core::ParseMethod>("method", RIVET_FIELD(result.method)),
      Named<M, S, core::DecisionRuleName, core::ParseDecisionRule>("decision_rule",
                                                                   RIVET_FIELD(result.decision_rule)),
      Real<M, S>("tolerance_um", RIVET_FIELD(result.tolerance_um)),
      Real<M, S>("mean_height_um", RIVET_FIELD(result.statistics.mean_height_um)),
      Real<M, S>("max_abs_height_um", RIVET_FIELD(result.statistics.max_abs_height_um)),
      Real<M, S>("out_of_tolerance_pct", RIVET_FIELD(result.statistics.out_of_tolerance_pct)),
      Integer<M, S>("rivet_point_count", RIVET_FIELD(result.statistics.rivet_point_count)),
      Integer<M, S>("skin_point_count", RIVET_FIELD(result.statistics.skin_point_count)),
      Real<M, S>("head_tilt_deg", RIVET_FIELD(result.statistics.head_tilt_deg)),
      Real<M, S>("head_tilt_direction_deg", RIVET_FIELD(result.statistics.head_tilt_direction_deg)),
      Real<M, S>("mean_uncertainty_um", RIVET_FIELD(result.mean_uncertainty_um)),
      Real<M, S>("max_uncertainty_um", RIVET_FIELD(result.max_uncertainty_um)),
      Bool<M, S>("head_found", RIVET_FIELD(result.head_found)),
      Real<M, S>("head_centre_u_px", RIVET_FIELD(result.head_centre_u_px)),
      Real<M, S>("head_centre_v_px", RIVET_FIELD(result.head_centre_v_px)),
      Real<M, S>("head_diameter_px", RIVET_FIELD(result.head_diameter_px)),
      Real<M, S>("red_blue_difference_um", RIVET_FIELD(result.red_blue_difference_um)),
      Real<M, S>("channels_ms", RIVET_FIELD(result.times.channels_ms)),
      Real<M, S>("crossings_ms", RIVET_FIELD(result.times.crossings_ms)),
      Real<M, S>("grid_ms", RIVET_FIELD(result.times.grid_ms)),
      Real<M, S>("heights_ms", RIVET_FIELD(result.times.heights_ms)),
      Real<M, S>("total_ms", RIVET_FIELD(result.times.total_ms)),
      Named<M, S, core::GridUseName, core::ParseGridUse>("grids", RIVET_FIELD(result.grids)),
      Named<M, S, FrameSourceName, ParseFrameSource>("frame_source", RIVET_FIELD(frame_source)),
      Bool<M, S>("unverified", RIVET_FIELD(unverified)),
      Named<M, S, core::HeadModelName, core::ParseHeadModel>("head_model", RIVET_FIELD(result.head_model)),
      Real<M, S>("head_coverage", RIVET_FIELD(result.head_coverage)),
      Real<M, S>("head_model_max_abs_um", RIVET_FIELD(result.head_model_max_abs_um)),
  };
  static const std::vector<TableColumn<MeasurementRecord, S>> with_study = [] {
    std::vector<TableColumn<MeasurementRecord, S>> all = columns;
    for (const auto& column : StudyColumnsOf<S>()) all.push_back(column);
    return all;
  }();
  return with_study;
}

template <typename S>
const std::vector<TableColumn<core::ProjectorOutcome, S>>& AllProjectorColumns() {
  using P = core::ProjectorOutcome;
  static const std::vector<TableColumn<core::ProjectorOutcome, S>> columns = {
      Text<P, S>("name", RIVET_FIELD(name)),
      Bool<P, S>("usable", RIVET_FIELD(usable)),
      Text<P, S>("problem", RIVET_FIELD(problem)),
      Real<P, S>("mean_height_um", RIVET_FIELD(statistics.mean_height_um)),
      Real<P, S>("max_abs_height_um", RIVET_FIELD(statistics.max_abs_height_um)),
      Real<P, S>("out_of_tolerance_pct", RIVET_FIELD(statistics.out_of_tolerance_pct)),
      Integer<P, S>("rivet_point_count", RIVET_FIELD(statistics.rivet_point_count)),
      Integer<P, S>("skin_point_count", RIVET_FIELD(statistics.skin_point_count)),
      Real<P, S>("head_tilt_deg", RIVET_FIELD(statistics.head_tilt_deg)),
      Real<P, S>("head_tilt_direction_deg", RIVET_FIELD(statistics.head_tilt_direction_deg)),
      Real<P, S>("reference_sigma_um", RIVET_FIELD(reference_sigma_um)),
      Bool<P, S>("lattice_fitted", RIVET_FIELD(lattice_fitted)),
      Real<P, S>("pattern_offset_across_px", RIVET_FIELD(pattern_offset_across_px)),
      Integer<P, S>("saturated_crossing_count", RIVET_FIELD(saturated_crossing_count)),
      Integer<P, S>("mislocated_crossing_count", RIVET_FIELD(mislocated_crossing_count)),
  };
  return columns;
}

template <typename S>
const std::vector<TableColumn<core::Acquisition, S>>& AllAcquisitionColumns() {
  using A = core::Acquisition;
  static const std::vector<TableColumn<A, S>> columns = {
      Text<A, S>("camera_vendor", RIVET_FIELD(camera_vendor)),
      Text<A, S>("camera_model", RIVET_FIELD(camera_model)),
      Text<A, S>("camera_serial", RIVET_FIELD(camera_serial)),
      Text<A, S>("pixel_format", RIVET_FIELD(pixel_format)),
      Real<A, S>("exposure_us", RIVET_FIELD(exposure_us)),
      Real<A, S>("gain", RIVET_FIELD(gain)),
      Text<A, S>("gain_feature", RIVET_FIELD(gain_feature)),
      Integer<A, S>("camera_timestamp_ns", RIVET_FIELD(camera_timestamp_ns)),
      Integer<A, S>("received_at_us", RIVET_FIELD(received_at_us)),
      Integer<A, S>("frame_id", RIVET_FIELD(frame_id)),
      Integer<A, S>("discarded_buffers", RIVET_FIELD(discarded_buffers)),
  };
  return columns;
}

#undef RIVET_FIELD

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

std::span<const MeasurementColumn> MeasurementColumns() { return AllMeasurementColumns<Statement>(); }
std::span<const ProjectorColumn> ProjectorColumns() { return AllProjectorColumns<Statement>(); }

std::string InsertMeasurementSql() {
  return "INSERT INTO measurements (" + NameList(MeasurementColumns(), "") + ") VALUES (" +
         ParameterList(1, MeasurementColumns().size()) + ")";
}

std::string InsertProjectorSql() {
  return "INSERT INTO projector_results (measurement_id, projector, " + NameList(ProjectorColumns(), "") +
         ") VALUES (" + ParameterList(1, ProjectorColumns().size() + 2) + ")";
}

std::string InsertMeasurementWithRowsSql() {
  const std::size_t measurement = MeasurementColumns().size();
  const std::size_t projector = ProjectorColumns().size();
  const auto projector_insert = [&](const char* name, int number, std::size_t first) {
    return std::string(name) + " AS (INSERT INTO projector_results (measurement_id, projector, " +
           NameList(ProjectorColumns(), "") + ") SELECT measurement_id, " + std::to_string(number) + ", " +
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
         NameList(AcquisitionColumns(), "") + ") SELECT measurement_id, " +
         ParameterList(has_acquisition + 1, AcquisitionColumns().size()) + " FROM m WHERE ?" +
         std::to_string(has_acquisition) + "::boolean) SELECT measurement_id FROM m";
}

template <typename S>
void BindMeasurementWithRows(S& statement, const MeasurementRecord& record, int point_encoding,
                             std::span<const std::uint8_t> points_blob) {
  int index = 1;
  for (const auto& column : AllMeasurementColumns<S>()) column.bind(statement, index++, record);
  for (const core::ProjectorOutcome* outcome : {&record.result.red, &record.result.blue}) {
    for (const auto& column : AllProjectorColumns<S>()) column.bind(statement, index++, *outcome);
  }
  statement.Bind(index++, static_cast<std::int64_t>(point_encoding));
  statement.Bind(index++, static_cast<std::int64_t>(record.result.points.size()));
  statement.BindBlob(index++, points_blob);
  statement.Bind(index++, std::string_view(record.acquisition ? "true" : "false"));
  for (const auto& column : AllAcquisitionColumns<S>()) {
    if (record.acquisition) {
      column.bind(statement, index, *record.acquisition);
    } else {
      statement.BindNull(index);
    }
    ++index;
  }
}

template <typename S>
void BindMeasurement(S& statement, const MeasurementRecord& record) {
  int index = 1;
  for (const auto& column : AllMeasurementColumns<S>()) column.bind(statement, index++, record);
}

template <typename S>
void BindProjector(S& statement, std::int64_t measurement_id, int projector,
                   const core::ProjectorOutcome& outcome) {
  statement.Bind(1, measurement_id);
  statement.Bind(2, static_cast<std::int64_t>(projector));
  int index = 3;
  for (const auto& column : AllProjectorColumns<S>()) column.bind(statement, index++, outcome);
}

// The acquisition comes in the same row (NULL columns for a frame no camera of ours took): one
// query a page, not one more per record, which on PostgreSQL was a round trip each (a page of 500
// of one part took 31 ms instead of 7.5).
std::string SelectMeasurementSql(bool with_points) {
  return "SELECT m.measurement_id, " + NameList(MeasurementColumns(), "m.") + ", " +
         NameList(ProjectorColumns(), "red.") + ", " + NameList(ProjectorColumns(), "blue.") +
         ", a.measurement_id, " + NameList(AcquisitionColumns(), "a.") +
         (with_points ? ", p.encoding, p.points" : "") +
         " FROM measurements m"
         " JOIN projector_results red ON red.measurement_id = m.measurement_id AND red.projector = 0"
         " JOIN projector_results blue ON blue.measurement_id = m.measurement_id AND blue.projector = 1"
         " LEFT JOIN measurement_acquisitions a ON a.measurement_id = m.measurement_id" +
         (with_points ? " LEFT JOIN measurement_points p ON p.measurement_id = m.measurement_id" : "");
}

template <typename S>
MeasurementRow ReadMeasurementRow(const S& statement, bool with_points) {
  MeasurementRow row;
  int column = 0;
  row.measurement_id = statement.ColumnInt64(column++);
  ReadStored("measurement " + std::to_string(row.measurement_id), [&] {
    for (const auto& field : AllMeasurementColumns<S>()) field.read(statement, column++, row.record);
    for (const auto& field : AllProjectorColumns<S>()) field.read(statement, column++, row.record.result.red);
    for (const auto& field : AllProjectorColumns<S>())
      field.read(statement, column++, row.record.result.blue);
  });
  if (!statement.ColumnIsNull(column)) {  // else no acquisition row
    ReadStored("acquisition of measurement " + std::to_string(row.measurement_id), [&] {
      core::Acquisition& acquisition = row.record.acquisition.emplace();
      int field_column = column + 1;
      for (const auto& field : AllAcquisitionColumns<S>()) field.read(statement, field_column++, acquisition);
    });
  }
  column += 1 + static_cast<int>(AllAcquisitionColumns<S>().size());
  if (with_points && !statement.ColumnIsNull(column)) {  // else a measurement without a points row
    row.record.result.points = DecodeStoredPoints(
        row.measurement_id, static_cast<int>(statement.ColumnInt64(column)), statement.ColumnBlob(column + 1));
  }
  return row;
}

std::span<const AcquisitionColumn> AcquisitionColumns() { return AllAcquisitionColumns<Statement>(); }

std::string InsertAcquisitionSql() {
  return "INSERT INTO measurement_acquisitions (measurement_id, " + NameList(AcquisitionColumns(), "") +
         ") VALUES (" + ParameterList(1, AcquisitionColumns().size() + 1) + ")";
}

template <typename S>
void BindAcquisition(S& statement, std::int64_t measurement_id, const core::Acquisition& acquisition) {
  statement.Bind(1, measurement_id);
  int index = 2;
  for (const auto& column : AllAcquisitionColumns<S>()) column.bind(statement, index++, acquisition);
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
         "m.rivet_point_count, m.grids, m.part_number, m.study_id, m.appraiser, m.trial, m.unverified "
         "FROM measurements m";
}

namespace {

template <typename S>
MeasurementSummary SummaryFromRow(const S& s) {
  MeasurementSummary summary;
  summary.result_id = s.ColumnText(0);
  summary.created_at_us = s.ColumnInt64(1);
  summary.aircraft_serial = s.ColumnText(2);
  summary.rivet_id = s.ColumnText(3);
  summary.device_id = s.ColumnText(4);
  summary.calibration_version = static_cast<int>(s.ColumnInt64(5));
  if (!s.ColumnIsNull(6)) summary.part_x_mm = s.ColumnDouble(6);
  if (!s.ColumnIsNull(7)) summary.part_y_mm = s.ColumnDouble(7);
  summary.verdict = ParseVerdict(s.ColumnText(8));
  summary.reason = s.ColumnText(9);
  summary.tolerance_um = s.ColumnDouble(10);
  summary.mean_height_um = s.ColumnDouble(11);
  summary.max_abs_height_um = s.ColumnDouble(12);
  summary.mean_uncertainty_um = s.ColumnDouble(13);
  summary.out_of_tolerance_pct = s.ColumnDouble(14);
  summary.rivet_point_count = static_cast<int>(s.ColumnInt64(15));
  summary.grids = core::ParseGridUse(s.ColumnText(16));
  summary.part_number = s.ColumnText(17);
  ReadStudyTags(s, 18, summary.study_id, summary.appraiser, summary.trial);
  summary.unverified = s.ColumnInt64(21) != 0;
  return summary;
}

}  // namespace

template <typename S>
MeasurementSummary ReadSummaryRow(const S& s) {
  return ReadStored("measurement " + s.ColumnText(0), [&] { return SummaryFromRow(s); });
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

template <typename S>
void BindFilter(S& statement, const MeasurementFilter& filter, const std::optional<PageKey>& cursor) {
  if (!filter.part_number.empty()) statement.Bind(1, std::string_view(filter.part_number));
  if (!filter.aircraft_serial.empty()) statement.Bind(2, std::string_view(filter.aircraft_serial));
  if (!filter.rivet_id.empty()) statement.Bind(3, std::string_view(filter.rivet_id));
  if (!filter.device_id.empty()) statement.Bind(4, std::string_view(filter.device_id));
  if (filter.calibration_version) statement.Bind(5, static_cast<std::int64_t>(*filter.calibration_version));
  if (filter.verdict) statement.Bind(6, std::string_view(core::VerdictName(*filter.verdict)));
  if (filter.created_from_us) statement.Bind(7, *filter.created_from_us);
  if (filter.created_to_us) statement.Bind(8, *filter.created_to_us);
  if (cursor) {
    statement.Bind(9, cursor->created_at_us);
    statement.Bind(10, cursor->measurement_id);
  }
}

// The two databases' statements (storage/sqlite/sqlite.h, storage/postgres/postgres.h).
#define RIVET_MEASUREMENT_COLUMNS_FOR(S)                                                \
  template void BindMeasurement<S>(S&, const MeasurementRecord&);                       \
  template void BindProjector<S>(S&, std::int64_t, int, const core::ProjectorOutcome&); \
  template void BindMeasurementWithRows<S>(S&, const MeasurementRecord&, int,           \
                                           std::span<const std::uint8_t>);              \
  template MeasurementRow ReadMeasurementRow<S>(const S&, bool);                        \
  template MeasurementSummary ReadSummaryRow<S>(const S&);                              \
  template void BindAcquisition<S>(S&, std::int64_t, const core::Acquisition&);         \
  template void BindFilter<S>(S&, const MeasurementFilter&, const std::optional<PageKey>&);
RIVET_MEASUREMENT_COLUMNS_FOR(Statement)
RIVET_MEASUREMENT_COLUMNS_FOR(PgStatement)
#undef RIVET_MEASUREMENT_COLUMNS_FOR
// The checksum of a copy (storage/rows/row_digest.h): the binding half only.
template void BindMeasurement<RowDigest>(RowDigest&, const MeasurementRecord&);
template void BindProjector<RowDigest>(RowDigest&, std::int64_t, int, const core::ProjectorOutcome&);
template void BindAcquisition<RowDigest>(RowDigest&, std::int64_t, const core::Acquisition&);

}  // namespace rivet::storage
