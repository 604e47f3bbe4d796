#pragma once
// The column lists (storage/rows/measurement_columns.h) as templates over the statement type, and
// the binding and reading made from them: written once, instantiated by each library for the
// statement type it links (RIVET_MEASUREMENT_COLUMNS_FOR: SQLite's Statement in
// storage/sqlite/statement_columns.cc, PgStatement in storage/postgres/pg_statement_columns.cc; the
// binding half for RowDigest in storage/rows/measurement_columns.cc), so that the shared rows link
// neither SQLite nor libpq. Include it only where a list is instantiated.
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "storage/errors.h"
#include "storage/rows/measurement_columns.h"

namespace rivet::storage {
namespace detail {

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

inline core::Verdict ParseVerdict(const std::string& text) {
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
      Bool<M, S>("head_circle_from_rim", RIVET_FIELD(result.head_circle_from_rim)),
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
  summary.max_uncertainty_um = s.ColumnDouble(22);
  summary.decision_rule = core::ParseDecisionRule(s.ColumnText(23));
  return summary;
}
#undef RIVET_FIELD

}  // namespace detail

template <typename S>
std::span<const TableColumn<MeasurementRecord, S>> StudyColumnsOf() {
  return detail::AllStudyColumns<S>();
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

template <typename S>
void BindMeasurementWithRows(S& statement, const MeasurementRecord& record, int point_encoding,
                             std::span<const std::uint8_t> points_blob) {
  int index = 1;
  for (const auto& column : detail::AllMeasurementColumns<S>()) column.bind(statement, index++, record);
  for (const core::ProjectorOutcome* outcome : {&record.result.red, &record.result.blue}) {
    for (const auto& column : detail::AllProjectorColumns<S>()) column.bind(statement, index++, *outcome);
  }
  statement.Bind(index++, static_cast<std::int64_t>(point_encoding));
  statement.Bind(index++, static_cast<std::int64_t>(record.result.points.size()));
  statement.BindBlob(index++, points_blob);
  statement.Bind(index++, std::string_view(record.acquisition ? "true" : "false"));
  for (const auto& column : detail::AllAcquisitionColumns<S>()) {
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
  for (const auto& column : detail::AllMeasurementColumns<S>()) column.bind(statement, index++, record);
}

template <typename S>
void BindProjector(S& statement, std::int64_t measurement_id, int projector,
                   const core::ProjectorOutcome& outcome) {
  statement.Bind(1, measurement_id);
  statement.Bind(2, static_cast<std::int64_t>(projector));
  int index = 3;
  for (const auto& column : detail::AllProjectorColumns<S>()) column.bind(statement, index++, outcome);
}

template <typename S>
MeasurementRow ReadMeasurementRow(const S& statement, bool with_points) {
  MeasurementRow row;
  int column = 0;
  row.measurement_id = statement.ColumnInt64(column++);
  ReadStored("measurement " + std::to_string(row.measurement_id), [&] {
    for (const auto& field : detail::AllMeasurementColumns<S>()) field.read(statement, column++, row.record);
    for (const auto& field : detail::AllProjectorColumns<S>())
      field.read(statement, column++, row.record.result.red);
    for (const auto& field : detail::AllProjectorColumns<S>())
      field.read(statement, column++, row.record.result.blue);
  });
  if (!statement.ColumnIsNull(column)) {  // else no acquisition row
    ReadStored("acquisition of measurement " + std::to_string(row.measurement_id), [&] {
      core::Acquisition& acquisition = row.record.acquisition.emplace();
      int field_column = column + 1;
      for (const auto& field : detail::AllAcquisitionColumns<S>())
        field.read(statement, field_column++, acquisition);
    });
  }
  column += 1 + static_cast<int>(detail::AllAcquisitionColumns<S>().size());
  if (with_points && !statement.ColumnIsNull(column)) {  // else a measurement without a points row
    row.record.result.points =
        DecodeStoredPoints(row.measurement_id, static_cast<int>(statement.ColumnInt64(column)),
                           statement.ColumnBlob(column + 1));
  }
  return row;
}

template <typename S>
void BindAcquisition(S& statement, std::int64_t measurement_id, const core::Acquisition& acquisition) {
  statement.Bind(1, measurement_id);
  int index = 2;
  for (const auto& column : detail::AllAcquisitionColumns<S>()) column.bind(statement, index++, acquisition);
}

template <typename S>
MeasurementSummary ReadSummaryRow(const S& s) {
  return ReadStored("measurement " + s.ColumnText(0), [&] { return detail::SummaryFromRow(s); });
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

// Everything above that binds and reads, for one statement type `S`: in the one file of the
// library that links S's database. (S is a type: (S) would not compile.)
// NOLINTBEGIN(bugprone-macro-parentheses)
#define RIVET_MEASUREMENT_COLUMNS_FOR(S)                                                          \
  template std::span<const TableColumn<MeasurementRecord, S>> StudyColumnsOf<S>();                \
  template void ReadStudyTags<S>(const S&, int, std::string&, std::string&, std::optional<int>&); \
  template void BindMeasurement<S>(S&, const MeasurementRecord&);                                 \
  template void BindProjector<S>(S&, std::int64_t, int, const core::ProjectorOutcome&);           \
  template void BindMeasurementWithRows<S>(S&, const MeasurementRecord&, int,                     \
                                           std::span<const std::uint8_t>);                        \
  template MeasurementRow ReadMeasurementRow<S>(const S&, bool);                                  \
  template MeasurementSummary ReadSummaryRow<S>(const S&);                                        \
  template void BindAcquisition<S>(S&, std::int64_t, const core::Acquisition&);                   \
  template void BindFilter<S>(S&, const MeasurementFilter&, const std::optional<PageKey>&);
// NOLINTEND(bugprone-macro-parentheses)

}  // namespace rivet::storage
