#pragma once
// One SQLite connection with its own prepared statements (a Session), and the small pool the
// repository leases them from: a Session is used by one thread at a time and no statement is
// ever shared between threads; WAL lets the pool's connections read while one writes.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "storage/lease_pool.h"
#include "storage/sqlite/sqlite.h"

namespace rivet::storage {

// ListParts. Distinct rivets counted by a sub-query: concatenating serial and rivet id could merge
// two. Read from the covering index measurements_by_part_rivet alone (schema migration 13;
// schema_test checks the plan).
inline constexpr const char* kListPartsSql =
    "SELECT m.part_number, COUNT(DISTINCT m.aircraft_serial),"
    " (SELECT COUNT(*) FROM (SELECT DISTINCT r.aircraft_serial, r.rivet_id FROM measurements r"
    "                        WHERE r.part_number = m.part_number)),"
    " COUNT(*), MAX(m.created_at_us)"
    " FROM measurements m GROUP BY m.part_number ORDER BY m.part_number";

class Session {
 public:
  // The database must already be at the newest schema version (the statements name its tables).
  Session(const std::string& path, const ConnectionOptions& options);

  Connection connection;

  // Calibrations.
  Statement insert_device;
  Statement next_calibration_version;
  Statement insert_calibration;
  Statement select_calibration;
  Statement list_calibrations;  // ?1 NULL: every device
  Statement active_calibration_version;
  Statement insert_activation;
  Statement device_exists;

  // Measurements.
  Statement calibration_exists;
  Statement result_id_exists;
  Statement measurement_by_request_id;
  Statement measurement_by_result_id;
  Statement insert_image;
  Statement insert_measurement;
  Statement insert_projector;
  Statement insert_points;
  Statement select_points;
  Statement insert_acquisition;
  Statement select_image;
  Statement list_parts;

  // One statement per filter shape (measurement_columns.h), prepared on first use.
  Statement& ListStatement(unsigned shape);
  Statement& PartStatement(unsigned shape);
  // Any other query by its text, prepared on first use (the study and device-check queries of rows/).
  Statement& Prepared(const std::string& sql);

 private:
  std::map<unsigned, std::unique_ptr<Statement>> list_statements_;
  std::map<unsigned, std::unique_ptr<Statement>> part_statements_;
  std::map<std::string, std::unique_ptr<Statement>> prepared_;
};

// SQLite's sessions: a connection left inside a transaction (a rollback that failed) would make
// the next caller's BEGIN fail, so it is closed instead of reused.
class SessionPool : public LeasePool<Session> {
 public:
  // `on_open` is called with each session the pool opens, before its first use.
  SessionPool(std::string path, ConnectionOptions options, int max_sessions,
              std::function<void(Session&)> on_open = {});
};

}  // namespace rivet::storage
