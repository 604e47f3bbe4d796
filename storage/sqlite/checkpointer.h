#pragma once
// Moves WAL checkpoints off the commit path. With synchronous=NORMAL a commit is only appended
// to the WAL; the fsyncs happen when the WAL is copied back into the database (a checkpoint),
// which SQLite would otherwise run inside whichever commit crosses 1,000 pages, making that
// caller wait for two fsyncs. Here a thread of the repository's own checkpoints instead:
//   - soon after the WAL passes kBackgroundFrames (woken by the commit hook), and
//   - at least once a second after any commit, so that at a low rate commits still reach the
//     database file within about a second, not only after 1,000 pages;
// and, as a backstop should it fall behind, the committing connection itself checkpoints once
// the WAL passes kInlineFrames. Checkpoints are PASSIVE: they never block readers or writers,
// of this process or another.
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include "storage/sqlite/sqlite.h"

namespace rivet::storage {

class Checkpointer {
 public:
  static constexpr int kBackgroundFrames = 1000;
  static constexpr int kInlineFrames = 10000;

  Checkpointer(const std::string& path, const ConnectionOptions& options);
  ~Checkpointer();  // stops the thread (after one last checkpoint)
  Checkpointer(const Checkpointer&) = delete;
  Checkpointer& operator=(const Checkpointer&) = delete;

  // Installs the commit hook on a connection that writes; the Checkpointer must outlive it.
  void Watch(Connection& connection);

 private:
  static int OnCommit(void* self, sqlite3* db, const char* schema, int wal_frames);
  void Run(const std::stop_token& stop);
  void Checkpoint();

  Connection connection_;           // the thread's alone
  std::atomic<int> wal_frames_{0};  // WAL size after the latest commit of a watched connection
  std::mutex mutex_;
  std::condition_variable_any wake_;
  bool wanted_ = false;
  std::jthread thread_;  // last: started once everything it uses exists
};

}  // namespace rivet::storage
