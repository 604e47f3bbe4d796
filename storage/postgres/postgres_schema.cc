#include "storage/postgres/postgres_schema.h"

#include <array>
#include <string>

namespace rivet::storage {
namespace {

// Types as in SQLite's STRICT tables: INTEGER -> bigint (times, ids) or integer (counts,
// versions), REAL -> double precision, TEXT -> text, BLOB -> bytea, the 0/1 INTEGER flags ->
// boolean. SQLite's rowid keys become identity columns; an index that SQLite extends with the
// rowid implicitly names measurement_id explicitly here, for the same newest-first order.
constexpr std::array kMigrations = {
    Migration{1, "devices: the measuring heads known to this database",
              R"sql(
CREATE TABLE devices (
  device_id     text PRIMARY KEY,   -- serial of the measuring head, e.g. "RH-0001"
  created_at_us bigint NOT NULL     -- first seen, microseconds since the Unix epoch, UTC
);
)sql"},
    Migration{2, "calibrations, activations, measurements, projector results, points, image archive",
              R"sql(
-- Immutable, versioned per device: a new calibration is a new version, never an update.
CREATE TABLE calibrations (
  device_id        text NOT NULL REFERENCES devices (device_id),
  version          integer NOT NULL CHECK (version >= 1),
  created_at_us    bigint NOT NULL,
  calibrated_at    text NOT NULL,
  software_version text NOT NULL,
  pillars_sha256   text NOT NULL,
  flat_sha256      text NOT NULL,
  calibration_json json NOT NULL,   -- json keeps the text as written and refuses what is not JSON
  PRIMARY KEY (device_id, version)
);
CREATE INDEX calibrations_by_source_images ON calibrations (pillars_sha256, flat_sha256);

-- Append-only: a device's active version is its latest activation.
CREATE TABLE calibration_activations (
  activation_id    bigint GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
  device_id        text NOT NULL,
  version          integer NOT NULL,
  activated_at_us  bigint NOT NULL,
  FOREIGN KEY (device_id, version) REFERENCES calibrations (device_id, version)
);
CREATE INDEX calibration_activations_by_device ON calibration_activations (device_id, activation_id);

-- Content-addressed frames: one row per distinct frame, however many measurements refer to it.
CREATE TABLE archived_images (
  sha256         text PRIMARY KEY CHECK (sha256 ~ '^[0-9a-f]{64}$'),
  size_bytes     bigint NOT NULL CHECK (size_bytes = octet_length(data)),
  stored_at_us   bigint NOT NULL,
  data           bytea NOT NULL
);

-- Immutable: a re-measured rivet is a new row; the latest row is the rivet's current status.
CREATE TABLE measurements (
  measurement_id          bigint GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
  result_id               text NOT NULL UNIQUE CHECK (result_id <> ''),
  request_id              text UNIQUE CHECK (request_id <> ''),   -- idempotency key, NULL = none
  created_at_us           bigint NOT NULL,
  aircraft_program        text NOT NULL,
  aircraft_serial         text NOT NULL,
  part_number             text NOT NULL,
  rivet_id                text NOT NULL,
  device_id               text NOT NULL CHECK (device_id <> ''),
  station                 text NOT NULL,
  operator_id             text NOT NULL,
  part_x_mm               double precision,
  part_y_mm               double precision,
  calibration_version     integer NOT NULL,
  software_version        text NOT NULL,
  image_sha256            text NOT NULL CHECK (image_sha256 ~ '^[0-9a-f]{64}$'),
  image_width_px          integer NOT NULL CHECK (image_width_px >= 0),
  image_height_px         integer NOT NULL CHECK (image_height_px >= 0),
  simulated               boolean NOT NULL,
  archived_image_sha256   text REFERENCES archived_images (sha256)
                            CHECK (archived_image_sha256 IS NULL OR archived_image_sha256 = image_sha256),
  acquisition_ms          double precision NOT NULL CHECK (acquisition_ms >= 0),
  processing_ms           double precision NOT NULL CHECK (processing_ms >= 0),
  verdict                 text NOT NULL CHECK (verdict IN ('PASS', 'FAIL', 'INCONCLUSIVE')),
  reason                  text NOT NULL,
  method                  text NOT NULL CHECK (method IN ('paper', 'default')),
  decision_rule           text NOT NULL CHECK (decision_rule IN ('iso14253', 'simple')),
  tolerance_um            double precision NOT NULL CHECK (tolerance_um > 0),
  mean_height_um          double precision NOT NULL,
  max_abs_height_um       double precision NOT NULL CHECK (max_abs_height_um >= 0),
  out_of_tolerance_pct    double precision NOT NULL CHECK (out_of_tolerance_pct BETWEEN 0 AND 100),
  rivet_point_count       integer NOT NULL CHECK (rivet_point_count >= 0),
  skin_point_count        integer NOT NULL CHECK (skin_point_count >= 0),
  head_tilt_deg           double precision NOT NULL,
  head_tilt_direction_deg double precision NOT NULL,
  mean_uncertainty_um     double precision NOT NULL CHECK (mean_uncertainty_um >= 0),
  max_uncertainty_um      double precision NOT NULL CHECK (max_uncertainty_um >= 0),
  head_found              boolean NOT NULL,
  head_centre_u_px        double precision NOT NULL,
  head_centre_v_px        double precision NOT NULL,
  head_diameter_px        double precision NOT NULL CHECK (head_diameter_px >= 0),
  red_blue_difference_um  double precision NOT NULL,
  channels_ms             double precision NOT NULL,
  crossings_ms            double precision NOT NULL,
  grid_ms                 double precision NOT NULL,
  heights_ms              double precision NOT NULL,
  total_ms                double precision NOT NULL,
  FOREIGN KEY (device_id, calibration_version) REFERENCES calibrations (device_id, version)
);
CREATE INDEX measurements_by_time ON measurements (created_at_us, measurement_id);
CREATE INDEX measurements_by_part ON measurements (part_number, created_at_us, measurement_id);
CREATE INDEX measurements_by_rivet ON measurements (aircraft_serial, rivet_id, created_at_us, measurement_id);
CREATE INDEX measurements_by_device ON measurements (device_id, created_at_us, measurement_id);

-- The two projectors' outcomes of each measurement: 0 red, 1 blue.
CREATE TABLE projector_results (
  measurement_id          bigint NOT NULL REFERENCES measurements (measurement_id),
  projector               smallint NOT NULL CHECK (projector IN (0, 1)),
  name                    text NOT NULL,
  usable                  boolean NOT NULL,
  problem                 text NOT NULL,
  mean_height_um          double precision NOT NULL,
  max_abs_height_um       double precision NOT NULL,
  out_of_tolerance_pct    double precision NOT NULL,
  rivet_point_count       integer NOT NULL CHECK (rivet_point_count >= 0),
  skin_point_count        integer NOT NULL CHECK (skin_point_count >= 0),
  head_tilt_deg           double precision NOT NULL,
  head_tilt_direction_deg double precision NOT NULL,
  reference_sigma_um      double precision NOT NULL,
  PRIMARY KEY (measurement_id, projector)
);

-- The measured points of one measurement as one bytea (storage/rows/point_codec.h, encoding 1).
CREATE TABLE measurement_points (
  measurement_id  bigint PRIMARY KEY REFERENCES measurements (measurement_id),
  encoding        integer NOT NULL CHECK (encoding = 1),
  point_count     integer NOT NULL CHECK (point_count >= 0),
  points          bytea NOT NULL CHECK (octet_length(points) = 21 * point_count)
);

-- Records are never changed in place: every correction is a new row. Statement triggers, so
-- that TRUNCATE (which fires no row trigger) is refused as well as UPDATE and DELETE.
CREATE FUNCTION rivet_refuse_change() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
  RAISE EXCEPTION '%', TG_ARGV[0] USING ERRCODE = 'restrict_violation';
END $$;
CREATE TRIGGER calibrations_immutable BEFORE UPDATE OR DELETE OR TRUNCATE ON calibrations
  FOR EACH STATEMENT EXECUTE FUNCTION rivet_refuse_change('calibrations are immutable: store a new version');
CREATE TRIGGER calibration_activations_append_only BEFORE UPDATE OR DELETE OR TRUNCATE ON calibration_activations
  FOR EACH STATEMENT EXECUTE FUNCTION rivet_refuse_change('calibration activations are append-only: activate again');
CREATE TRIGGER measurements_immutable BEFORE UPDATE OR DELETE OR TRUNCATE ON measurements
  FOR EACH STATEMENT EXECUTE FUNCTION rivet_refuse_change('measurements are immutable: store a new measurement');
CREATE TRIGGER projector_results_immutable BEFORE UPDATE OR DELETE OR TRUNCATE ON projector_results
  FOR EACH STATEMENT EXECUTE FUNCTION rivet_refuse_change('measurements are immutable: store a new measurement');
CREATE TRIGGER measurement_points_immutable BEFORE UPDATE OR DELETE OR TRUNCATE ON measurement_points
  FOR EACH STATEMENT EXECUTE FUNCTION rivet_refuse_change('measurements are immutable: store a new measurement');
CREATE TRIGGER archived_images_immutable BEFORE UPDATE ON archived_images
  FOR EACH STATEMENT EXECUTE FUNCTION rivet_refuse_change('archived images are content-addressed and never change');
)sql"},
    Migration{3, "grid use; per projector: lattice fitted, pattern offset, saturated crossings",
              R"sql(
ALTER TABLE measurements ADD COLUMN grids text NOT NULL DEFAULT 'none'
  CHECK (grids IN ('none', 'both', 'red_only', 'blue_only'));
ALTER TABLE projector_results ADD COLUMN lattice_fitted boolean NOT NULL DEFAULT false;
ALTER TABLE projector_results ADD COLUMN pattern_offset_across_px double precision NOT NULL DEFAULT 0;
ALTER TABLE projector_results ADD COLUMN saturated_crossing_count integer NOT NULL DEFAULT 0
  CHECK (saturated_crossing_count >= 0);

-- The grid use of rows stored before this version follows from their projectors' usable flags
-- (as in SQLite's migration 3). The one write to stored measurements: the trigger is disabled
-- for this statement within the migration's transaction (ALTER TABLE holds the table's
-- exclusive lock until the commit, so no other session sees it disabled).
ALTER TABLE measurements DISABLE TRIGGER measurements_immutable;
UPDATE measurements SET grids = (
  SELECT CASE WHEN red.usable AND blue.usable THEN 'both'
              WHEN red.usable THEN 'red_only'
              WHEN blue.usable THEN 'blue_only'
              ELSE 'none' END
  FROM projector_results red
  JOIN projector_results blue ON blue.measurement_id = red.measurement_id AND blue.projector = 1
  WHERE red.measurement_id = measurements.measurement_id AND red.projector = 0);
ALTER TABLE measurements ENABLE TRIGGER measurements_immutable;
)sql"},
    Migration{4, "who stored each calibration and who asked for each activation",
              R"sql(
ALTER TABLE calibrations ADD COLUMN created_by text NOT NULL DEFAULT 'unknown'
  CHECK (created_by <> '');
ALTER TABLE calibration_activations ADD COLUMN activated_by text NOT NULL DEFAULT 'unknown'
  CHECK (activated_by <> '');
)sql"},
    Migration{5, "where each measurement's frame came from", R"sql(
ALTER TABLE measurements ADD COLUMN frame_source text NOT NULL DEFAULT 'unknown'
  CHECK (frame_source IN ('unknown', 'request', 'camera'));
)sql"},
    Migration{6, "gauge study tags of a measurement: study id, appraiser, trial",
              R"sql(
-- As SQLite's migration 6: NULL, never '', when not set; appraiser and trial only with a study.
ALTER TABLE measurements ADD COLUMN study_id text CHECK (study_id IS NULL OR study_id <> '');
ALTER TABLE measurements ADD COLUMN appraiser text
  CHECK (appraiser IS NULL OR (appraiser <> '' AND study_id IS NOT NULL));
ALTER TABLE measurements ADD COLUMN trial integer
  CHECK (trial IS NULL OR (trial >= 1 AND study_id IS NOT NULL));
CREATE INDEX measurements_by_study ON measurements (study_id, created_at_us, measurement_id)
  WHERE study_id IS NOT NULL;
)sql"},
    Migration{7, "acquisition metadata of frames a GenICam camera took",
              R"sql(
-- As SQLite's migration 7: one row per measurement whose frame the server's camera took,
-- inserted by the same statement as its measurement; immutable like it.
CREATE TABLE measurement_acquisitions (
  measurement_id       bigint PRIMARY KEY REFERENCES measurements (measurement_id),
  camera_vendor        text NOT NULL,      -- GenICam DeviceVendorName
  camera_model         text NOT NULL,      -- DeviceModelName
  camera_serial        text NOT NULL,      -- DeviceSerialNumber
  pixel_format         text NOT NULL,      -- PFNC name of the delivered frame, e.g. 'BayerRG12'
  exposure_us          double precision NOT NULL CHECK (exposure_us >= 0),
  gain                 double precision NOT NULL,  -- in the unit of gain_feature
  gain_feature         text NOT NULL CHECK (gain_feature IN ('Gain', 'GainRaw', '')),
  camera_timestamp_ns  bigint NOT NULL,    -- the camera's clock
  received_at_us       bigint NOT NULL,    -- host clock, microseconds since the Unix epoch, UTC
  frame_id             bigint NOT NULL,
  discarded_buffers    integer NOT NULL CHECK (discarded_buffers >= 0)
);
CREATE TRIGGER measurement_acquisitions_immutable BEFORE UPDATE OR DELETE OR TRUNCATE ON measurement_acquisitions
  FOR EACH STATEMENT EXECUTE FUNCTION rivet_refuse_change('measurements are immutable: store a new measurement');
)sql"},
    Migration{
        8, "interim checks of each device on a reference artefact, their settings, unverified measurements",
        R"sql(
-- As SQLite's migration 8. The check settings of a device, append-only: the latest row is in force.
CREATE TABLE device_check_settings (
  setting_id               bigint GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
  device_id                text NOT NULL REFERENCES devices (device_id),
  interval_s               bigint NOT NULL CHECK (interval_s >= 1),            -- a check older than this is overdue
  mpe_um                   double precision NOT NULL CHECK (mpe_um > 0),       -- maximum permissible error
  max_repeatability_um     double precision NOT NULL CHECK (max_repeatability_um >= 0),  -- 0: not judged
  artefact_id              text NOT NULL CHECK (artefact_id <> ''),            -- the artefact's serial
  certified_height_um      double precision NOT NULL CHECK (certified_height_um > 0),
  certified_uncertainty_um double precision NOT NULL
                             CHECK (certified_uncertainty_um >= 0 AND certified_uncertainty_um < mpe_um),  -- k = 2
  set_by                   text NOT NULL CHECK (set_by <> ''),
  set_at_us                bigint NOT NULL                                     -- microseconds since the Unix epoch, UTC
);
CREATE INDEX device_check_settings_by_device ON device_check_settings (device_id, setting_id);
CREATE TRIGGER device_check_settings_append_only BEFORE UPDATE OR DELETE OR TRUNCATE ON device_check_settings
  FOR EACH STATEMENT EXECUTE FUNCTION rivet_refuse_change('check settings are append-only: store a new setting');

-- One row per interim check, immutable, with the settings in force then copied into it.
CREATE TABLE device_checks (
  check_id                 bigint GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
  device_id                text NOT NULL,
  calibration_version      integer NOT NULL,
  artefact_id              text NOT NULL CHECK (artefact_id <> ''),
  certified_height_um      double precision NOT NULL,
  certified_uncertainty_um double precision NOT NULL,       -- k = 2
  frame_count              integer NOT NULL CHECK (frame_count >= 1),
  measured_height_um       double precision NOT NULL,       -- mean over the frames (0 when a frame was not measured)
  bias_um                  double precision NOT NULL,       -- measured - certified
  repeatability_um         double precision NOT NULL CHECK (repeatability_um >= 0),  -- sample sd of the frames
  max_abs_error_um         double precision NOT NULL CHECK (max_abs_error_um >= 0),  -- worst frame
  mpe_um                   double precision NOT NULL CHECK (mpe_um > 0),
  passed                   boolean NOT NULL,
  reason                   text NOT NULL,
  checked_by               text NOT NULL CHECK (checked_by <> ''),
  checked_at_us            bigint NOT NULL,                 -- microseconds since the Unix epoch, UTC
  FOREIGN KEY (device_id, calibration_version) REFERENCES calibrations (device_id, version)
);
CREATE INDEX device_checks_by_device ON device_checks (device_id, check_id);
CREATE TRIGGER device_checks_immutable BEFORE UPDATE OR DELETE OR TRUNCATE ON device_checks
  FOR EACH STATEMENT EXECUTE FUNCTION rivet_refuse_change('device checks are immutable: run a new check');

-- A measurement made although its device's check had failed or was overdue, because the request
-- asked for it: true. Kept and listed, never counted in statistics. Rows stored before: false.
ALTER TABLE measurements ADD COLUMN unverified boolean NOT NULL DEFAULT false;
)sql"},
    Migration{9, "per projector: crossings dropped as off their node (mislocated)", R"sql(
-- As SQLite's migration 9.
ALTER TABLE projector_results ADD COLUMN mislocated_crossing_count integer NOT NULL DEFAULT 0
  CHECK (mislocated_crossing_count >= 0);
)sql"},
    Migration{10, "the head's model, coverage and model maximum", R"sql(
-- As SQLite's migration 10.
ALTER TABLE measurements ADD COLUMN head_model text NOT NULL DEFAULT 'none'
  CHECK (head_model IN ('none', 'plane', 'plane+dome', 'quadratic'));
ALTER TABLE measurements ADD COLUMN head_coverage double precision NOT NULL DEFAULT 0
  CHECK (head_coverage >= 0 AND head_coverage <= 1);
ALTER TABLE measurements ADD COLUMN head_model_max_abs_um double precision NOT NULL DEFAULT 0
  CHECK (head_model_max_abs_um >= 0);
ALTER TABLE measurements DISABLE TRIGGER measurements_immutable;
UPDATE measurements SET head_model = 'quadratic' WHERE method = 'default' AND head_found;
ALTER TABLE measurements ENABLE TRIGGER measurements_immutable;
)sql"},
    Migration{11, "the head's circle found on its rim", R"sql(
-- As SQLite's migration 11.
ALTER TABLE measurements ADD COLUMN head_circle_from_rim boolean NOT NULL DEFAULT false;
)sql"},
    Migration{12, "assignable causes of measurements, append-only", R"sql(
-- As SQLite's migration 12: the latest row of a result is in force; never updated or deleted.
CREATE TABLE assignable_causes (
  flag_id        bigint GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
  result_id      text NOT NULL REFERENCES measurements (result_id),
  device_id      text NOT NULL,
  flagged        boolean NOT NULL,
  reason         text NOT NULL CHECK (reason <> ''),
  flagged_by     text NOT NULL CHECK (flagged_by <> ''),
  flagged_at_us  bigint NOT NULL      -- microseconds since the Unix epoch, UTC
);
CREATE INDEX assignable_causes_by_result ON assignable_causes (result_id, flag_id);
CREATE TRIGGER assignable_causes_append_only BEFORE UPDATE OR DELETE OR TRUNCATE ON assignable_causes
  FOR EACH STATEMENT EXECUTE FUNCTION rivet_refuse_change('assignable causes are append-only: store a withdrawal');
)sql"},
    Migration{13, "part statistics and the parts list read from covering indexes", R"sql(
-- As SQLite's migration 13: a part's summaries and the parts list from an index alone (an
-- index-only scan where the visibility map allows: autovacuum marks an insert-only table's pages),
-- not from its rows, scattered among every other part's. The key keeps measurements_by_part's
-- order; the summary columns (SelectSummarySql) are carried in the leaves.
DROP INDEX measurements_by_part;
CREATE INDEX measurements_by_part ON measurements (part_number, created_at_us, measurement_id)
  INCLUDE (result_id, aircraft_serial, rivet_id, device_id, calibration_version, part_x_mm, part_y_mm,
           verdict, reason, tolerance_um, mean_height_um, max_abs_height_um, mean_uncertainty_um,
           out_of_tolerance_pct, rivet_point_count, grids, study_id, appraiser, trial, unverified,
           max_uncertainty_um, decision_rule);
CREATE INDEX measurements_by_part_rivet ON measurements (part_number, aircraft_serial, rivet_id, created_at_us);
)sql"},
};

// Any constant: the key of the advisory lock that serialises migrations of one database.
constexpr const char* kMigrationLock = "SELECT pg_advisory_xact_lock(7406412063)";

constexpr const char* kCreateVersionTable =
    "CREATE TABLE IF NOT EXISTS schema_migrations ("
    " version integer PRIMARY KEY, description text NOT NULL, applied_at_us bigint NOT NULL)";

}  // namespace

std::span<const Migration> PostgresMigrations() { return kMigrations; }

int PostgresSchemaVersion(PgConnection& connection) {
  PgStatement exists(connection, "SELECT to_regclass('schema_migrations') IS NOT NULL");
  exists.Step();
  if (exists.ColumnInt64(0) == 0) return 0;
  PgStatement version(connection, "SELECT COALESCE(MAX(version), 0) FROM schema_migrations");
  version.Step();
  return static_cast<int>(version.ColumnInt64(0));
}

int MigratePostgres(PgConnection& connection) {
  const int newest = kMigrations.back().version;
  for (;;) {
    PgTransaction transaction(connection);
    connection.Execute(kMigrationLock);
    connection.Execute(kCreateVersionTable);
    const int version = PostgresSchemaVersion(connection);
    if (version > newest) {
      throw PgError("the database has schema version " + std::to_string(version) +
                        "; this software knows versions up to " + std::to_string(newest) +
                        " (a newer rivetd migrated it?)",
                    "");
    }
    if (version == newest) {
      transaction.Commit();
      return version;
    }
    const Migration& next = kMigrations[static_cast<std::size_t>(version)];
    try {
      connection.Execute(next.sql);
    } catch (const std::exception& error) {
      throw PgError(
          "migration " + std::to_string(next.version) + " (" + next.description + ") failed: " + error.what(),
          "");
    }
    PgStatement record(connection,
                       "INSERT INTO schema_migrations (version, description, applied_at_us)"
                       " VALUES (?1, ?2, (extract(epoch FROM clock_timestamp()) * 1e6)::bigint)");
    record.Bind(1, static_cast<std::int64_t>(next.version));
    record.Bind(2, std::string_view(next.description));
    record.Step();
    transaction.Commit();
  }
}

}  // namespace rivet::storage
