#pragma once
// Copying one station's SQLite history into the central PostgreSQL database (rivetctl migrate),
// so that the station's rivetd can then be pointed at PostgreSQL without losing its history.
//
// What is copied, and what makes a re-run copy nothing twice:
//   - devices, calibrations: by their keys (device_id; device_id and version), rows as stored
//     (times, authors, the calibration JSON text);
//   - calibration activations, in the station's order, as the multiset of (device, version,
//     time, actor) per device: the ones the central database lacks are appended. Appending after
//     activations made centrally would change which version is active, so a device that has
//     activations centrally that the station lacks is refused (migrate before the switch);
//   - measurements by result id through Repository::AddMeasurement (its projector rows, points,
//     acquisition and archived frame in one transaction, oldest first; a request id already
//     stored centrally for another measurement is the usual ConflictError), and the archived
//     frames no measurement refers to by content hash.
// Then each table is verified: its row count on each side, restricted centrally to the
// station's keys, and a SHA-256 over the station's rows read back from each side through the
// INSERTs' own column lists (storage/rows/row_digest.h). Surrogate ids (measurement_id,
// activation_id) are not compared: the central database numbers its own rows.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace rivet::storage {

struct TableTally {
  std::string table;
  std::int64_t station_rows = 0;  // in the SQLite file
  std::int64_t central_rows = 0;  // in PostgreSQL, of the station's keys, after the copy
  std::int64_t copied = 0;        // by this run
  std::string station_sha256, central_sha256;
  bool Matches() const { return station_rows == central_rows && station_sha256 == central_sha256; }
};

struct MigrationReport {
  std::vector<TableTally> tables;
  bool Verified() const;
};

// Copies `sqlite_path` (an existing rivet database; std::invalid_argument when there is none)
// into `postgres_uri` (created or migrated to the newest schema first) and verifies it.
// `progress` hears a line now and then. Throws ConflictError when the two histories disagree
// (a request id or an activation order), BusyError when a database cannot be reached.
MigrationReport MigrateSqliteToPostgres(const std::string& sqlite_path, const std::string& postgres_uri,
                                        const std::function<void(const std::string&)>& progress = {});

}  // namespace rivet::storage
