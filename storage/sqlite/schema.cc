#include "storage/sqlite/schema.h"

#include <array>

namespace rivet::storage {
namespace {

constexpr std::array kMigrations = {
    Migration{1, "devices: the measuring heads known to this database",
              R"sql(
CREATE TABLE devices (
  device_id     TEXT PRIMARY KEY NOT NULL,   -- serial of the measuring head, e.g. "RH-0001"
  created_at_us INTEGER NOT NULL             -- first seen, microseconds since the Unix epoch, UTC
) STRICT;
)sql"},
    Migration{2, "calibrations, activations, measurements, projector results, points, image archive",
              R"sql(
-- Immutable, versioned per device: a new calibration is a new version, never an update.
CREATE TABLE calibrations (
  device_id        TEXT NOT NULL REFERENCES devices (device_id),
  version          INTEGER NOT NULL CHECK (version >= 1),
  created_at_us    INTEGER NOT NULL,            -- stored, microseconds since the Unix epoch, UTC
  calibrated_at    TEXT NOT NULL,               -- the calibration's own createdAt, RFC 3339
  software_version TEXT NOT NULL,
  pillars_sha256   TEXT NOT NULL,               -- source images the calibration was computed from
  flat_sha256      TEXT NOT NULL,
  calibration_json TEXT NOT NULL CHECK (json_valid(calibration_json)),  -- core::CalibrationToJson
  PRIMARY KEY (device_id, version)
) STRICT;
CREATE INDEX calibrations_by_source_images ON calibrations (pillars_sha256, flat_sha256);

-- Append-only: a device's active version is its latest activation.
CREATE TABLE calibration_activations (
  activation_id    INTEGER PRIMARY KEY,
  device_id        TEXT NOT NULL,
  version          INTEGER NOT NULL,
  activated_at_us  INTEGER NOT NULL,
  FOREIGN KEY (device_id, version) REFERENCES calibrations (device_id, version)
) STRICT;
CREATE INDEX calibration_activations_by_device ON calibration_activations (device_id, activation_id);

-- Content-addressed frames: one row per distinct frame, however many measurements refer to it.
CREATE TABLE archived_images (
  sha256         TEXT PRIMARY KEY NOT NULL CHECK (length(sha256) = 64 AND sha256 NOT GLOB '*[^0-9a-f]*'),
  size_bytes     INTEGER NOT NULL CHECK (size_bytes = length(data)),
  stored_at_us   INTEGER NOT NULL,
  data           BLOB NOT NULL
) STRICT;

-- Immutable: a re-measured rivet is a new row; the latest row is the rivet's current status.
-- measurement_id (the rowid) breaks ties between equal created_at_us in the newest-first order.
CREATE TABLE measurements (
  measurement_id          INTEGER PRIMARY KEY,
  result_id               TEXT NOT NULL UNIQUE CHECK (result_id <> ''),
  request_id              TEXT UNIQUE CHECK (request_id <> ''),   -- idempotency key, NULL = none
  created_at_us           INTEGER NOT NULL,
  aircraft_program        TEXT NOT NULL,
  aircraft_serial         TEXT NOT NULL,
  part_number             TEXT NOT NULL,
  rivet_id                TEXT NOT NULL,
  device_id               TEXT NOT NULL CHECK (device_id <> ''),
  station                 TEXT NOT NULL,
  operator_id             TEXT NOT NULL,
  part_x_mm               REAL,
  part_y_mm               REAL,
  calibration_version     INTEGER NOT NULL,
  software_version        TEXT NOT NULL,
  image_sha256            TEXT NOT NULL CHECK (length(image_sha256) = 64 AND image_sha256 NOT GLOB '*[^0-9a-f]*'),
  image_width_px          INTEGER NOT NULL CHECK (image_width_px >= 0),
  image_height_px         INTEGER NOT NULL CHECK (image_height_px >= 0),
  simulated               INTEGER NOT NULL CHECK (simulated IN (0, 1)),
  archived_image_sha256   TEXT REFERENCES archived_images (sha256)
                            CHECK (archived_image_sha256 IS NULL OR archived_image_sha256 = image_sha256),
  acquisition_ms          REAL NOT NULL CHECK (acquisition_ms >= 0),
  processing_ms           REAL NOT NULL CHECK (processing_ms >= 0),
  verdict                 TEXT NOT NULL CHECK (verdict IN ('PASS', 'FAIL', 'INCONCLUSIVE')),
  reason                  TEXT NOT NULL,
  method                  TEXT NOT NULL CHECK (method IN ('paper', 'default')),
  decision_rule           TEXT NOT NULL CHECK (decision_rule IN ('iso14253', 'simple')),
  tolerance_um            REAL NOT NULL CHECK (tolerance_um > 0),
  mean_height_um          REAL NOT NULL,
  max_abs_height_um       REAL NOT NULL CHECK (max_abs_height_um >= 0),
  out_of_tolerance_pct    REAL NOT NULL CHECK (out_of_tolerance_pct BETWEEN 0 AND 100),
  rivet_point_count       INTEGER NOT NULL CHECK (rivet_point_count >= 0),
  skin_point_count        INTEGER NOT NULL CHECK (skin_point_count >= 0),
  head_tilt_deg           REAL NOT NULL,
  head_tilt_direction_deg REAL NOT NULL,
  mean_uncertainty_um     REAL NOT NULL CHECK (mean_uncertainty_um >= 0),
  max_uncertainty_um      REAL NOT NULL CHECK (max_uncertainty_um >= 0),
  head_found              INTEGER NOT NULL CHECK (head_found IN (0, 1)),
  head_centre_u_px        REAL NOT NULL,
  head_centre_v_px        REAL NOT NULL,
  head_diameter_px        REAL NOT NULL CHECK (head_diameter_px >= 0),
  red_blue_difference_um  REAL NOT NULL,
  channels_ms             REAL NOT NULL,
  crossings_ms            REAL NOT NULL,
  grid_ms                 REAL NOT NULL,
  heights_ms              REAL NOT NULL,
  total_ms                REAL NOT NULL,
  FOREIGN KEY (device_id, calibration_version) REFERENCES calibrations (device_id, version)
) STRICT;
-- The rowid is the last column of every index, so each of these also gives the newest-first
-- order (created_at_us DESC, measurement_id DESC) of its filter without a sort.
CREATE INDEX measurements_by_time ON measurements (created_at_us);
CREATE INDEX measurements_by_part ON measurements (part_number, created_at_us);
CREATE INDEX measurements_by_rivet ON measurements (aircraft_serial, rivet_id, created_at_us);
-- By device, not (device, version): a device's page then needs no sort, and a device's rows are
-- mostly of one version anyway.
CREATE INDEX measurements_by_device ON measurements (device_id, created_at_us);

-- The two projectors' outcomes of each measurement: 0 red, 1 blue.
CREATE TABLE projector_results (
  measurement_id          INTEGER NOT NULL REFERENCES measurements (measurement_id),
  projector               INTEGER NOT NULL CHECK (projector IN (0, 1)),
  name                    TEXT NOT NULL,
  usable                  INTEGER NOT NULL CHECK (usable IN (0, 1)),
  problem                 TEXT NOT NULL,
  mean_height_um          REAL NOT NULL,
  max_abs_height_um       REAL NOT NULL,
  out_of_tolerance_pct    REAL NOT NULL,
  rivet_point_count       INTEGER NOT NULL CHECK (rivet_point_count >= 0),
  skin_point_count        INTEGER NOT NULL CHECK (skin_point_count >= 0),
  head_tilt_deg           REAL NOT NULL,
  head_tilt_direction_deg REAL NOT NULL,
  reference_sigma_um      REAL NOT NULL,
  PRIMARY KEY (measurement_id, projector)
) STRICT, WITHOUT ROWID;

-- The measured points of one measurement as one BLOB (storage/rows/point_codec.h, encoding 1:
-- 21 bytes a point), kept apart so listing measurements never reads them.
CREATE TABLE measurement_points (
  measurement_id  INTEGER PRIMARY KEY REFERENCES measurements (measurement_id),
  encoding        INTEGER NOT NULL CHECK (encoding = 1),
  point_count     INTEGER NOT NULL CHECK (point_count >= 0),
  points          BLOB NOT NULL CHECK (length(points) = 21 * point_count)
) STRICT;

-- Records are never changed in place: every correction is a new row.
CREATE TRIGGER calibrations_immutable_update BEFORE UPDATE ON calibrations
BEGIN SELECT RAISE(ABORT, 'calibrations are immutable: store a new version'); END;
CREATE TRIGGER calibrations_immutable_delete BEFORE DELETE ON calibrations
BEGIN SELECT RAISE(ABORT, 'calibrations are immutable: store a new version'); END;
CREATE TRIGGER calibration_activations_append_only_update BEFORE UPDATE ON calibration_activations
BEGIN SELECT RAISE(ABORT, 'calibration activations are append-only: activate again'); END;
CREATE TRIGGER calibration_activations_append_only_delete BEFORE DELETE ON calibration_activations
BEGIN SELECT RAISE(ABORT, 'calibration activations are append-only: activate again'); END;
CREATE TRIGGER measurements_immutable_update BEFORE UPDATE ON measurements
BEGIN SELECT RAISE(ABORT, 'measurements are immutable: store a new measurement'); END;
CREATE TRIGGER measurements_immutable_delete BEFORE DELETE ON measurements
BEGIN SELECT RAISE(ABORT, 'measurements are immutable: store a new measurement'); END;
CREATE TRIGGER projector_results_immutable_update BEFORE UPDATE ON projector_results
BEGIN SELECT RAISE(ABORT, 'measurements are immutable: store a new measurement'); END;
CREATE TRIGGER projector_results_immutable_delete BEFORE DELETE ON projector_results
BEGIN SELECT RAISE(ABORT, 'measurements are immutable: store a new measurement'); END;
CREATE TRIGGER measurement_points_immutable_update BEFORE UPDATE ON measurement_points
BEGIN SELECT RAISE(ABORT, 'measurements are immutable: store a new measurement'); END;
CREATE TRIGGER measurement_points_immutable_delete BEFORE DELETE ON measurement_points
BEGIN SELECT RAISE(ABORT, 'measurements are immutable: store a new measurement'); END;
CREATE TRIGGER archived_images_immutable_update BEFORE UPDATE ON archived_images
BEGIN SELECT RAISE(ABORT, 'archived images are content-addressed and never change'); END;
)sql"},
    Migration{3, "grid use; per projector: lattice fitted, pattern offset, saturated crossings",
              R"sql(
-- Which grids a result's heights come from (core::GridUse): 'red_only' and 'blue_only' are
-- degraded results. Per projector: whether the frame's own lattice was fitted on its skin
-- crossings, the pattern's drift across the projector azimuth against the calibration flat (px),
-- and the crossings the sensor clipped. The DEFAULTs are only there because ADD COLUMN ...
-- NOT NULL needs one: every insert names every column (storage/rows/measurement_columns.cc).
ALTER TABLE measurements ADD COLUMN grids TEXT NOT NULL DEFAULT 'none'
  CHECK (grids IN ('none', 'both', 'red_only', 'blue_only'));
ALTER TABLE projector_results ADD COLUMN lattice_fitted INTEGER NOT NULL DEFAULT 0
  CHECK (lattice_fitted IN (0, 1));
ALTER TABLE projector_results ADD COLUMN pattern_offset_across_px REAL NOT NULL DEFAULT 0;
ALTER TABLE projector_results ADD COLUMN saturated_crossing_count INTEGER NOT NULL DEFAULT 0
  CHECK (saturated_crossing_count >= 0);

-- Rows stored before this version had no lattice fit and no saturation count (the defaults say
-- so), but their grid use is known: the core used every usable grid, as it still does, so it
-- follows from the two projector rows' usable flags. Filling the new column is the one write
-- to stored measurements: the trigger that forbids it is lifted for this statement only, within
-- the migration's transaction (no other connection ever sees it missing), and restored as it was.
DROP TRIGGER measurements_immutable_update;
UPDATE measurements SET grids = (
  SELECT CASE WHEN red.usable AND blue.usable THEN 'both'
              WHEN red.usable THEN 'red_only'
              WHEN blue.usable THEN 'blue_only'
              ELSE 'none' END
  FROM projector_results red
  JOIN projector_results blue ON blue.measurement_id = red.measurement_id AND blue.projector = 1
  WHERE red.measurement_id = measurements.measurement_id AND red.projector = 0);
CREATE TRIGGER measurements_immutable_update BEFORE UPDATE ON measurements
BEGIN SELECT RAISE(ABORT, 'measurements are immutable: store a new measurement'); END;
)sql"},
    Migration{4, "who stored each calibration and who asked for each activation",
              R"sql(
-- The caller's identity as rivetd's access control knew it (server/auth.h): "cn:qa-lead",
-- "email:qa-lead@plant.example", "anonymous@127.0.0.1". Rows stored before this version were
-- made by someone this database never knew: they say 'unknown', never an empty string that could
-- pass for an identity. ADD COLUMN gives the old rows the DEFAULT without writing them (the
-- immutability triggers stay as they are); every insert names the column, and no one may store ''.
ALTER TABLE calibrations ADD COLUMN created_by TEXT NOT NULL DEFAULT 'unknown'
  CHECK (created_by <> '');
ALTER TABLE calibration_activations ADD COLUMN activated_by TEXT NOT NULL DEFAULT 'unknown'
  CHECK (activated_by <> '');
)sql"},
    Migration{5, "where each measurement's frame came from", R"sql(
-- 'request' (sent in Measure) or 'camera' (taken by Capture): the replay rule compares frames
-- only for the first (storage::ReplayMismatch). Rows stored before this version say 'unknown':
-- which call stored them was not recorded, and guessing would be a lie in an immutable record.
ALTER TABLE measurements ADD COLUMN frame_source TEXT NOT NULL DEFAULT 'unknown'
  CHECK (frame_source IN ('unknown', 'request', 'camera'));
)sql"},
    Migration{6, "gauge study tags of a measurement: study id, appraiser, trial",
              R"sql(
-- A measurement may be a reading of a gauge study (core/stats/quality_statistics.h): the study's
-- id, its appraiser (NULL: the device id) and its trial number (NULL: the order of measurement).
-- NULL, never '', when not set; appraiser and trial only with a study id. Rows stored before
-- this version belong to no study: NULL is what they need, so nothing is written to them.
ALTER TABLE measurements ADD COLUMN study_id TEXT CHECK (study_id IS NULL OR study_id <> '');
ALTER TABLE measurements ADD COLUMN appraiser TEXT
  CHECK (appraiser IS NULL OR (appraiser <> '' AND study_id IS NOT NULL));
ALTER TABLE measurements ADD COLUMN trial INTEGER
  CHECK (trial IS NULL OR (trial >= 1 AND study_id IS NOT NULL));
-- A study's rows in measurement order; partial, so that the rows of no study cost nothing.
CREATE INDEX measurements_by_study ON measurements (study_id, created_at_us) WHERE study_id IS NOT NULL;
)sql"},
    Migration{7, "acquisition metadata of frames a GenICam camera took",
              R"sql(
-- One row per measurement whose frame the server's camera took (Capture, --camera genicam):
-- which camera, with what settings, when, and which frame of its stream. Measurements from
-- frames sent by a client, simulated or spooled have none. Immutable like its measurement.
CREATE TABLE measurement_acquisitions (
  measurement_id       INTEGER PRIMARY KEY REFERENCES measurements (measurement_id),
  camera_vendor        TEXT NOT NULL,      -- GenICam DeviceVendorName
  camera_model         TEXT NOT NULL,      -- DeviceModelName
  camera_serial        TEXT NOT NULL,      -- DeviceSerialNumber
  pixel_format         TEXT NOT NULL,      -- PFNC name of the delivered frame, e.g. 'BayerRG12'
  exposure_us          REAL NOT NULL CHECK (exposure_us >= 0),
  gain                 REAL NOT NULL,      -- in the unit of gain_feature
  gain_feature         TEXT NOT NULL CHECK (gain_feature IN ('Gain', 'GainRaw', '')),  -- dB / camera steps
  camera_timestamp_ns  INTEGER NOT NULL,   -- the camera's clock
  received_at_us       INTEGER NOT NULL,   -- host clock, microseconds since the Unix epoch, UTC
  frame_id             INTEGER NOT NULL,
  discarded_buffers    INTEGER NOT NULL CHECK (discarded_buffers >= 0)  -- incomplete buffers retried
) STRICT;
CREATE TRIGGER measurement_acquisitions_immutable_update BEFORE UPDATE ON measurement_acquisitions
BEGIN SELECT RAISE(ABORT, 'measurements are immutable: store a new measurement'); END;
CREATE TRIGGER measurement_acquisitions_immutable_delete BEFORE DELETE ON measurement_acquisitions
BEGIN SELECT RAISE(ABORT, 'measurements are immutable: store a new measurement'); END;
)sql"},
    Migration{
        8, "interim checks of each device on a reference artefact, their settings, unverified measurements",
        R"sql(
-- The check settings of a device, append-only: the latest row is in force; a change is a new row
-- by an admin, so who set which interval and MPE, and when, is never lost. No row: the device
-- has no interim checks (the gate applies to it only when rivetd runs --require-device-checks).
CREATE TABLE device_check_settings (
  setting_id               INTEGER PRIMARY KEY,
  device_id                TEXT NOT NULL REFERENCES devices (device_id),
  interval_s               INTEGER NOT NULL CHECK (interval_s >= 1),   -- a check older than this is overdue
  mpe_um                   REAL NOT NULL CHECK (mpe_um > 0),           -- maximum permissible error
  max_repeatability_um     REAL NOT NULL CHECK (max_repeatability_um >= 0),  -- 0: not judged
  artefact_id              TEXT NOT NULL CHECK (artefact_id <> ''),    -- the artefact's serial
  certified_height_um      REAL NOT NULL CHECK (certified_height_um > 0),
  certified_uncertainty_um REAL NOT NULL CHECK (certified_uncertainty_um >= 0 AND certified_uncertainty_um < mpe_um),  -- k = 2
  set_by                   TEXT NOT NULL CHECK (set_by <> ''),
  set_at_us                INTEGER NOT NULL                            -- microseconds since the Unix epoch, UTC
) STRICT;
CREATE INDEX device_check_settings_by_device ON device_check_settings (device_id, setting_id);
CREATE TRIGGER device_check_settings_immutable_update BEFORE UPDATE ON device_check_settings
BEGIN SELECT RAISE(ABORT, 'check settings are append-only: store a new setting'); END;
CREATE TRIGGER device_check_settings_immutable_delete BEFORE DELETE ON device_check_settings
BEGIN SELECT RAISE(ABORT, 'check settings are append-only: store a new setting'); END;

-- One row per interim check, immutable: the artefact measured with a calibration version and the
-- verdict against the settings in force then (copied, so that a later setting changes no record).
CREATE TABLE device_checks (
  check_id                 INTEGER PRIMARY KEY,
  device_id                TEXT NOT NULL,
  calibration_version      INTEGER NOT NULL,
  artefact_id              TEXT NOT NULL CHECK (artefact_id <> ''),
  certified_height_um      REAL NOT NULL,
  certified_uncertainty_um REAL NOT NULL,       -- k = 2
  frame_count              INTEGER NOT NULL CHECK (frame_count >= 1),
  measured_height_um       REAL NOT NULL,       -- mean over the frames (0 when a frame was not measured)
  bias_um                  REAL NOT NULL,       -- measured - certified
  repeatability_um         REAL NOT NULL CHECK (repeatability_um >= 0),  -- sample sd of the frames
  max_abs_error_um         REAL NOT NULL CHECK (max_abs_error_um >= 0),  -- worst frame
  mpe_um                   REAL NOT NULL CHECK (mpe_um > 0),
  passed                   INTEGER NOT NULL CHECK (passed IN (0, 1)),
  reason                   TEXT NOT NULL,
  checked_by               TEXT NOT NULL CHECK (checked_by <> ''),
  checked_at_us            INTEGER NOT NULL,    -- microseconds since the Unix epoch, UTC
  FOREIGN KEY (device_id, calibration_version) REFERENCES calibrations (device_id, version)
) STRICT;
CREATE INDEX device_checks_by_device ON device_checks (device_id, check_id);
CREATE TRIGGER device_checks_immutable_update BEFORE UPDATE ON device_checks
BEGIN SELECT RAISE(ABORT, 'device checks are immutable: run a new check'); END;
CREATE TRIGGER device_checks_immutable_delete BEFORE DELETE ON device_checks
BEGIN SELECT RAISE(ABORT, 'device checks are immutable: run a new check'); END;

-- A measurement made although its device's check had failed or was overdue, because the request
-- asked for it: 1. It is kept and listed, never counted in statistics (part statistics, studies,
-- control charts). Rows stored before this version were made without checks: 0.
ALTER TABLE measurements ADD COLUMN unverified INTEGER NOT NULL DEFAULT 0 CHECK (unverified IN (0, 1));
)sql"},
    Migration{9, "per projector: crossings dropped as off their node (mislocated)", R"sql(
-- Crossings off the skin that lay off their node across the projector azimuth and were given no
-- height (core/grid/grid.h). Rows stored before this version were not counted: 0, as the
-- DEFAULT ADD COLUMN ... NOT NULL needs; every insert names the column.
ALTER TABLE projector_results ADD COLUMN mislocated_crossing_count INTEGER NOT NULL DEFAULT 0
  CHECK (mislocated_crossing_count >= 0);
)sql"},
    Migration{10, "the head's model, coverage and model maximum", R"sql(
-- How the head's figures were drawn (core/height/height.h, FitHead): the model, the fraction of
-- the head disc its points cover and the model's largest |h|. Rows stored before this version by
-- the default method with a head used a free quadratic: 'quadratic'; the others 'none'. Their
-- coverage and model maximum were not computed: 0.
ALTER TABLE measurements ADD COLUMN head_model TEXT NOT NULL DEFAULT 'none'
  CHECK (head_model IN ('none', 'plane', 'plane+dome', 'quadratic'));
ALTER TABLE measurements ADD COLUMN head_coverage REAL NOT NULL DEFAULT 0
  CHECK (head_coverage >= 0 AND head_coverage <= 1);
ALTER TABLE measurements ADD COLUMN head_model_max_abs_um REAL NOT NULL DEFAULT 0 CHECK (head_model_max_abs_um >= 0);
-- The one write to stored rows, as in migration 3: the trigger is lifted within the migration's
-- transaction for this statement and restored as it was.
DROP TRIGGER measurements_immutable_update;
UPDATE measurements SET head_model = 'quadratic' WHERE method = 'default' AND head_found = 1;
CREATE TRIGGER measurements_immutable_update BEFORE UPDATE ON measurements
BEGIN SELECT RAISE(ABORT, 'measurements are immutable: store a new measurement'); END;
)sql"},
    Migration{11, "the head's circle found on its rim", R"sql(
-- Whether the head's circle was found on its rim in the image (core/grid/head_rim.h) or drawn
-- through the outermost head crossings. Rows stored before this version drew it through the
-- crossings: 0.
ALTER TABLE measurements ADD COLUMN head_circle_from_rim INTEGER NOT NULL DEFAULT 0
  CHECK (head_circle_from_rim IN (0, 1));
)sql"},
    Migration{12, "assignable causes of measurements, append-only", R"sql(
-- A quality engineer's statement that a measurement has an assignable cause (flagged = 1) or the
-- withdrawal of one (0), append-only: the latest row of a result is in force, so who flagged and
-- who withdrew, when and why, is never lost. Phase I control limits leave flagged points out;
-- the measurement is never changed. device_id is the measurement's, copied (the lock and the
-- migration to PostgreSQL go by device, as the device checks do).
CREATE TABLE assignable_causes (
  flag_id        INTEGER PRIMARY KEY,
  result_id      TEXT NOT NULL REFERENCES measurements (result_id),
  device_id      TEXT NOT NULL,
  flagged        INTEGER NOT NULL CHECK (flagged IN (0, 1)),
  reason         TEXT NOT NULL CHECK (reason <> ''),
  flagged_by     TEXT NOT NULL CHECK (flagged_by <> ''),
  flagged_at_us  INTEGER NOT NULL     -- microseconds since the Unix epoch, UTC
) STRICT;
CREATE INDEX assignable_causes_by_result ON assignable_causes (result_id, flag_id);
CREATE TRIGGER assignable_causes_immutable_update BEFORE UPDATE ON assignable_causes
BEGIN SELECT RAISE(ABORT, 'assignable causes are append-only: store a withdrawal'); END;
CREATE TRIGGER assignable_causes_immutable_delete BEFORE DELETE ON assignable_causes
BEGIN SELECT RAISE(ABORT, 'assignable causes are append-only: store a withdrawal'); END;
)sql"},
    Migration{13, "part statistics and the parts list read from covering indexes", R"sql(
-- A part's rows lie scattered over the measurements table, among every other part's, so reading
-- them through (part_number, created_at_us) read most of the table's pages: 45 MB for one part's
-- 10,000 of 100,000 results, and all of them for the parts list. These two indexes hold what
-- those reads need, a part's entries side by side, so that they read no row of the table.
-- measurements_by_part keeps its order (part, time, id: a page of a part's history needs no
-- sort) and now also holds every column a summary reads (storage/rows/measurement_columns.cc,
-- SelectSummarySql; schema_test checks that the plan is covering).
DROP INDEX measurements_by_part;
CREATE INDEX measurements_by_part ON measurements (
  part_number, created_at_us, measurement_id, result_id, aircraft_serial, rivet_id, device_id,
  calibration_version, part_x_mm, part_y_mm, verdict, reason, tolerance_um, mean_height_um,
  max_abs_height_um, mean_uncertainty_um, out_of_tolerance_pct, rivet_point_count, grids, study_id,
  appraiser, trial, unverified, max_uncertainty_um, decision_rule);
-- ListParts: a part's distinct aircraft and rivets in order, its count and its latest time.
CREATE INDEX measurements_by_part_rivet ON measurements (part_number, aircraft_serial, rivet_id, created_at_us);
)sql"},
};

}  // namespace

std::span<const Migration> RivetMigrations() { return kMigrations; }

int OpenAndMigrate(Connection& connection) { return ApplyMigrations(connection, RivetMigrations()); }

}  // namespace rivet::storage
