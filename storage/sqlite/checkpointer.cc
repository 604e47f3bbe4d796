#include "storage/sqlite/checkpointer.h"

#include <chrono>

namespace rivet::storage {

Checkpointer::Checkpointer(const std::string& path, const ConnectionOptions& options)
    : connection_(path, options), thread_([this](const std::stop_token& stop) { Run(stop); }) {}

Checkpointer::~Checkpointer() {
  thread_.request_stop();
  wake_.notify_all();
  thread_.join();
}

void Checkpointer::Watch(Connection& connection) {
  // Replaces SQLite's own automatic checkpoint, which is this same hook.
  sqlite3_wal_hook(connection.handle(), &Checkpointer::OnCommit, this);
}

int Checkpointer::OnCommit(void* self, sqlite3* db, const char* schema, int wal_frames) {
  auto& checkpointer = *static_cast<Checkpointer*>(self);
  if (wal_frames >= kInlineFrames) {
    // The thread fell behind (or another process's readers held it back): do it here, as
    // SQLite's automatic checkpoint would. Failure leaves the WAL for the next try.
    sqlite3_wal_checkpoint_v2(db, schema, SQLITE_CHECKPOINT_PASSIVE, nullptr, nullptr);
    return SQLITE_OK;
  }
  checkpointer.wal_frames_.store(wal_frames, std::memory_order_relaxed);
  if (wal_frames >= kBackgroundFrames) {
    {
      const std::lock_guard lock(checkpointer.mutex_);
      checkpointer.wanted_ = true;
    }
    checkpointer.wake_.notify_one();
  }
  return SQLITE_OK;
}

void Checkpointer::Run(const std::stop_token& stop) {
  while (!stop.stop_requested()) {
    {
      std::unique_lock lock(mutex_);
      wake_.wait_for(lock, stop, std::chrono::seconds(1), [this] { return wanted_; });
      wanted_ = false;
    }
    Checkpoint();
  }
  Checkpoint();
}

void Checkpointer::Checkpoint() {
  // Taken before checkpointing: a commit meanwhile sets it again and gets the next round.
  if (wal_frames_.exchange(0, std::memory_order_relaxed) == 0) return;
  // PASSIVE copies what it can without waiting; SQLITE_BUSY (another process is checkpointing)
  // or any error leaves the frames for the next round or the next commit's backstop.
  sqlite3_wal_checkpoint_v2(connection_.handle(), nullptr, SQLITE_CHECKPOINT_PASSIVE, nullptr, nullptr);
}

}  // namespace rivet::storage
