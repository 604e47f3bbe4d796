#pragma once
// The SQLite implementation of Repository (private to the storage module; OpenSqliteRepository
// is the way in): the methods both backends share are storage/sql_repository.h's, around the
// session, transaction and lock this fills in; what is SQLite's own is the insert of a
// measurement (measurement_store.cc), the schema's health and the pool (sqlite_repository.cc).
#include <mutex>

#include "storage/repository.h"
#include "storage/repository_rules.h"
#include "storage/rows/page_token.h"
#include "storage/sql_repository.h"
#include "storage/sqlite/checkpointer.h"
#include "storage/sqlite/session.h"

namespace rivet::storage {

class SqliteRepository final : public SqlRepository<SqliteRepository, Session> {
 public:
  SqliteRepository(const std::string& path, const RepositoryOptions& options);

  InsertOutcome AddMeasurement(const MeasurementRecord& record,
                               const std::vector<std::uint8_t>* archived_image) override;
  std::string HealthProblem() override;

 private:
  friend class SqlRepository<SqliteRepository, Session>;

  // What SqlRepository asks of a backend (storage/sql_repository.h).
  template <typename F>
  auto Snapshot(F f) {
    SessionPool::Lease session = pool_.Acquire();
    const ReadTransaction snapshot(session->connection);
    return f(*session);
  }
  // BEGIN IMMEDIATE: one writer at a time, whichever process it is in.
  template <typename F>
  void Write(F f) {
    const std::lock_guard write_lock(write_mutex_);  // first: waiting writers hold no session
    SessionPool::Lease session = pool_.Acquire();
    Transaction transaction(session->connection);
    f(*session);
    transaction.Commit();
  }
  // The write transaction already holds the database's only write lock.
  static void LockDevice(Session&, const std::string&) {}

  Checkpointer checkpointer_;  // before the pool: outlives the sessions whose commits it watches
  SessionPool pool_;
  // Serialises this process's writers before SQLite's lock does: a writer waiting here is woken
  // at once, one waiting on SQLite's busy handler polls with sleeps. Other processes still
  // meet at SQLite's lock (BEGIN IMMEDIATE). Taken before a session is leased, so that writers
  // queueing here leave the pool's sessions to readers.
  std::mutex write_mutex_;
};

}  // namespace rivet::storage
