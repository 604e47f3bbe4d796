#pragma once
// The Repository methods that both backends run the same way around the shared queries
// (storage/rows/session_queries.h, storage/rows/device_check_queries.h), written once: which
// session, inside which transaction, under which lock. A backend derives from
// SqlRepository<Backend, Session> and fills the small interface of what differs between them:
//   pool_                                     its pool of sessions (storage/lease_pool.h)
//   template <typename F> auto Snapshot(F f)  f(session) inside a read transaction (one snapshot)
//   template <typename F> void Write(F f)     f(session) inside a write transaction, committed when
//                                             f returns, rolled back when it throws
//   void LockDevice(Session&, device_id)      inside Write: one writer per device at a time
// and the methods that are its own (AddMeasurement, HealthProblem).
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "storage/repository.h"
#include "storage/repository_rules.h"
#include "storage/rows/assignable_cause_queries.h"
#include "storage/rows/device_check_queries.h"
#include "storage/rows/session_queries.h"

namespace rivet::storage {

template <typename Backend, typename Session>
class SqlRepository : public Repository {
 public:
  // --- calibrations: immutable versions per device, and the append-only activations that say
  // which version is active (the latest activation) ---

  CalibrationRecord AddCalibration(const core::Calibration& calibration, bool activate,
                                   const std::string& actor) final {
    CalibrationToStore prepared = PrepareCalibration(calibration, actor);
    CalibrationRecord& record = prepared.record;
    self().Write([&](Session& session) {
      InsertDevice(session, record);
      self().LockDevice(session, record.device_id);
      // MAX + 1 under the writers' lock: no other writer, in any process, can take the same number.
      record.version = NextCalibrationVersion(session, record.device_id);
      InsertCalibration(session, calibration, prepared);
      record.active = activate || !ActiveVersion(session, record.device_id).has_value();
      if (record.active) InsertActivation(session, record, actor);
    });
    return std::move(record);
  }

  CalibrationRecord GetCalibration(const std::string& device_id, int version) final {
    return Read([&](Session& session) {
      std::optional<CalibrationRecord> record = FindCalibration(session, device_id, version);
      if (!record) throw CalibrationNotFound(session, device_id, version);
      return std::move(*record);
    });
  }

  std::optional<CalibrationRecord> GetActiveCalibration(const std::string& device_id) final {
    // One snapshot, so the version and its record are read as of the same moment.
    return self().Snapshot([&](Session& session) {
      std::optional<CalibrationRecord> record;
      if (const std::optional<int> version = ActiveVersion(session, device_id)) {
        record = FindCalibration(session, device_id, *version);
      }
      return record;
    });
  }

  std::vector<CalibrationRecord> ListCalibrations(const std::string& device_id) final {
    return Read([&](Session& session) { return ReadCalibrations(session, device_id); });
  }

  CalibrationRecord ActivateCalibration(const std::string& device_id, int version,
                                        const std::string& actor) final {
    RequireActor(actor, "activating a calibration");
    std::optional<CalibrationRecord> record;
    self().Write([&](Session& session) {
      self().LockDevice(session, device_id);
      record = FindCalibration(session, device_id, version);
      if (!record) throw CalibrationNotFound(session, device_id, version);
      // Appended even when the version is already active: the activations are the audit trail of
      // every request.
      InsertActivation(session, *record, actor);
    });
    record->active = true;
    return std::move(*record);
  }

  // --- measurements: reads by id, by request id, and newest-first pages by keyset ---

  std::optional<MeasurementRecord> FindByRequestId(const std::string& request_id) final {
    if (request_id.empty()) return std::nullopt;  // "no request id" names no measurement
    return self().Snapshot([&](Session& session) {
      return FindMeasurement(session, session.measurement_by_request_id, request_id, true);
    });
  }

  MeasurementRecord GetMeasurement(const std::string& result_id, bool with_points) final {
    return self().Snapshot([&](Session& session) {
      std::optional<MeasurementRecord> record =
          FindMeasurement(session, session.measurement_by_result_id, result_id, with_points);
      if (!record) throw NotFoundError("no measurement has result id '" + result_id + "'");
      return std::move(*record);
    });
  }

  MeasurementPage ListMeasurements(const MeasurementFilter& filter, int page_size,
                                   const std::string& page_token, bool with_points) final {
    return ListInPages(page_size, page_token, [&](int size, const std::optional<PageKey>& after) {
      return ReadPage(filter, size, after, with_points);
    });
  }

  void ExportMeasurements(const MeasurementFilter& filter, bool with_points,
                          const std::function<bool(const MeasurementRecord&)>& sink) final {
    // The session goes back to the pool before `sink` runs, so a sink may call the repository.
    ExportInPages(
        [&](const std::optional<PageKey>& after) {
          return ReadPage(filter, kExportPageSize, after, with_points);
        },
        sink);
  }

  std::optional<std::vector<std::uint8_t>> GetArchivedImage(const std::string& sha256) final {
    return Read([&](Session& session) { return ReadArchivedImage(session, sha256); });
  }

  // --- statistics: the summary rows only (no points, no projector rows), through an index ---

  std::vector<MeasurementSummary> PartMeasurements(const MeasurementFilter& filter) final {
    if (filter.part_number.empty()) throw std::invalid_argument("part statistics need a part number");
    return Summaries(filter);
  }

  std::vector<PartListing> ListParts() final {
    return Read([&](Session& session) { return ReadPartListings(session); });
  }

  std::vector<MeasurementSummary> Summaries(const MeasurementFilter& filter) final {
    CheckSeriesFilter(filter);
    return Read([&](Session& session) { return ReadSeries(session, filter); });
  }

  std::vector<MeasurementSummary> StudyMeasurements(const std::string& study_id) final {
    CheckStudyId(study_id);
    return Read([&](Session& session) { return ReadStudy(session, study_id); });
  }

  // --- interim checks of devices: under the device's lock, as its calibrations, so that a device's
  // settings and checks are numbered in the order they commit ---

  DeviceCheckSetting AddDeviceCheckSetting(const DeviceCheckSetting& setting) final {
    DeviceCheckSetting stored = SettingToStore(setting);
    self().Write([&](Session& session) {
      self().LockDevice(session, stored.device_id);
      stored = InsertDeviceCheckSetting(session, std::move(stored));
    });
    return stored;
  }

  std::optional<DeviceCheckSetting> GetDeviceCheckSetting(const std::string& device_id) final {
    return Read([&](Session& session) { return ReadDeviceCheckSettingInForce(session, device_id); });
  }

  DeviceCheckRecord AddDeviceCheck(const DeviceCheckRecord& check) final {
    DeviceCheckRecord stored = CheckToStore(check);
    self().Write([&](Session& session) {
      self().LockDevice(session, stored.device_id);
      stored = InsertDeviceCheck(session, std::move(stored));
    });
    return stored;
  }

  std::optional<DeviceCheckRecord> GetLatestDeviceCheck(const std::string& device_id) final {
    std::vector<DeviceCheckRecord> latest = ListDeviceChecks(device_id, 1);
    if (latest.empty()) return std::nullopt;
    return std::move(latest.front());
  }

  std::vector<DeviceCheckRecord> ListDeviceChecks(const std::string& device_id, int limit) final {
    return Read([&](Session& session) { return ReadDeviceChecks(session, device_id, limit); });
  }

  // --- assignable causes: under the measurement's device's lock, as its checks, so that the
  // records of one result are numbered in the order they commit ---

  AssignableCauseRecord AddAssignableCause(const AssignableCauseRecord& record) final {
    AssignableCauseRecord stored = AssignableCauseToStore(record);
    self().Write([&](Session& session) {
      stored.device_id = MeasurementDevice(session, stored.result_id);
      self().LockDevice(session, stored.device_id);
      stored = InsertAssignableCause(session, std::move(stored));
    });
    return stored;
  }

  std::vector<AssignableCauseRecord> AssignableCausesInForce(
      const std::vector<std::string>& result_ids) final {
    // One snapshot, so that every result's record is read as of the same moment.
    return self().Snapshot([&](Session& session) {
      std::vector<AssignableCauseRecord> in_force;
      for (const std::string& id : result_ids) {
        std::vector<AssignableCauseRecord> latest = ReadAssignableCauses(session, id, 1);
        if (!latest.empty()) in_force.push_back(std::move(latest.front()));
      }
      return in_force;
    });
  }

  std::vector<AssignableCauseRecord> ListAssignableCauses(const std::string& result_id) final {
    return Read([&](Session& session) {
      return ReadAssignableCauses(session, result_id, std::numeric_limits<std::int64_t>::max());
    });
  }

 private:
  Backend& self() { return static_cast<Backend&>(*this); }

  // f(session) on a session leased from the backend's pool, outside any transaction.
  template <typename F>
  auto Read(F f) {
    auto session = self().pool_.Acquire();
    return f(*session);
  }

  RecordPage ReadPage(const MeasurementFilter& filter, int page_size, const std::optional<PageKey>& after,
                      bool with_points) {
    return self().Snapshot(
        [&](Session& session) { return ReadPageRows(session, filter, page_size, after, with_points); });
  }
};

}  // namespace rivet::storage
